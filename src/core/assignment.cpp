#include "egotrack/core/assignment.hpp"

#include <algorithm>
#include <limits>

namespace egotrack {

std::vector<int> solve_assignment(const CostMatrix& m, double forbidden) {
  std::vector<int> row_to_col;
  AssignmentWorkspace workspace;
  solve_assignment(m, forbidden, row_to_col, workspace);
  return row_to_col;
}

void solve_assignment(const CostMatrix& m, double forbidden, std::vector<int>& row_to_col,
                      AssignmentWorkspace& workspace) {
  row_to_col.assign(static_cast<std::size_t>(m.rows), -1);
  if (m.rows == 0 || m.cols == 0) return;

  // The potential-based Hungarian method needs rows <= cols: transpose when not.
  const bool transposed = m.rows > m.cols;
  const int n = transposed ? m.cols : m.rows;
  const int k = transposed ? m.rows : m.cols;
  // Forbidden pairs get a large finite cost so that a complete assignment always exists;
  // they are dropped afterwards.
  const double big = [&] {
    double hi = 0.0;
    for (double c : m.cost) {
      if (c < forbidden) hi = std::max(hi, std::abs(c));
    }
    return (hi + 1.0) * (n + 1);
  }();
  auto cost = [&](int i, int j) {  // 1-based i in [1, n], j in [1, k]
    const double c = transposed ? m.at(j - 1, i - 1) : m.at(i - 1, j - 1);
    return c >= forbidden ? big : c;
  };

  const double inf = std::numeric_limits<double>::infinity();
  auto& [u, v, minv, p, way, used] = workspace;
  u.assign(static_cast<std::size_t>(n) + 1, 0.0);
  v.assign(static_cast<std::size_t>(k) + 1, 0.0);
  p.assign(static_cast<std::size_t>(k) + 1, 0);
  way.assign(static_cast<std::size_t>(k) + 1, 0);
  minv.resize(static_cast<std::size_t>(k) + 1);
  used.resize(static_cast<std::size_t>(k) + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= k; ++j) {
        if (used[j]) continue;
        const double cur = cost(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= k; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }

  for (int j = 1; j <= k; ++j) {
    if (p[j] == 0) continue;
    const int r = transposed ? j - 1 : p[j] - 1;
    const int c = transposed ? p[j] - 1 : j - 1;
    if (m.at(r, c) < forbidden) row_to_col[static_cast<std::size_t>(r)] = c;
  }
}

}  // namespace egotrack
