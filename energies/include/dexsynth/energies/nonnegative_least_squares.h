#pragma once
// Regularised non-negative least squares in wrench space:
//   minimise ||G x - w||^2 + cost ||x||^2  subject to  x >= 0,
// G with 6 rows (one column per contact-force direction), cost > 0. The wrench term solves one per target
// wrench and energy evaluation, so it must cost microseconds. It is solved exactly through its dual in
// wrench space (six unknowns whatever the number of columns; see the source), where on a free set F the
// solution is x_F = G_F^T (cost I + G_F G_F^T)^-1 w by the push-through identity. Eigen 3.4 has no NNLS
// (it arrives in 3.4.90), and a general QP library would cost its set-up.

#include <vector>

#include <Eigen/Core>

namespace dexsynth {

using WrenchMatrix = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Wrench = Eigen::Matrix<double, 6, 1>;

struct NonnegativeLeastSquaresResult {
  Eigen::VectorXd x;
  std::vector<int> free;  ///< indices of the positive entries of x, ascending
  /// cost I + G_F G_F^T on the final free set: the Hessian (times cost) of the dual at the solution, and
  /// with it (cost I + G_F^T G_F)^-1 y = (y - G_F^T M^-1 G_F y) / cost on the free set.
  Eigen::Matrix<double, 6, 6> free_gram = Eigen::Matrix<double, 6, 6>::Zero();
  int iterations = 0;
  bool converged = true;  ///< false when the iteration limit (3 x columns + 20) was reached
};

/// Solves the programme above. Throws nothing; cost must be positive (not checked).
NonnegativeLeastSquaresResult solve_nonnegative_least_squares(const WrenchMatrix& G, const Wrench& w,
                                                              double cost);

}  // namespace dexsynth
