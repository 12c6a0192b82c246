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
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

#include <Eigen/Geometry>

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

namespace {

// Coplanar facets (box sides, cylinder caps) come triangulated in an order CGAL does not fix; every
// group of edge-adjacent coplanar triangles is replaced by a fan from its smallest vertex index over its
// vertices in angular order, so the same points give the same triangles (MuJoCo's mesh inertia reads
// them).
std::vector<std::array<int, 3>> canonical_coplanar_triangulation(
    const Eigen::MatrixXd& V, const std::vector<std::array<int, 3>>& faces) {
  const int F = static_cast<int>(faces.size());
  std::vector<Eigen::Vector3d> normal(F);
  std::vector<double> offset(F);
  double scale = 0.0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) scale = std::max(scale, V.row(i).cwiseAbs().maxCoeff());
  for (int f = 0; f < F; ++f) {
    const Eigen::Vector3d a = V.row(faces[f][0]), b = V.row(faces[f][1]), c = V.row(faces[f][2]);
    normal[f] = (b - a).cross(c - a).normalized();
    offset[f] = normal[f].dot(a);
  }
  // Union-find over edges shared by coplanar triangles.
  std::vector<int> parent(F);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::map<std::pair<int, int>, int> edge_face;
  for (int f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f][k], b = faces[f][(k + 1) % 3];
      const auto key = std::minmax(a, b);
      const auto found = edge_face.find(key);
      if (found == edge_face.end()) {
        edge_face[key] = f;
        continue;
      }
      const int g = found->second;
      if ((normal[f] - normal[g]).norm() < 1e-9 &&
          std::abs(offset[f] - offset[g]) < 1e-12 * std::max(scale, 1.0))
        parent[find(f)] = find(g);
    }
  std::map<int, std::vector<int>> groups;
  for (int f = 0; f < F; ++f) groups[find(f)].push_back(f);
  std::vector<std::array<int, 3>> out;
  for (const auto& [root, members] : groups) {
    if (members.size() == 1) {
      out.push_back(faces[members[0]]);
      continue;
    }
    std::vector<int> vertices;
    for (int f : members) vertices.insert(vertices.end(), faces[f].begin(), faces[f].end());
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    // The group's normal from its smallest-index triangle (all agree to 1e-9).
    const Eigen::Vector3d n = normal[*std::min_element(members.begin(), members.end())];
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int v : vertices) centre += V.row(v).transpose();
    centre /= static_cast<double>(vertices.size());
    const Eigen::Vector3d u = (Eigen::Vector3d(V.row(vertices[0]).transpose()) - centre).normalized();
    const Eigen::Vector3d w = n.cross(u);
    std::vector<std::pair<double, int>> around;
    for (int v : vertices) {
      const Eigen::Vector3d d = V.row(v).transpose() - centre;
      around.push_back({std::atan2(d.dot(w), d.dot(u)), v});
    }
    std::sort(around.begin(), around.end());  // counter-clockwise about n: outward orientation kept
    const auto first = std::min_element(around.begin(), around.end(),
                                        [](const auto& a, const auto& b) { return a.second < b.second; });
    std::rotate(around.begin(), first, around.end());
    for (size_t i = 1; i + 1 < around.size(); ++i) {
      const int a = around[0].second, b = around[i].second, c = around[i + 1].second;
      const Eigen::Vector3d pa = V.row(a), pb = V.row(b), pc = V.row(c);
      if ((pb - pa).cross(pc - pa).norm() <= 1e-14 * std::max(scale * scale, 1e-300)) continue;  // collinear
      out.push_back({a, b, c});
    }
  }
  for (auto& face : out) std::rotate(face.begin(), std::min_element(face.begin(), face.end()), face.end());
  return out;
}

}  // namespace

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
  faces = canonical_coplanar_triangulation(out.vertices, faces);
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
