#pragma once
// The one private interface to CGAL (cgal_backend.cpp is the only file that includes it): closest-point
// queries on an AABB tree, convex hulls, and self-intersection tests. Never include CGAL from a header.

#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth::detail {

/// CGAL AABB tree over the faces of a mesh, built once; `closest` is thread-safe.
class ClosestPointTree {
 public:
  explicit ClosestPointTree(const TriangleMesh& mesh);
  ~ClosestPointTree();
  ClosestPointTree(const ClosestPointTree&) = delete;
  ClosestPointTree& operator=(const ClosestPointTree&) = delete;

  /// The point of the mesh closest to `p` and the face it lies on.
  void closest(const Eigen::Vector3d& p, Eigen::Vector3d& closest_point, int& face) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Convex hull of `points` (at least 4 affinely independent), triangulated, faces outward.
TriangleMesh convex_hull(const Points3& points);

/// Pairs of faces that intersect other than along the edges or vertices they share (exact predicates).
/// Stops after `max_pairs`.
std::vector<std::pair<int, int>> self_intersecting_faces(const TriangleMesh& mesh, int max_pairs);

}  // namespace dexsynth::detail
