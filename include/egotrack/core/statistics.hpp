#pragma once
/// @file statistics.hpp
/// Medians of samples (residuals, errors, timings), written once. Both reorder their input
/// (std::nth_element, linear time), so callers that still need the order pass a copy.

#include <cstddef>
#include <span>
#include <vector>

namespace egotrack {

/// The median: the middle value, or the mean of the two middle values for an even count;
/// 0 for no values. Reorders `values`.
[[nodiscard]] double median(std::span<double> values);

/// The upper median: the value at position n / 2 of the sorted values (for an even count the
/// larger middle one, with no second selection pass; what a robust scale estimate needs);
/// 0 for no values. Reorders `values`.
[[nodiscard]] double upper_median(std::span<double> values);

/// Median, mean, maximum and count of a sample, as reports print them; all 0 when it is empty.
struct SampleSummary {
  double median = 0, mean = 0, max = 0;
  std::size_t n = 0;
};

/// The summary of `values` (the median as median() gives it; the mean summed in the
/// sample's order). Leaves `values` as it is.
[[nodiscard]] SampleSummary summarize(const std::vector<double>& values);

}  // namespace egotrack
