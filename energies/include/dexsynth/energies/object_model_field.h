#pragma once
// The energies' view (ObjectField) of a geometry ObjectModel.

#include "dexsynth/energies/object_field.h"
#include "dexsynth/geometry/object_model.h"

namespace dexsynth {

enum class DistanceMode {
  kCached,    ///< the ObjectModel's distance grid, trilinear; gradient and Hessian of that interpolant
  kExact,     ///< the AABB-tree query: exact distance and gradient
  kAnalytic,  ///< the procedural shape's closed form (procedural objects only)
};
const char* to_string(DistanceMode query);

/// Wraps an ObjectModel (which must outlive it). Exact and analytic Hessians come from central differences
/// of the gradient; the cached one is the interpolant's own.
class ObjectModelField final : public ObjectField {
 public:
  /// Throws InputError when the query needs what the model lacks (a grid, a procedural shape).
  ObjectModelField(const ObjectModel& model, DistanceMode query);
  /// kAnalytic for procedural objects, kCached when the model has a grid, else kExact.
  static DistanceMode default_mode(const ObjectModel& model);

  double signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                         Eigen::Matrix3d* hessian) const override;
  Eigen::Vector3d centre_of_mass() const override { return centre_of_mass_; }
  double length_scale() const override { return length_scale_; }
  DistanceMode mode() const { return mode_; }

 private:
  const ObjectModel& model_;
  DistanceMode mode_;
  Eigen::Vector3d centre_of_mass_;
  double length_scale_;
};

}  // namespace dexsynth
