#pragma once
// The hand's collision geometry as convex hulls (half-spaces in link frames), for the penetration terms
// that DFC and DexGraspNet each check one side of: object points inside the hand, and hand points inside
// other links of the hand.

#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/terms.h"

namespace dexsynth {

/// A convex polytope {p : n_i . p <= d_i}, with a bounding sphere for culling; in a link frame L.
struct LinkHull {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> normals_L;  ///< unit outward face normals
  Eigen::VectorXd offsets;                                              ///< d_i
  Eigen::Vector3d centre_L = Eigen::Vector3d::Zero();
  double radius = 0.0;

  /// How deep p_L lies inside (min over faces of d_i - n_i . p; negative outside), and that face's normal.
  double depth(const Eigen::Vector3d& p_L, Eigen::Vector3d* normal_L) const;
};

class HandCollisionModel {
 public:
  /// One hull per collision geometry piece (meshes: their convex hull; primitives: a tessellation's hull).
  explicit HandCollisionModel(const HandModel& hand);

  const std::vector<LinkHull>& hulls(int link) const { return hulls_[link]; }
  /// Whether points of `probe_link` are checked against `hull_link`: different rigid bodies (links joined by
  /// fixed joints are one body), not parent and child bodies, and not already overlapping at the canonical
  /// configuration (overlaps built into the URDF are not the solver's to remove).
  bool checks(int probe_link, int hull_link) const { return checked_[probe_link][hull_link]; }
  /// Deepest penetration of world point p_W into any hull of `link` (given its pose), or of any link when
  /// `link` < 0 (skipping links `checks(probe_link, .)` excludes when probe_link >= 0). Returns the depth
  /// (<= 0 when outside everything), and the link and world normal of the face it is measured to.
  double deepest(const HandData& data, const Eigen::Vector3d& p_W, int probe_link, int& link,
                 Eigen::Vector3d& normal_W) const;

 private:
  std::vector<std::vector<LinkHull>> hulls_;
  std::vector<std::vector<bool>> checked_;
};

/// Object points inside the hand: r_j = max(0, depth of object surface point o_j in the hand's hulls).
class ObjectInHandTerm final : public EnergyTerm {
 public:
  ObjectInHandTerm(const HandCollisionModel& collision, Points3 object_points_O)
      : collision_(collision), points_(std::move(object_points_O)) {}
  std::string name() const override { return "object_in_hand"; }
  int num_residuals(const HandModel&, int) const override { return static_cast<int>(points_.rows()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  const HandCollisionModel& collision_;
  Points3 points_;
};

/// Self-penetration: r_k = max(0, depth of hand probe k inside the hulls of links it is checked against).
class SelfPenetrationTerm final : public EnergyTerm {
 public:
  SelfPenetrationTerm(const HandCollisionModel& collision, std::vector<LinkPoint> probes)
      : collision_(collision), probes_(std::move(probes)) {}
  std::string name() const override { return "self_penetration"; }
  int num_residuals(const HandModel&, int) const override { return static_cast<int>(probes_.size()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  const HandCollisionModel& collision_;
  std::vector<LinkPoint> probes_;
};

}  // namespace dexsynth
