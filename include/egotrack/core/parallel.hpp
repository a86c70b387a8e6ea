#pragma once
/// @file core/parallel.hpp
/// The parallel loops of egotrack: tbb::parallel_for, tbb::parallel_invoke and OpenCV's
/// cv::parallel_for_, with the hand-over of work made visible to ThreadSanitizer.
///
/// Why: Debian's libtbb and libopencv_core are not built with ThreadSanitizer, so the
/// synchronisation inside their thread pools is invisible to it. Every read a worker makes of
/// data the calling thread wrote before the loop, and every read the caller makes after the
/// loop of what the workers wrote, would be reported as a race (the tsan preset saw exactly
/// that). The pools do order these accesses; the wrappers state the two edges they provide as
/// annotations: the caller's writes before the loop happen before each chunk starts, and each
/// chunk's writes happen before the loop returns. A race between two chunks of one loop is
/// still reported. Outside ThreadSanitizer builds the wrappers are the plain calls.

#include <utility>

#include <opencv2/core/utility.hpp>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#if defined(__SANITIZE_THREAD__)
#define EGOTRACK_TSAN_ANNOTATIONS 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define EGOTRACK_TSAN_ANNOTATIONS 1
#endif
#endif
#ifdef EGOTRACK_TSAN_ANNOTATIONS
#include <sanitizer/tsan_interface.h>
#endif

namespace egotrack::parallel {

/// One happens-before edge for ThreadSanitizer: what a thread wrote before publish() is seen
/// by any thread after its receive(). No-ops (and no state) outside ThreadSanitizer builds.
class HandOver {
 public:
  void publish() noexcept {
#ifdef EGOTRACK_TSAN_ANNOTATIONS
    __tsan_release(this);
#endif
  }
  void receive() noexcept {
#ifdef EGOTRACK_TSAN_ANNOTATIONS
    __tsan_acquire(this);
#endif
  }

 private:
  [[maybe_unused]] char address_ = 0;  // only its address is used, as the annotations' key
};

/// tbb::parallel_for(range, body, partitioner...), the hand-over annotated (file comment).
template <class Range, class Body, class... Partitioner>
void for_range(const Range& range, const Body& body, Partitioner&&... partitioner) {
  HandOver start, done;
  start.publish();
  tbb::parallel_for(
      range,
      [&](const Range& r) {
        start.receive();
        body(r);
        done.publish();
      },
      std::forward<Partitioner>(partitioner)...);
  done.receive();
}

/// tbb::parallel_invoke(first, second), the hand-over annotated (file comment).
template <class First, class Second>
void invoke(First&& first, Second&& second) {
  HandOver start, done;
  start.publish();
  auto annotated = [&](auto& f) {
    start.receive();
    f();
    done.publish();
  };
  tbb::parallel_invoke([&] { annotated(first); }, [&] { annotated(second); });
  done.receive();
}

/// cv::parallel_for_(range, body) on OpenCV's thread pool, the hand-over annotated (file
/// comment). A ParallelLoopBody rather than OpenCV's std::function overload: that wrapper's
/// own copy of the std::function is read by the workers before any annotation could run.
template <class Body>
void for_rows(const cv::Range& range, const Body& body) {
  class Loop final : public cv::ParallelLoopBody {
   public:
    explicit Loop(const Body& b) : body_(b) {}
    void operator()(const cv::Range& r) const override {
      start_.receive();
      body_(r);
      done_.publish();
    }
    HandOver& start() const { return start_; }
    HandOver& done() const { return done_; }

   private:
    const Body& body_;
    mutable HandOver start_, done_;
  };
  const Loop loop(body);
  loop.start().publish();
  cv::parallel_for_(range, loop);
  loop.done().receive();
}

}  // namespace egotrack::parallel
