#include "dexsynth/geometry/shape.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"

namespace dexsynth {

const char* to_string(ShapeType type) {
  switch (type) {
    case ShapeType::kBox:
      return "box";
    case ShapeType::kSphere:
      return "sphere";
    case ShapeType::kCylinder:
      return "cylinder";
    case ShapeType::kMesh:
      return "mesh";
  }
  return "unknown";
}

Shape Shape::box(const Eigen::Vector3d& size) {
  require_input(size.allFinite() && (size.array() > 0).all(), "box: every edge length must be positive");
  Shape shape;
  shape.type = ShapeType::kBox;
  shape.box_size = size;
  return shape;
}

Shape Shape::sphere(double radius) {
  require_input(std::isfinite(radius) && radius > 0, "sphere: radius must be positive");
  Shape shape;
  shape.type = ShapeType::kSphere;
  shape.radius = radius;
  return shape;
}

Shape Shape::cylinder(double radius, double length) {
  require_input(std::isfinite(radius) && radius > 0, "cylinder: radius must be positive");
  require_input(std::isfinite(length) && length > 0, "cylinder: length must be positive");
  Shape shape;
  shape.type = ShapeType::kCylinder;
  shape.radius = radius;
  shape.length = length;
  return shape;
}

Shape Shape::from_mesh(std::shared_ptr<const TriangleMesh> mesh, std::string path) {
  require_input(mesh && mesh->num_faces() > 0, "mesh shape '" + path + "': no triangles");
  Shape shape;
  shape.type = ShapeType::kMesh;
  shape.mesh = std::move(mesh);
  shape.mesh_path = std::move(path);
  return shape;
}

double Shape::surface_area() const {
  constexpr double pi = std::numbers::pi;
  switch (type) {
    case ShapeType::kBox:
      return 2.0 * (box_size.x() * box_size.y() + box_size.y() * box_size.z() + box_size.z() * box_size.x());
    case ShapeType::kSphere:
      return 4.0 * pi * radius * radius;
    case ShapeType::kCylinder:
      return 2.0 * pi * radius * (radius + length);
    case ShapeType::kMesh:
      return mesh->surface_area();
  }
  return 0.0;
}

TriangleMesh Shape::tessellate(int segments) const {
  constexpr double pi = std::numbers::pi;
  segments = std::max(segments, 4);
  TriangleMesh out;
  switch (type) {
    case ShapeType::kMesh:
      return *mesh;
    case ShapeType::kBox: {
      const Eigen::Vector3d h = 0.5 * box_size;
      out.vertices.resize(8, 3);
      for (int i = 0; i < 8; ++i)
        out.vertices.row(i) =
            Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
      out.faces.resize(12, 3);
      out.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
          1, 3, 5, 3, 7, 5;
      return out;
    }
    case ShapeType::kSphere: {
      const int rings = segments / 2;
      out.vertices.resize(2 + (rings - 1) * segments, 3);
      out.vertices.row(0) = Eigen::Vector3d(0, 0, radius);
      out.vertices.row(1) = Eigen::Vector3d(0, 0, -radius);
      for (int r = 1; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
          const double theta = pi * r / rings, phi = 2 * pi * s / segments;
          out.vertices.row(2 + (r - 1) * segments + s) =
              radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                       std::cos(theta));
        }
      auto ring_vertex = [&](int r, int s) { return 2 + (r - 1) * segments + (s % segments); };
      out.faces.resize(2 * segments * (rings - 1), 3);
      int f = 0;
      for (int s = 0; s < segments; ++s) {
        out.faces.row(f++) << 0, ring_vertex(1, s), ring_vertex(1, s + 1);
        out.faces.row(f++) << 1, ring_vertex(rings - 1, s + 1), ring_vertex(rings - 1, s);
      }
      for (int r = 1; r + 1 < rings; ++r)
        for (int s = 0; s < segments; ++s) {
          out.faces.row(f++) << ring_vertex(r, s), ring_vertex(r + 1, s), ring_vertex(r + 1, s + 1);
          out.faces.row(f++) << ring_vertex(r, s), ring_vertex(r + 1, s + 1), ring_vertex(r, s + 1);
        }
      return out;
    }
    case ShapeType::kCylinder: {
      const double h = 0.5 * length;
      out.vertices.resize(2 + 2 * segments, 3);
      out.vertices.row(0) = Eigen::Vector3d(0, 0, h);
      out.vertices.row(1) = Eigen::Vector3d(0, 0, -h);
      for (int s = 0; s < segments; ++s) {
        const double phi = 2 * pi * s / segments;
        out.vertices.row(2 + s) = Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), h);
        out.vertices.row(2 + segments + s) =
            Eigen::Vector3d(radius * std::cos(phi), radius * std::sin(phi), -h);
      }
      out.faces.resize(4 * segments, 3);
      for (int s = 0; s < segments; ++s) {
        const int top0 = 2 + s, top1 = 2 + (s + 1) % segments;
        const int bottom0 = top0 + segments, bottom1 = top1 + segments;
        out.faces.row(4 * s + 0) << 0, top0, top1;
        out.faces.row(4 * s + 1) << 1, bottom1, bottom0;
        out.faces.row(4 * s + 2) << top0, bottom0, bottom1;
        out.faces.row(4 * s + 3) << top0, bottom1, top1;
      }
      return out;
    }
  }
  return out;
}

