#pragma once
// What the energies read of an object: a signed distance field in the object frame O (= world), its
// derivatives, and the reference point and length that make force closure independent of the mesh origin.

#include <Eigen/Core>

namespace dexsynth {

class ObjectField {
 public:
  virtual ~ObjectField() = default;

  /// Signed distance at p_O (negative inside). When `gradient` is non-null it receives dphi/dp (the outward
  /// normal where |grad| = 1); when `hessian` is non-null, d^2phi/dp^2. Both may be null.
  virtual double signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                                 Eigen::Matrix3d* hessian) const = 0;

  /// The torque reference of force closure: the object's centre of mass.
  virtual Eigen::Vector3d centre_of_mass() const = 0;
  /// Length that makes torques comparable to forces (e.g. the radius of gyration or half the bounding
  /// diagonal), in metres.
  virtual double length_scale() const = 0;

 protected:
  /// Hessian by central differences of the gradient, for fields without an analytic one.
  Eigen::Matrix3d hessian_by_differences(const Eigen::Vector3d& p_O, double step = 1e-5) const;
};

/// The exact field of a sphere: the closed-form oracle of tests and a demo object.
class SphereField final : public ObjectField {
 public:
  SphereField(const Eigen::Vector3d& centre, double radius) : centre_(centre), radius_(radius) {}
  double signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                         Eigen::Matrix3d* hessian) const override;
  Eigen::Vector3d centre_of_mass() const override { return centre_; }
  double length_scale() const override { return radius_; }

 private:
  Eigen::Vector3d centre_;
  double radius_;
};

/// A box with rounded edges (Minkowski sum of an inner box and a ball): a smooth field, since sharp edges
/// stall smooth solvers (DESIGN.md). `half_extents` are the outer half sizes, `rounding` the edge radius.
class RoundedBoxField final : public ObjectField {
 public:
  RoundedBoxField(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents, double rounding);
  double signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                         Eigen::Matrix3d* hessian) const override;
  Eigen::Vector3d centre_of_mass() const override { return centre_; }
  double length_scale() const override { return half_extents_.norm(); }

 private:
  Eigen::Vector3d centre_, half_extents_;
  double rounding_;
};

}  // namespace dexsynth
