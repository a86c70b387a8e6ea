#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "egotrack/core/assignment.hpp"

using namespace egotrack;

namespace {
// Exhaustive minimum over all injective row->column maps (rows <= cols), for checking.
double brute_force(const CostMatrix& m) {
  std::vector<int> cols(static_cast<std::size_t>(m.cols));
  std::iota(cols.begin(), cols.end(), 0);
  double best = 1e300;
  do {
    double total = 0;
    for (int r = 0; r < m.rows; ++r) total += m.at(r, cols[static_cast<std::size_t>(r)]);
    best = std::min(best, total);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}
}  // namespace

TEST(Assignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int trial = 0; trial < 50; ++trial) {
    CostMatrix m{1 + trial % 4, 4, {}};
    for (int i = 0; i < m.rows * m.cols; ++i) m.cost.push_back(u(rng));
    const auto a = solve_assignment(m, 1e9);
    double total = 0;
    std::vector<int> seen;
    for (int r = 0; r < m.rows; ++r) {
      ASSERT_GE(a[static_cast<std::size_t>(r)], 0);
      total += m.at(r, a[static_cast<std::size_t>(r)]);
      seen.push_back(a[static_cast<std::size_t>(r)]);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(std::unique(seen.begin(), seen.end()), seen.end());
    EXPECT_NEAR(total, brute_force(m), 1e-9);
  }
}

TEST(Assignment, TallMatricesAndGates) {
  // 3 rows, 2 columns: the cheapest two rows win; a gated pair is never used.
  CostMatrix m{3, 2, {1, 100, 5, 2, 0.5, 100}};
  auto a = solve_assignment(m, 50);
  EXPECT_EQ(a[0], -1);
  EXPECT_EQ(a[1], 1);
  EXPECT_EQ(a[2], 0);
  CostMatrix all_gated{2, 2, {60, 70, 80, 90}};
  a = solve_assignment(all_gated, 50);
  EXPECT_EQ(a[0], -1);
  EXPECT_EQ(a[1], -1);
  EXPECT_TRUE(solve_assignment(CostMatrix{0, 3, {}}, 1).empty());
}