SurfaceSamples sample_surface(const TriangleMesh& mesh, int count, Random& random) {
  require_input(count >= 0, "sample_surface: count must be non-negative");
  require_input(mesh.num_faces() > 0 || count == 0, "sample_surface: mesh has no faces");
  std::vector<double> cumulative_area(mesh.num_faces());
  double total = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) cumulative_area[f] = total += mesh.face_area_vector(f).norm();
  require_input(total > 0 || count == 0, "sample_surface: mesh has zero surface area");
  SurfaceSamples samples;
  samples.points.resize(count, 3);
  samples.normals.resize(count, 3);
  for (int i = 0; i < count; ++i) {
    const double target = random.uniform() * total;
    int face = static_cast<int>(std::upper_bound(cumulative_area.begin(), cumulative_area.end(), target) -
                                cumulative_area.begin());
    face = std::min(face, mesh.num_faces() - 1);
    // Uniform barycentric coordinates by folding the unit square onto the triangle.
    double u = random.uniform(), v = random.uniform();
    if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(face, 0));
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(face, 1));
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(face, 2));
    samples.points.row(i) = a + u * (b - a) + v * (c - a);
    samples.normals.row(i) = mesh.face_area_vector(face).normalized();
  }
  return samples;
}

SurfaceSamples sample_surface(const Shape& shape, int count, Random& random) {
  if (shape.type == ShapeType::kMesh) return sample_surface(*shape.mesh, count, random);
  require_input(count >= 0, "sample_surface: count must be non-negative");
  constexpr double pi = std::numbers::pi;
  SurfaceSamples samples;
  samples.points.resize(count, 3);
  samples.normals.resize(count, 3);
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d p, n;
    if (shape.type == ShapeType::kSphere) {
      n = random.unit_vector();
      p = shape.radius * n;
    } else if (shape.type == ShapeType::kBox) {
      const Eigen::Vector3d s = shape.box_size;
      const double face_areas[3] = {s.y() * s.z(), s.z() * s.x(), s.x() * s.y()};
      const double pick = random.uniform() * (face_areas[0] + face_areas[1] + face_areas[2]);
      const int axis = pick < face_areas[0] ? 0 : (pick < face_areas[0] + face_areas[1] ? 1 : 2);
      const double sign = random.uniform() < 0.5 ? -1.0 : 1.0;
      for (int k = 0; k < 3; ++k) p[k] = (random.uniform() - 0.5) * s[k];
      p[axis] = 0.5 * sign * s[axis];
      n = Eigen::Vector3d::Zero();
      n[axis] = sign;
    } else {  // cylinder
      const double side = 2 * pi * shape.radius * shape.length, cap = pi * shape.radius * shape.radius;
      const double pick = random.uniform() * (side + 2 * cap);
      const double phi = 2 * pi * random.uniform();
      if (pick < side) {
        n = Eigen::Vector3d(std::cos(phi), std::sin(phi), 0);
        p = shape.radius * n;
        p.z() = (random.uniform() - 0.5) * shape.length;
      } else {
        const double r = shape.radius * std::sqrt(random.uniform());  // uniform over the disc
        const double sign = pick < side + cap ? 1.0 : -1.0;
        p = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), 0.5 * sign * shape.length);
        n = Eigen::Vector3d(0, 0, sign);
      }
    }
    samples.points.row(i) = p;
    samples.normals.row(i) = n;
  }
  return samples;
}

std::vector<int> farthest_point_sampling(const Points3& points, int count, int first_index) {
  const int n = static_cast<int>(points.rows());
  count = std::clamp(count, 0, n);
  std::vector<int> chosen;
  if (count == 0) return chosen;
  require_input(first_index >= 0 && first_index < n, "farthest_point_sampling: first_index out of range");
  chosen.reserve(count);
  std::vector<double> distance(n, std::numeric_limits<double>::infinity());
  int next = first_index;
  for (int k = 0; k < count; ++k) {
    chosen.push_back(next);
    const Eigen::RowVector3d p = points.row(next);
    int farthest = 0;
    double farthest_distance = -1.0;
    for (int i = 0; i < n; ++i) {
      distance[i] = std::min(distance[i], (points.row(i) - p).squaredNorm());
      if (distance[i] > farthest_distance) farthest_distance = distance[i], farthest = i;
    }
    next = farthest;
  }
  return chosen;
}

}  // namespace dexsynth
