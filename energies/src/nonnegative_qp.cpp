#include "dexsynth/energies/nonnegative_qp.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace dexsynth {
namespace {

/// z minimising the objective with only the entries in `free` allowed to be non-zero.
Eigen::VectorXd solve_on(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const std::vector<int>& free) {
  const int k = static_cast<int>(free.size());
  Eigen::MatrixXd H_free(k, k);
  Eigen::VectorXd g_free(k);
  for (int a = 0; a < k; ++a) {
    g_free[a] = g[free[a]];
    for (int b = 0; b < k; ++b) H_free(a, b) = H(free[a], free[b]);
  }
  const Eigen::VectorXd z_free = H_free.llt().solve(g_free);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(g.size());
  for (int a = 0; a < k; ++a) z[free[a]] = z_free[a];
  return z;
}

}  // namespace

NonnegativeQpResult solve_nonnegative_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g) {
  const int n = static_cast<int>(g.size());
  NonnegativeQpResult result;
  result.x = Eigen::VectorXd::Zero(n);
  std::vector<bool> is_free(n, false);
  // Scale of the multipliers: below this a descent direction is round-off.
  const double tolerance = 1e-13 * (1.0 + g.cwiseAbs().maxCoeff());
  const int limit = 3 * n + 3;
  const auto free_list = [&] {
    std::vector<int> list;
    for (int j = 0; j < n; ++j)
      if (is_free[j]) list.push_back(j);
    return list;
  };
  while (result.iterations < limit) {
    // Lawson-Hanson's dual vector: the negative gradient. At the optimum it is <= 0 off the free set.
    const Eigen::VectorXd w = g - H * result.x;
    int enter = -1;
    double best = tolerance;
    for (int j = 0; j < n; ++j)
      if (!is_free[j] && w[j] > best) {
        best = w[j];
        enter = j;
      }
    if (enter < 0) break;
    is_free[enter] = true;
    bool entered = true;
    while (result.iterations < limit) {
      ++result.iterations;
      const Eigen::VectorXd z = solve_on(H, g, free_list());
      if (entered && z[enter] <= 0.0) {
        // Round-off let a variable in that cannot grow: the point is optimal to working precision.
        is_free[enter] = false;
        result.free = free_list();
        return result;
      }
      entered = false;
      double step = 1.0;
      for (int j = 0; j < n; ++j)
        if (is_free[j] && z[j] <= 0.0) step = std::min(step, result.x[j] / (result.x[j] - z[j]));
      result.x += step * (z - result.x);
      if (step >= 1.0) break;
      // The entries the step stopped at leave the free set.
      for (int j = 0; j < n; ++j)
        if (is_free[j] && result.x[j] <= tolerance * 1e-3) {
          is_free[j] = false;
          result.x[j] = 0.0;
        }
    }
  }
  result.converged = result.iterations < limit;
  result.free = free_list();
  for (int j = 0; j < n; ++j)
    if (!is_free[j]) result.x[j] = 0.0;
  return result;
}

}  // namespace dexsynth
