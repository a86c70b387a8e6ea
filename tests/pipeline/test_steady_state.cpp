// Steady state costs no memory: the particle filter's steps and the assignment allocate
// nothing once warm, and the whole pipeline touches no fresh page per frame (issue 6, "no
// per-frame heap allocation in steady state"). Allocations are counted by replacing the
// global operator new in this test executable; fresh memory by the process's minor page
// faults (getrusage), which is what a new page costs (about 2.3 ms per MB here).
//
// What is not counted: OpenCV's own temporaries inside goodFeaturesToTrack and warpAffine
// (about 300 malloc calls and 1.1 MB per 320x240 frame, docs/benchmarks.md). glibc hands them
// back from its free lists, so they fault no page in; the page-fault test covers them.

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <set>
#include <vector>

#include <tbb/global_control.h>

#include "egotrack/core/assignment.hpp"
#include "egotrack/tracking/particle_model.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"
#include "filter_fixture.hpp"

namespace {

std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* counted(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}

void* counted_aligned(std::size_t n, std::align_val_t a) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto align = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(align, (n + align - 1) / align * align)) return p;
  throw std::bad_alloc();
}

/// Counts the operator-new calls `f` makes.
template <class F>
long allocations_of(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

[[maybe_unused]] long minor_faults() {  // unused in the ASan build (the test skips)
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

}  // namespace

void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

using namespace egotrack;

TEST(SteadyState, CountingSeesAnAllocation) {
  // The probe itself: a vector's first element is one allocation.
  EXPECT_EQ(1, allocations_of([] {
              std::vector<int> v;
              v.push_back(1);
            }));
}

TEST(SteadyState, ParticleFilterStepsAllocateNothing) {
#if defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "under ThreadSanitizer the parallel loops start std::threads (egotrack/core/parallel.hpp)";
#endif
  // A generated sequence with its true ego-motion, on one and two threads: after the first
  // frames (the count adapts, buffers reach n_max), no step allocates, whatever the count.
  SynthConfig sc;
  sc.frames = 30;
  const SynthSequence seq = generate_synthetic(sc);
  std::vector<MotionEvidence> evidence;
  for (std::size_t i = 1; i < seq.frames.size(); ++i) {
    evidence.push_back(test::compensate_for_test(seq.frames[i - 1], seq.frames[i], seq.ego_truth[i - 1]));
  }
  for (const int threads : {1, 2}) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    auto filter = make_default_filter(ParticleFilterConfig{});
    std::vector<Particle> particles;
    std::set<std::size_t> counts;
    for (std::size_t i = 0; i < evidence.size(); ++i) {
      EgoMotion ego;
      ego.ok = true;
      ego.warp = seq.ego_truth[i];
      const long n = allocations_of([&] {
        filter.step(ego, evidence[i]);
        to_particles(filter, particles);
      });
      if (i >= 3) {
        EXPECT_EQ(n, 0) << "step " << i << " on " << threads << " thread(s), " << filter.size() << " particles";
        counts.insert(filter.size());
      }
    }
    EXPECT_GT(counts.size(), 3U) << "the count should have adapted over the frames";
  }
}

TEST(SteadyState, AssignmentWithAWorkspaceAllocatesNothing) {
  CostMatrix m;
  m.rows = 4;
  m.cols = 6;
  for (int i = 0; i < m.rows * m.cols; ++i) m.cost.push_back((i * 7919) % 13);
  AssignmentWorkspace ws;
  std::vector<int> match;
  solve_assignment(m, 100.0, match, ws);  // warms the workspace
  const std::vector<int> expected = solve_assignment(m, 100.0);
  EXPECT_EQ(0, allocations_of([&] {
              for (int k = 0; k < 10; ++k) solve_assignment(m, 100.0, match, ws);
            }));
  EXPECT_EQ(match, expected);
}

TEST(SteadyState, WholePipelineFaultsInNoFreshMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer's quarantine hands out fresh memory on purpose";
#elif defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "under ThreadSanitizer the parallel loops start std::threads (egotrack/core/parallel.hpp)";
#else
  // The default tracker on 60 generated frames at 320x240, one thread: frames 31-60 take no
  // new page (every buffer, ours and OpenCV's temporaries, comes back from earlier frames).
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  SynthConfig sc;
  sc.frames = 60;
  const SynthSequence seq = generate_synthetic(sc);
  Tracker tracker;
  for (int i = 0; i < 30; ++i) tracker.process(seq.frames[static_cast<std::size_t>(i)]);
  const long before = minor_faults();
  for (int i = 30; i < 60; ++i) tracker.process(seq.frames[static_cast<std::size_t>(i)]);
  const long faults = minor_faults() - before;
  std::printf("minor page faults over 30 steady frames: %ld\n", faults);
  EXPECT_LE(faults, 2);  // a stray fault (the test runner, the kernel) but no page per frame
#endif
}
