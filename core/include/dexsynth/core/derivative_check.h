#pragma once
// The one derivative checker every test uses: central differences against an analytic Jacobian, with
// the worst entry reported.

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include <Eigen/Core>

namespace dexsynth {

struct DerivativeCheckResult {
  /// max |analytic - numeric| over all entries, divided by max(max |analytic|, floor).
  double worst_relative_error = 0.0;
  int worst_row = -1, worst_column = -1;
  double analytic_at_worst = 0.0, numeric_at_worst = 0.0;
  Eigen::MatrixXd numeric;  ///< the finite-difference Jacobian

  std::string describe() const {
    std::ostringstream out;
    out << "worst relative error " << worst_relative_error << " at (" << worst_row << ", " << worst_column
        << "): analytic " << analytic_at_worst << ", numeric " << numeric_at_worst;
    return out.str();
  }
};

/// Compares `analytic` (m x n) with central differences of `function` (R^n -> R^m) at `x`, step
/// h_j = step * max(1, |x_j|). Errors are relative to the largest analytic entry (at least `floor`), so
/// entries that should be zero are held to the same standard as the rest.
inline DerivativeCheckResult check_derivatives(
    const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& function, const Eigen::VectorXd& x,
    const Eigen::MatrixXd& analytic, double step = 1e-6, double floor = 1e-12) {
  DerivativeCheckResult result;
  result.numeric.resize(analytic.rows(), analytic.cols());
  Eigen::VectorXd x_step = x;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = step * std::max(1.0, std::abs(x[j]));
    x_step[j] = x[j] + h;
    const Eigen::VectorXd plus = function(x_step);
    x_step[j] = x[j] - h;
    const Eigen::VectorXd minus = function(x_step);
    x_step[j] = x[j];
    result.numeric.col(j) = (plus - minus) / (2.0 * h);
  }
  const double scale = std::max(analytic.cwiseAbs().maxCoeff(), floor);
  for (Eigen::Index j = 0; j < analytic.cols(); ++j)
    for (Eigen::Index i = 0; i < analytic.rows(); ++i) {
      const double error = std::abs(analytic(i, j) - result.numeric(i, j)) / scale;
      if (error > result.worst_relative_error || result.worst_row < 0) {
        result.worst_relative_error = error;
        result.worst_row = static_cast<int>(i);
        result.worst_column = static_cast<int>(j);
        result.analytic_at_worst = analytic(i, j);
        result.numeric_at_worst = result.numeric(i, j);
      }
    }
  return result;
}

}  // namespace dexsynth
