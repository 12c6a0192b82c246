#include "dexsynth/energies/object_field.h"

#include <algorithm>
#include <cmath>

#include "dexsynth/core/error.h"

namespace dexsynth {

Eigen::Matrix3d ObjectField::hessian_by_differences(const Eigen::Vector3d& p_O, double step) const {
  Eigen::Matrix3d hessian;
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector3d plus = p_O, minus = p_O, gradient_plus, gradient_minus;
    plus[axis] += step;
    minus[axis] -= step;
    signed_distance(plus, &gradient_plus, nullptr);
    signed_distance(minus, &gradient_minus, nullptr);
    hessian.col(axis) = (gradient_plus - gradient_minus) / (2 * step);
  }
  return 0.5 * (hessian + hessian.transpose());
}

double SphereField::signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                                    Eigen::Matrix3d* hessian) const {
  const Eigen::Vector3d offset = p_O - centre_;
  const double r = offset.norm();
  // At the centre every direction is as good: pick +z so callers always get a unit gradient.
  const Eigen::Vector3d n = r > 1e-15 ? Eigen::Vector3d(offset / r) : Eigen::Vector3d::UnitZ();
  if (gradient) *gradient = n;
  if (hessian)
    *hessian = r > 1e-15 ? Eigen::Matrix3d((Eigen::Matrix3d::Identity() - n * n.transpose()) / r)
                         : Eigen::Matrix3d::Zero();
  return r - radius_;
}

RoundedBoxField::RoundedBoxField(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents,
                                 double rounding)
    : centre_(centre), half_extents_(half_extents), rounding_(rounding) {
  require_input(rounding > 0 && (half_extents.array() > rounding).all(),
                "rounded box: rounding must be positive and smaller than every half extent");
}

double RoundedBoxField::signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                                        Eigen::Matrix3d* hessian) const {
  // Distance to the inner box (half extents minus the rounding), minus the rounding.
  const Eigen::Vector3d inner = half_extents_.array() - rounding_;
  const Eigen::Vector3d local = p_O - centre_;
  const Eigen::Vector3d q = local.cwiseAbs() - inner;
  const Eigen::Vector3d outside = q.cwiseMax(0.0);
  const double outside_norm = outside.norm();
  Eigen::Index axis;
  const double inside_depth = std::min(q.maxCoeff(&axis), 0.0);
  const double distance = outside_norm + inside_depth - rounding_;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  if (outside_norm > 1e-15) {
    n = outside / outside_norm;
    // Only the coordinates beyond the inner box vary the distance: a projector on those axes.
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
    for (int k = 0; k < 3; ++k) P(k, k) = q[k] > 0 ? 1.0 : 0.0;
    H = (P - n * n.transpose()) / outside_norm;
  } else {
    n[axis] = 1.0;
  }
  for (int k = 0; k < 3; ++k)
    if (local[k] < 0) n[k] = -n[k];
  // Reflecting coordinates flips the signs of the mixed second derivatives accordingly.
  const Eigen::Vector3d sign = local.unaryExpr([](double v) { return v < 0 ? -1.0 : 1.0; });
  if (gradient) *gradient = n;
  if (hessian) *hessian = sign.asDiagonal() * H * sign.asDiagonal();
  return distance;
}

}  // namespace dexsynth
