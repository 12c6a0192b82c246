#pragma once
// Generalised winding number of a triangle mesh (Jacobson et al. 2013): 1 inside a closed outward mesh,
// 0 outside, and a smooth value in between for open or messy meshes, so w > 1/2 is an inside test that
// does not need a closed mesh. The fast version is hierarchical (Barill et al. 2018, with the
// second-order far-field term).

#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// Exact winding number: the sum of every face's signed solid angle over 4 pi. O(faces).
double winding_number(const TriangleMesh& mesh, const Eigen::Vector3d& p);

/// A bounding-volume hierarchy over the faces with a dipole (area-weighted normal) per node. A node seen
/// from farther than `accuracy` times its radius contributes its dipole, otherwise its children (faces
/// exactly). Immutable; queries are thread-safe.
class WindingNumberTree {
 public:
  WindingNumberTree() = default;
  explicit WindingNumberTree(const TriangleMesh& mesh, double accuracy = 2.5);

  double operator()(const Eigen::Vector3d& p) const;
  bool empty() const { return nodes_.empty(); }

 private:
  struct Node {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< area-weighted centroid of its faces
    Eigen::Vector3d dipole = Eigen::Vector3d::Zero();  ///< sum of area x unit normal of its faces
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  ///< sum of area x normal (centroid - center)^T
    double radius_squared = 0;  ///< (accuracy x radius)^2, radius bounding its faces from `center`
    int first = 0, count = 0;   ///< faces [first, first + count) when a leaf
    int left = -1, right = -1;  ///< children, -1 for a leaf
  };
  std::vector<Node> nodes_;
  std::vector<double> corners_;  ///< 9 doubles (a, b, c) per face in tree order
};

namespace detail {
/// Solid angle over 4 pi of triangle (a, b, c) seen from the origin (a, b, c relative to the query point).
double triangle_winding(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);
/// Exact winding number over a subset of the faces.
double brute_force_winding_number(const TriangleMesh& mesh, const std::vector<int>& faces,
                                  const Eigen::Vector3d& p);
}  // namespace detail

}  // namespace dexsynth
