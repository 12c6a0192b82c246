#pragma once
// A small strictly convex quadratic programme over the non-negative orthant:
//   minimise 1/2 x^T H x - g^T x  subject to  x >= 0,  H symmetric positive definite,
// solved exactly by Lawson and Hanson's active-set method in its normal-equation form. The wrench term
// solves one per target wrench and energy evaluation, with 12 to 30 unknowns: a dense active set is
// exact in a finite number of steps and costs microseconds, where a general QP library would cost its
// set-up. Eigen 3.4 has no NNLS (it arrives in 3.4.90).

#include <vector>

#include <Eigen/Core>

namespace dexsynth {

struct NonnegativeQpResult {
  Eigen::VectorXd x;
  std::vector<int> free;  ///< indices of the positive entries of x, ascending
  int iterations = 0;
  bool converged = true;  ///< false when the iteration limit (3 x size) was reached
};

/// Solves the programme above. H must be positive definite (not checked beyond its Cholesky factors).
NonnegativeQpResult solve_nonnegative_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g);

}  // namespace dexsynth
