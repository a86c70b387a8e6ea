// egotrack/core/parallel.hpp: every index of a loop is visited exactly once, whichever way the
// build runs the loops (TBB and OpenCV's pools, or std::threads under ThreadSanitizer), and
// both halves of an invoke run.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <cstddef>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/partitioner.h>

#include "egotrack/core/parallel.hpp"

using namespace egotrack;

TEST(Parallel, ForRangeVisitsEveryIndexOnce) {
  for (const std::size_t n : {0UL, 1UL, 3UL, 1000UL, 100003UL}) {
    std::vector<int> visits(n, 0);
    parallel::for_range(tbb::blocked_range<std::size_t>(0, n, 64), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) ++visits[i];  // parts are disjoint: no race
    });
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(visits[i], 1) << "n " << n << " index " << i;
    // With a partitioner argument, as the particle filter passes one.
    std::vector<int> again(n, 0);
    parallel::for_range(
        tbb::blocked_range<std::size_t>(0, n, 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) ++again[i];
        },
        tbb::simple_partitioner());
    EXPECT_EQ(again, visits);
  }
}

TEST(Parallel, ForRowsVisitsEveryRowOnce) {
  for (const int rows : {0, 1, 7, 480}) {
    std::vector<int> visits(static_cast<std::size_t>(rows), 0);
    parallel::for_rows(cv::Range(0, rows), [&](const cv::Range& r) {
      for (int y = r.start; y < r.end; ++y) ++visits[static_cast<std::size_t>(y)];
    });
    for (int y = 0; y < rows; ++y) ASSERT_EQ(visits[static_cast<std::size_t>(y)], 1) << "rows " << rows << " row " << y;
  }
}

TEST(Parallel, InvokeRunsBoth) {
  std::atomic<int> ran{0};
  int first = 0, second = 0;
  parallel::invoke([&] { first = 1, ++ran; }, [&] { second = 2, ++ran; });
  EXPECT_EQ(first, 1);
  EXPECT_EQ(second, 2);
  EXPECT_EQ(ran.load(), 2);
}

#ifdef EGOTRACK_TSAN_BUILD
// The point of running the parts on std::threads under ThreadSanitizer: a race between two
// parts of one loop is reported (the tsan preset sets halt_on_error=1, exit code 66).
TEST(ParallelDeathTest, ARaceBetweenPartsIsReportedUnderThreadSanitizer) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        long sum = 0;
        parallel::for_range(tbb::blocked_range<long>(0, 100000), [&](const tbb::blocked_range<long>& r) {
          for (long i = r.begin(); i != r.end(); ++i) sum += i;  // the race
        });
        std::exit(sum == 0 ? 1 : 0);
      },
      testing::ExitedWithCode(66), "data race");
}
#endif
