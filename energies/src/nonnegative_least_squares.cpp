#include "dexsynth/energies/nonnegative_least_squares.h"

#include <Eigen/Cholesky>

namespace dexsynth {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// cost I + the sum of g_j g_j^T over the columns with s_j > 0.
Matrix6d active_gram(const WrenchMatrix& G, const Eigen::VectorXd& s, double cost) {
  Matrix6d M = cost * Matrix6d::Identity();
  for (int j = 0; j < s.size(); ++j)
    if (s[j] > 0.0) M.noalias() += G.col(j) * G.col(j).transpose();
  return M;
}

}  // namespace

// The dual in wrench space. At the optimum x = max(0, G^T y) / cost with y = w - G x the residual, and y
// is the minimiser of the strictly convex, piecewise quadratic
//   phi(y) = 1/2 |y|^2 - w^T y + 1/(2 cost) sum_j max(0, g_j^T y)^2.
// Newton's method on phi (its Hessian on the piece where the columns A push, A = {j: g_j^T y > 0}, is
// (cost I + G_A G_A^T) / cost) with a backtracking line search converges; once a full step lands on the
// piece it was computed on, that point is the exact minimiser. Each step costs a 6 x 6 factorisation and
// two products with G, where Lawson-Hanson's active set grows one column at a time.
NonnegativeLeastSquaresResult solve_nonnegative_least_squares(const WrenchMatrix& G, const Wrench& w,
                                                              double cost) {
  const int n = static_cast<int>(G.cols());
  NonnegativeLeastSquaresResult result;
  const auto objective = [&](const Wrench& y, Eigen::VectorXd& s) {
    s.noalias() = G.transpose() * y;
    return 0.5 * y.squaredNorm() - w.dot(y) + 0.5 / cost * s.cwiseMax(0.0).squaredNorm();
  };
  Wrench y = w;  // x = 0
  Eigen::VectorXd s(n), s_trial(n);
  double value = objective(y, s);
  const int limit = 3 * n + 20;
  result.converged = false;
  Matrix6d M;
  bool M_is_current = false;  // M is the gram of s's active set (the answer's free_gram, when it ends so)
  while (result.iterations < limit) {
    ++result.iterations;
    M = active_gram(G, s, cost);
    M_is_current = true;
    const Wrench gradient = y - w + G * s.cwiseMax(0.0) / cost;
    if (gradient.norm() <= 1e-15 * (1.0 + w.norm())) {
      result.converged = true;
      break;
    }
    const Wrench step = -cost * Eigen::LLT<Matrix6d>(M).solve(gradient);
    const double slope = gradient.dot(step);
    double t = 1.0, trial_value = 0.0;
    Wrench trial;
    for (int halving = 0; halving < 60; ++halving, t *= 0.5) {
      trial = y + t * step;
      trial_value = objective(trial, s_trial);
      if (trial_value <= value + 1e-4 * t * slope) break;
    }
    if (!(trial_value < value) && t < 1.0) {
      // No decrease left to find: y is the minimiser to working precision.
      result.converged = true;
      break;
    }
    const bool same_piece = ((s.array() > 0.0) == (s_trial.array() > 0.0)).all();
    y = trial;
    value = trial_value;
    s.swap(s_trial);
    M_is_current = same_piece;
    if (t == 1.0 && same_piece) {
      result.converged = true;
      break;
    }
  }
  result.x = s.cwiseMax(0.0) / cost;
  for (int j = 0; j < n; ++j)
    if (s[j] > 0.0) result.free.push_back(j);
  result.free_gram = M_is_current ? M : active_gram(G, s, cost);
  return result;
}

}  // namespace dexsynth
