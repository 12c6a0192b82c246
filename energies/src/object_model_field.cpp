#include "dexsynth/energies/object_model_field.h"

#include "dexsynth/core/error.h"

namespace dexsynth {

const char* to_string(DistanceMode query) {
  switch (query) {
    case DistanceMode::kCached:
      return "cached";
    case DistanceMode::kExact:
      return "exact";
    case DistanceMode::kAnalytic:
      return "analytic";
  }
  return "unknown";
}

ObjectModelField::ObjectModelField(const ObjectModel& model, DistanceMode query)
    : model_(model),
      mode_(query),
      centre_of_mass_(model.mass_properties().center_of_mass),
      length_scale_(0.5 * (model.max_corner() - model.min_corner()).norm()) {
  require_input(query != DistanceMode::kCached || model.has_grid(),
                "object '" + model.name() + "': the cached distance query needs a distance grid");
  require_input(query != DistanceMode::kAnalytic || model.shape().has_value(),
                "object '" + model.name() + "': the analytic distance query needs a procedural object");
}

DistanceMode ObjectModelField::default_mode(const ObjectModel& model) {
  if (model.shape()) return DistanceMode::kAnalytic;
  return model.has_grid() ? DistanceMode::kCached : DistanceMode::kExact;
}

namespace {

/// The grid's piecewise-trilinear distance evaluated in double precision from its nodes, with the exact
/// gradient and Hessian of that interpolant (its diagonal is zero inside a cell). Consistent derivatives
/// are what solvers and derivative checks need; the grid's own gradient is a blend of node normals.
/// `p_O` must lie in the grid's box.
void trilinear(const DistanceGrid& grid, const Eigen::Vector3d& p_O, double& value, Eigen::Vector3d* gradient,
               Eigen::Matrix3d* hessian) {
  const Eigen::Vector3d u = (p_O - grid.origin()) / grid.cell_size();
  const Eigen::Vector3i cells = grid.size() - Eigen::Vector3i::Ones();
  const Eigen::Vector3i corner = u.cast<int>().cwiseMax(0).cwiseMin(cells - Eigen::Vector3i::Ones());
  const Eigen::Vector3d t = u - corner.cast<double>();
  double d[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) d[a][b][c] = grid.node(corner.x() + a, corner.y() + b, corner.z() + c)[0];
  const double w[3][2] = {{1 - t.x(), t.x()}, {1 - t.y(), t.y()}, {1 - t.z(), t.z()}};
  const double dw[2] = {-1.0, 1.0};
  value = 0.0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  double hxy = 0, hxz = 0, hyz = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        const double v = d[a][b][c];
        value += v * w[0][a] * w[1][b] * w[2][c];
        g.x() += v * dw[a] * w[1][b] * w[2][c];
        g.y() += v * w[0][a] * dw[b] * w[2][c];
        g.z() += v * w[0][a] * w[1][b] * dw[c];
        hxy += v * dw[a] * dw[b] * w[2][c];
        hxz += v * dw[a] * w[1][b] * dw[c];
        hyz += v * w[0][a] * dw[b] * dw[c];
      }
  const double inverse_cell = 1.0 / grid.cell_size();
  if (gradient) *gradient = g * inverse_cell;
  if (hessian) {
    *hessian << 0, hxy, hxz, hxy, 0, hyz, hxz, hyz, 0;
    *hessian *= inverse_cell * inverse_cell;
  }
}

/// Inside the grid box the trilinear interpolant; beyond it, the value at the nearest point q of the box
/// plus the distance to q. Continuous, an upper bound on the true distance outside, and differentiable
/// with consistent derivatives: clamped axes follow (p - q) / |p - q|, the others the interpolant at q.
void cached_distance(const DistanceGrid& grid, const Eigen::Vector3d& p_O, double& value,
                     Eigen::Vector3d* gradient, Eigen::Matrix3d* hessian) {
  const Eigen::Vector3d q = p_O.cwiseMax(grid.origin()).cwiseMin(grid.upper_corner());
  trilinear(grid, q, value, gradient, hessian);
  const Eigen::Vector3d offset = p_O - q;
  const double outside = offset.norm();
  if (outside == 0.0) return;
  value += outside;
  const Eigen::Vector3d n = offset / outside;
  for (int k = 0; k < 3; ++k) {
    if (offset[k] == 0.0) continue;  // an axis inside the box keeps the interpolant's derivative
    if (gradient) (*gradient)[k] = n[k];
    if (hessian) hessian->row(k).setZero(), hessian->col(k).setZero();
  }
  if (hessian) {
    const Eigen::Matrix3d radial = (Eigen::Matrix3d::Identity() - n * n.transpose()) / outside;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (offset[a] != 0.0 && offset[b] != 0.0) (*hessian)(a, b) = radial(a, b);
  }
}

}  // namespace

double ObjectModelField::signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                                         Eigen::Matrix3d* hessian) const {
  switch (mode_) {
    case DistanceMode::kCached: {
      double value;
      cached_distance(model_.grid(), p_O, value, gradient, hessian);
      return value;
    }
    case DistanceMode::kExact: {
      const double value = model_.signed_distance(p_O, gradient);
      if (hessian) *hessian = hessian_by_differences(p_O, 1e-6);
      return value;
    }
    case DistanceMode::kAnalytic: {
      const double value = model_.shape()->signed_distance(p_O, gradient);
      if (hessian) *hessian = hessian_by_differences(p_O, 1e-6);
      return value;
    }
  }
  return 0.0;
}

}  // namespace dexsynth
