#pragma once
/// @file evaluation/summary.hpp
/// The summary statistics every report prints of a sample.

#include <cstddef>
#include <vector>

namespace egotrack {

/// Median (the mean of the two middle values for an even count), mean, maximum and count of
/// a sample; all 0 when it is empty.
struct SampleSummary {
  double median = 0, mean = 0, max = 0;
  std::size_t n = 0;
};

/// The summary of `values` (NaN-free). The mean is summed in the sample's order.
[[nodiscard]] SampleSummary summarize(const std::vector<double>& values);

}  // namespace egotrack
