#pragma once
// The hand's collision geometry as convex hulls (half-spaces in link frames), for the penetration terms
// that DFC and DexGraspNet each check one side of: object points inside the hand, and hand points inside
// other links of the hand.

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/terms.h"
#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// A convex polytope {p : n_i . p <= d_i}, with a bounding sphere for culling; in a link frame L.
struct LinkHull {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> normals_L;  ///< unit outward face normals
  Eigen::VectorXd offsets;                                              ///< d_i
  Eigen::Vector3d centre_L = Eigen::Vector3d::Zero();
  double radius = 0.0;

  /// How deep p_L lies inside (min over faces of d_i - n_i . p; negative outside), and that face's normal.
  double depth(const Eigen::Vector3d& p_L, Eigen::Vector3d* normal_L) const;
  /// The same depth where it exceeds `floor`; otherwise some value <= floor, found as soon as one face shows
  /// it (most probes near a link are outside it, and a face or two says so). `normal_L` is set only then.
  double depth_above(const Eigen::Vector3d& p_L, double floor, Eigen::Vector3d* normal_L) const;
};

/// The half-spaces of a closed convex mesh (outward-wound), coplanar triangles merged into one face, the
/// largest faces first; degenerate triangles are skipped.
LinkHull half_spaces_of(const TriangleMesh& convex_mesh);

class HandCollisionModel {
 public:
  /// One hull per collision geometry piece (meshes: their convex hull; primitives: a tessellation's hull).
  explicit HandCollisionModel(const HandModel& hand);
  /// The same model, built once per hand (HandModel::id) and shared: building it takes seconds on hands with
  /// mesh links (LEAP 2 s), which every `synthesize` and `refine` call would otherwise pay. The last few
  /// hands' models are kept; thread-safe.
  static std::shared_ptr<const HandCollisionModel> shared(const HandModel& hand);

  const std::vector<LinkHull>& hulls(int link) const { return hulls_[link]; }
  /// Whether points of `probe_link` are checked against `hull_link`: different rigid bodies (links joined by
  /// fixed joints are one body), not parent and child bodies, and not already overlapping at the canonical
  /// configuration (overlaps built into the URDF are not the solver's to remove).
  bool checks(int probe_link, int hull_link) const { return checked_[probe_link][hull_link]; }
  /// Each link's bounding sphere (of all its hulls) in the world at `data`'s pose: centre xyz, radius
  /// (radius < 0 for links without hulls). One per evaluation: `deepest` culls whole links with it.
  std::vector<Eigen::Vector4d> world_spheres(const HandData& data) const;
  /// The links that have hulls.
  const std::vector<int>& links_with_hulls() const { return links_with_hulls_; }
  /// Deepest penetration of world point p_W into the hulls of `links` (a link whose sphere in `spheres_W`
  /// misses p_W is not visited). Returns the depth when p_W is inside some hull, with the link and world
  /// normal of the face it is measured to; otherwise -1 (not a distance) and link -1.
  double deepest(const HandData& data, const std::vector<Eigen::Vector4d>& spheres_W,
                 const Eigen::Vector3d& p_W, const std::vector<int>& links, int& link,
                 Eigen::Vector3d& normal_W) const;

 private:
  std::vector<std::vector<LinkHull>> hulls_;
  std::vector<Eigen::Vector4d> link_spheres_L_;  ///< per link: centre (link frame), radius; -1 if no hulls
  std::vector<int> links_with_hulls_;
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
  SelfPenetrationTerm(const HandCollisionModel& collision, std::vector<LinkPoint> probes);
  std::string name() const override { return "self_penetration"; }
  int num_residuals(const HandModel&, int) const override { return static_cast<int>(probes_.size()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  const HandCollisionModel& collision_;
  std::vector<LinkPoint> probes_;
  std::vector<Eigen::Vector4d> probe_spheres_L_;  ///< per link: a sphere around its probes (radius -1: none)
};

}  // namespace dexsynth
