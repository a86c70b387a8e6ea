#pragma once
/// @file core/parallel.hpp
/// The parallel loops of egotrack: tbb::parallel_for, tbb::parallel_invoke and OpenCV's
/// cv::parallel_for_, behind one small interface so that the ThreadSanitizer build can check
/// the loop bodies.
///
/// Why: Debian's libtbb and libopencv_core are not built with ThreadSanitizer, so the
/// synchronisation inside their thread pools is invisible to it, while the pools' bookkeeping
/// in TBB's headers is instrumented. The tsan preset then reported races on every hand-over:
/// a worker reading what the caller wrote before the loop, TBB's own task-tree counters. In a
/// ThreadSanitizer build (and only there) the loops therefore run their parts on std::threads,
/// whose start and join it sees: the bodies still run concurrently, two parts at least, so a
/// race between two parts of one loop is reported, and nothing has to be suppressed. In every
/// other build these are the plain TBB and OpenCV calls.
///
/// Preconditions: a body must not depend on how its range is split (ours take per-chunk
/// random streams from the chunk index, so results do not depend on it either).

#include <utility>

#include <opencv2/core/utility.hpp>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#if defined(__SANITIZE_THREAD__)
#define EGOTRACK_TSAN_BUILD 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define EGOTRACK_TSAN_BUILD 1
#endif
#endif
#ifdef EGOTRACK_TSAN_BUILD
#include <algorithm>
#include <thread>
#include <vector>
#endif

namespace egotrack::parallel {

#ifdef EGOTRACK_TSAN_BUILD
// ThreadSanitizer builds only: how the loops below run there.

/// How many parts a loop runs in under ThreadSanitizer: the cores, at least 2, at most 4.
inline int tsan_parts() { return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 2U, 4U)); }

/// Runs fn(0) .. fn(count - 1) concurrently, fn(0) on the calling thread.
template <class Fn>
void tsan_run_parts(int count, const Fn& fn) {
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(count));
  for (int p = 1; p < count; ++p) threads.emplace_back([&fn, p] { fn(p); });
  fn(0);
  for (auto& t : threads) t.join();
}

/// [begin, end) cut into `count` consecutive parts; part `p`'s bounds.
template <class Index>
std::pair<Index, Index> tsan_part_bounds(Index begin, Index end, int p, int count) {
  const auto n = end - begin;
  return {static_cast<Index>(begin + n * p / count), static_cast<Index>(begin + n * (p + 1) / count)};
}

#endif

/// tbb::parallel_for(range, body, partitioner...) over a tbb::blocked_range.
template <class Range, class Body, class... Partitioner>
void for_range(const Range& range, const Body& body, Partitioner&&... partitioner) {
#ifdef EGOTRACK_TSAN_BUILD
  const int count = tsan_parts();
  tsan_run_parts(count, [&](int p) {
    const auto [b, e] = tsan_part_bounds(range.begin(), range.end(), p, count);
    if (b < e) body(Range(b, e, range.grainsize()));
  });
  ((void)partitioner, ...);
#else
  tbb::parallel_for(range, body, std::forward<Partitioner>(partitioner)...);
#endif
}

/// tbb::parallel_invoke(first, second).
template <class First, class Second>
void invoke(First&& first, Second&& second) {
#ifdef EGOTRACK_TSAN_BUILD
  tsan_run_parts(2, [&](int p) { p == 0 ? first() : second(); });
#else
  tbb::parallel_invoke(std::forward<First>(first), std::forward<Second>(second));
#endif
}

/// cv::parallel_for_(range, body) on OpenCV's thread pool.
template <class Body>
void for_rows(const cv::Range& range, const Body& body) {
#ifdef EGOTRACK_TSAN_BUILD
  const int count = tsan_parts();
  tsan_run_parts(count, [&](int p) {
    const auto [b, e] = tsan_part_bounds(range.start, range.end, p, count);
    if (b < e) body(cv::Range(b, e));
  });
#else
  cv::parallel_for_(range, body);
#endif
}

}  // namespace egotrack::parallel
