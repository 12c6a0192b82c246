#pragma once
// Primitive and mesh shapes as URDF describes them, with area-weighted surface sampling.

#include <memory>
#include <string>

#include <Eigen/Core>

#include "dexsynth/core/random.h"
#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

enum class ShapeType { kBox, kSphere, kCylinder, kMesh };

const char* to_string(ShapeType type);

/// A shape in its own frame G. Box: centred, edge lengths `box_size`. Sphere: centred, `radius`.
/// Cylinder: centred, axis along z, `radius` and `length`. Mesh: `mesh` in G (scale already applied).
struct Shape {
  ShapeType type = ShapeType::kSphere;
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double length = 0.0;
  std::shared_ptr<const TriangleMesh> mesh;  ///< non-null exactly when type == kMesh
  std::string mesh_path;                     ///< the file `mesh` came from, for messages and exports

  static Shape box(const Eigen::Vector3d& size);
  static Shape sphere(double radius);
  static Shape cylinder(double radius, double length);
  static Shape from_mesh(std::shared_ptr<const TriangleMesh> mesh, std::string path = {});

  double surface_area() const;
  /// A triangulation of the surface; primitives use `segments` around each curved direction.
  TriangleMesh tessellate(int segments = 32) const;
};

/// Points sampled on a surface, with outward unit normals (for meshes: the face normal as wound).
struct SurfaceSamples {
  Points3 points;   ///< N x 3
  Points3 normals;  ///< N x 3
};

/// `count` points uniform over the surface area (exact for primitives, per-face for meshes).
SurfaceSamples sample_surface(const Shape& shape, int count, Random& random);
SurfaceSamples sample_surface(const TriangleMesh& mesh, int count, Random& random);

/// Farthest-point sampling: `count` row indices into `points`, starting from `first_index`, each next
/// index the point farthest from those chosen so far (ties go to the lowest index). `count` is clamped
/// to the number of points.
std::vector<int> farthest_point_sampling(const Points3& points, int count, int first_index = 0);

}  // namespace dexsynth
