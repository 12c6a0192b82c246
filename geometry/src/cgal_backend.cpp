// The only CGAL translation unit (each costs ~25 s and 1 GB to compile): keep CGAL here.

#include "cgal_backend.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <stdexcept>

namespace dexsynth::detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Segment = Kernel::Segment_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point to_point(const Eigen::Vector3d& p) { return Point(p.x(), p.y(), p.z()); }

Point vertex(const TriangleMesh& mesh, int face, int k) {
  const int v = mesh.faces(face, k);
  return Point(mesh.vertices(v, 0), mesh.vertices(v, 1), mesh.vertices(v, 2));
}

Triangle triangle(const TriangleMesh& mesh, int face) {
  return Triangle(vertex(mesh, face, 0), vertex(mesh, face, 1), vertex(mesh, face, 2));
}

}  // namespace

struct ClosestPointTree::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
};

ClosestPointTree::ClosestPointTree(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->triangles.reserve(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) impl_->triangles.push_back(triangle(mesh, f));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  // Built now, not lazily on the first query, so concurrent queries never race on it.
  impl_->tree.accelerate_distance_queries();
}

ClosestPointTree::~ClosestPointTree() = default;

void ClosestPointTree::closest(const Eigen::Vector3d& p, Eigen::Vector3d& closest_point, int& face) const {
  const auto [point, primitive] = impl_->tree.closest_point_and_primitive(to_point(p));
  closest_point = Eigen::Vector3d(point.x(), point.y(), point.z());
  face = static_cast<int>(primitive - impl_->triangles.cbegin());
}

TriangleMesh convex_hull(const Points3& points) {
  std::vector<Point> input;
  input.reserve(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    input.emplace_back(points(i, 0), points(i, 1), points(i, 2));
  CGAL::Surface_mesh<Point> hull;
  CGAL::convex_hull_3(input.begin(), input.end(), hull);
  // The hull's vertex and face order follows memory addresses inside CGAL, so it changes from call to
  // call; MuJoCo's collisions depend on vertex order. Sorted vertices and faces make the same points
  // give the same mesh in every process.
  std::vector<CGAL::Surface_mesh<Point>::Vertex_index> vertices(hull.vertices().begin(),
                                                                hull.vertices().end());
  auto coordinates = [&](CGAL::Surface_mesh<Point>::Vertex_index v) {
    const Point& p = hull.point(v);
    return std::array<double, 3>{p.x(), p.y(), p.z()};
  };
  std::sort(vertices.begin(), vertices.end(),
            [&](auto a, auto b) { return coordinates(a) < coordinates(b); });
  TriangleMesh out;
  out.vertices.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  std::vector<int> index(hull.num_vertices(), -1);
  for (size_t i = 0; i < vertices.size(); ++i) {
    const std::array<double, 3> p = coordinates(vertices[i]);
    out.vertices.row(static_cast<Eigen::Index>(i)) = Eigen::Vector3d(p[0], p[1], p[2]);
    index[vertices[i].idx()] = static_cast<int>(i);
  }
  std::vector<std::array<int, 3>> faces;
  for (auto f : hull.faces()) {
    std::vector<int> polygon;
    for (auto v : CGAL::vertices_around_face(hull.halfedge(f), hull)) polygon.push_back(index[v.idx()]);
    for (size_t k = 1; k + 1 < polygon.size(); ++k) {
      std::array<int, 3> face{polygon[0], polygon[k], polygon[k + 1]};
      // Smallest index first, orientation kept.
      std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
      faces.push_back(face);
    }
  }
  std::sort(faces.begin(), faces.end());
  out.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    out.faces.row(static_cast<Eigen::Index>(f)) << faces[f][0], faces[f][1], faces[f][2];
  return out;
}

std::vector<std::pair<int, int>> self_intersecting_faces(const TriangleMesh& mesh, int max_pairs) {
  using Box =
      CGAL::Box_intersection_d::Box_with_handle_d<double, 3, int, CGAL::Box_intersection_d::ID_EXPLICIT>;
  std::vector<Box> boxes;
  std::vector<Triangle> triangles;
  boxes.reserve(mesh.num_faces());
  triangles.reserve(mesh.num_faces());
  for (int f = 0; f < mesh.num_faces(); ++f) {
    triangles.push_back(triangle(mesh, f));
    boxes.emplace_back(triangles.back().bbox(), f);
  }
  std::vector<std::pair<int, int>> found;
  struct Done {};
  auto report = [&](const Box& box_a, const Box& box_b) {
    const int a = box_a.handle(), b = box_b.handle();
    std::array<int, 3> va{mesh.faces(a, 0), mesh.faces(a, 1), mesh.faces(a, 2)};
    std::array<int, 3> vb{mesh.faces(b, 0), mesh.faces(b, 1), mesh.faces(b, 2)};
    int shared = 0, shared_a[3], shared_b[3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (va[i] == vb[j]) shared_a[shared] = i, shared_b[shared] = j, ++shared;
    bool intersects = false;
    if (shared == 0) {
      intersects = CGAL::do_intersect(triangles[a], triangles[b]);
    } else if (shared == 1) {
      // Touching at one vertex is fine; the edge opposite it must not cross the other triangle.
      const int ia = shared_a[0], ib = shared_b[0];
      const Segment edge_a(triangles[a][(ia + 1) % 3], triangles[a][(ia + 2) % 3]);
      const Segment edge_b(triangles[b][(ib + 1) % 3], triangles[b][(ib + 2) % 3]);
      intersects = CGAL::do_intersect(edge_a, triangles[b]) || CGAL::do_intersect(edge_b, triangles[a]);
    } else if (shared == 2) {
      // Sharing an edge: they overlap only when coplanar with both free vertices on the same side.
      const Point& p = triangles[a][shared_a[0]];
      const Point& q = triangles[a][shared_a[1]];
      const Point& r = triangles[a][3 - shared_a[0] - shared_a[1]];
      const Point& s = triangles[b][3 - shared_b[0] - shared_b[1]];
      intersects = CGAL::coplanar(p, q, r, s) && CGAL::coplanar_orientation(p, q, r, s) == CGAL::POSITIVE;
    }
    if (intersects) {
      found.emplace_back(std::min(a, b), std::max(a, b));
      if (static_cast<int>(found.size()) >= max_pairs) throw Done{};
    }
  };
  try {
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), report);
  } catch (const Done&) {
  }
  std::sort(found.begin(), found.end());
  return found;
}

}  // namespace dexsynth::detail
