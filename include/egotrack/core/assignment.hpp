#pragma once
/// @file assignment.hpp
/// Minimum-cost assignment (the Hungarian method, O(n^2 m)) for track association and for
/// the evaluation's matching of ground truth to results.

#include <vector>

namespace egotrack {

/// Row-major cost matrix of `rows` x `cols`.
struct CostMatrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> cost;  ///< rows * cols entries.
  [[nodiscard]] double at(int r, int c) const { return cost[static_cast<std::size_t>(r) * cols + c]; }
};

/// Scratch memory of solve_assignment, reused across calls (a tracker assigns every frame).
struct AssignmentWorkspace {
  std::vector<double> u, v, minv;
  std::vector<int> p, way;
  std::vector<char> used;
};

/// Assigns rows to columns to minimise the total cost. Pairs whose cost is at least
/// `forbidden` are never assigned (the gate). Returns, for each row, its column or -1.
/// Works for any shape (rows > cols leaves rows unassigned, and the other way round).
[[nodiscard]] std::vector<int> solve_assignment(const CostMatrix& m, double forbidden);

/// The same into `row_to_col` (resized to m.rows), with scratch from `workspace`: no
/// allocation once both have held a problem this large.
void solve_assignment(const CostMatrix& m, double forbidden, std::vector<int>& row_to_col,
                      AssignmentWorkspace& workspace);

}  // namespace egotrack
