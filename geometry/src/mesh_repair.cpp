#include "dexsynth/geometry/mesh_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "winding_number_internal.h"

namespace dexsynth {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

/// For every undirected edge, the (face, corner) pairs whose edge corner -> corner+1 it is, in face order.
std::unordered_map<std::uint64_t, std::vector<std::pair<int, int>>> edge_faces(const TriangleMesh& mesh) {
  std::unordered_map<std::uint64_t, std::vector<std::pair<int, int>>> edges;
  edges.reserve(static_cast<size_t>(mesh.num_faces()) * 2);
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      edges[edge_key(mesh.faces(f, k), mesh.faces(f, (k + 1) % 3))].push_back({f, k});
  return edges;
}

struct Vec3Hash {
  size_t operator()(const std::array<std::uint64_t, 3>& key) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::uint64_t word : key) h = (h ^ word) * 1099511628211ull + (h >> 29);
    return static_cast<size_t>(h);
  }
};

std::uint64_t bits(double value) {
  value += 0.0;  // -0.0 and 0.0 are the same position
  std::uint64_t out;
  std::memcpy(&out, &value, sizeof out);
  return out;
}

/// new index of every input vertex
std::vector<int> weld(const Points3& vertices, double tolerance, Points3& welded) {
  const int n = static_cast<int>(vertices.rows());
  std::vector<int> map(n);
  std::vector<int> representative;
  representative.reserve(n);
  if (tolerance <= 0.0) {
    std::unordered_map<std::array<std::uint64_t, 3>, int, Vec3Hash> seen;
    seen.reserve(n);
    for (int v = 0; v < n; ++v) {
      const std::array<std::uint64_t, 3> key{bits(vertices(v, 0)), bits(vertices(v, 1)),
                                             bits(vertices(v, 2))};
      auto [it, inserted] = seen.emplace(key, static_cast<int>(representative.size()));
      if (inserted) representative.push_back(v);
      map[v] = it->second;
    }
  } else {
    // Hash grid with cells of the tolerance: a match lies in one of the 27 cells around the vertex.
    std::unordered_map<std::array<std::uint64_t, 3>, std::vector<int>, Vec3Hash> grid;
    grid.reserve(n);
    const double tolerance2 = tolerance * tolerance;
    for (int v = 0; v < n; ++v) {
      const Eigen::Vector3d p = vertices.row(v);
      std::array<std::int64_t, 3> cell;
      for (int k = 0; k < 3; ++k) cell[k] = static_cast<std::int64_t>(std::floor(p[k] / tolerance));
      int found = -1;
      for (int dx = -1; dx <= 1 && found < 0; ++dx)
        for (int dy = -1; dy <= 1 && found < 0; ++dy)
          for (int dz = -1; dz <= 1 && found < 0; ++dz) {
            const std::array<std::uint64_t, 3> key{static_cast<std::uint64_t>(cell[0] + dx),
                                                   static_cast<std::uint64_t>(cell[1] + dy),
                                                   static_cast<std::uint64_t>(cell[2] + dz)};
            const auto it = grid.find(key);
            if (it == grid.end()) continue;
            for (int candidate : it->second)
              if ((vertices.row(representative[candidate]) - vertices.row(v)).squaredNorm() <= tolerance2) {
                found = candidate;
                break;
              }
          }
      if (found < 0) {
        found = static_cast<int>(representative.size());
        representative.push_back(v);
        grid[{static_cast<std::uint64_t>(cell[0]), static_cast<std::uint64_t>(cell[1]),
              static_cast<std::uint64_t>(cell[2])}]
            .push_back(found);
      }
      map[v] = found;
    }
  }
  welded.resize(static_cast<Eigen::Index>(representative.size()), 3);
  for (size_t i = 0; i < representative.size(); ++i)
    welded.row(static_cast<Eigen::Index>(i)) = vertices.row(representative[i]);
  return map;
}

void flip_face(TriangleMesh& mesh, int f) { std::swap(mesh.faces(f, 1), mesh.faces(f, 2)); }

/// Component label of every face (edge-connected) and the number of components.
int face_components(const TriangleMesh& mesh,
                    const std::unordered_map<std::uint64_t, std::vector<std::pair<int, int>>>& edges,
                    std::vector<int>& label) {
  UnionFind sets(mesh.num_faces());
  for (const auto& [key, faces] : edges)
    for (size_t i = 1; i < faces.size(); ++i) sets.unite(faces[0].first, faces[i].first);
  label.assign(mesh.num_faces(), -1);
  std::vector<int> root_label(mesh.num_faces(), -1);
  int count = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const int root = sets.find(f);
    if (root_label[root] < 0) root_label[root] = count++;
    label[f] = root_label[root];
  }
  return count;
}

}  // namespace

double signed_mesh_volume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0));
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1));
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2));
    volume += a.dot(b.cross(c));
  }
  return volume / 6.0;
}

void analyse_topology(const TriangleMesh& mesh, MeshReport& report) {
  const auto edges = edge_faces(mesh);
  report.boundary_edges = report.non_manifold_edges = report.non_manifold_vertices = 0;
  report.orientation_conflicts = 0;
  UnionFind corners(3 * mesh.num_faces());
  auto corner_of = [&](int face, int vertex) {
    for (int k = 0; k < 3; ++k)
      if (mesh.faces(face, k) == vertex) return 3 * face + k;
    return -1;
  };
  for (const auto& [key, faces] : edges) {
    if (faces.size() == 1) ++report.boundary_edges;
    if (faces.size() > 2) ++report.non_manifold_edges;
    if (faces.size() == 2) {
      const auto [f, k] = faces[0];
      const auto [g, l] = faces[1];
      // Consistent winding runs the shared edge in opposite directions.
      if (mesh.faces(f, k) == mesh.faces(g, l)) ++report.orientation_conflicts;
    }
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    for (size_t i = 1; i < faces.size(); ++i) {
      corners.unite(corner_of(faces[0].first, a), corner_of(faces[i].first, a));
      corners.unite(corner_of(faces[0].first, b), corner_of(faces[i].first, b));
    }
  }
  // A vertex is manifold when the faces around it form one fan: one corner set per vertex.
  std::vector<int> first_root(mesh.num_vertices(), -1);
  std::vector<char> counted(mesh.num_vertices(), 0);
  for (int c = 0; c < 3 * mesh.num_faces(); ++c) {
    const int v = mesh.faces(c / 3, c % 3), root = corners.find(c);
    if (first_root[v] < 0)
      first_root[v] = root;
    else if (first_root[v] != root && !counted[v])
      counted[v] = 1, ++report.non_manifold_vertices;
  }
  std::vector<int> label;
  report.components = face_components(mesh, edges, label);
  report.signed_volume = signed_mesh_volume(mesh);
}

TriangleMesh repair_mesh(const TriangleMesh& input, const RepairOptions& options, MeshReport& report) {
  report = MeshReport{};
  require_input(input.vertices.allFinite(), "repair_mesh: a vertex is not finite (NaN or infinity)");
  require_input(input.faces.size() == 0 ||
                    (input.faces.minCoeff() >= 0 && input.faces.maxCoeff() < input.num_vertices()),
                "repair_mesh: a face index is outside [0, " + std::to_string(input.num_vertices()) + ")");
  report.input_vertices = input.num_vertices();
  report.input_faces = input.num_faces();

  Points3 welded;
  const std::vector<int> map = weld(input.vertices, options.weld_tolerance, welded);
  report.merged_vertices = input.num_vertices() - static_cast<int>(welded.rows());

  // Faces: drop degenerate and duplicate ones.
  std::vector<std::array<int, 3>> faces;
  faces.reserve(input.num_faces());
  std::unordered_map<std::array<std::uint64_t, 3>, int, Vec3Hash> seen;
  for (int f = 0; f < input.num_faces(); ++f) {
    std::array<int, 3> face{map[input.faces(f, 0)], map[input.faces(f, 1)], map[input.faces(f, 2)]};
    const Eigen::Vector3d a = welded.row(face[0]), b = welded.row(face[1]), c = welded.row(face[2]);
    if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2] ||
        0.5 * (b - a).cross(c - a).norm() < options.min_face_area) {
      ++report.degenerate_faces;
      continue;
    }
    std::array<int, 3> sorted = face;
    std::sort(sorted.begin(), sorted.end());
    const std::array<std::uint64_t, 3> key{static_cast<std::uint64_t>(sorted[0]),
                                           static_cast<std::uint64_t>(sorted[1]),
                                           static_cast<std::uint64_t>(sorted[2])};
    if (!seen.emplace(key, f).second) {
      ++report.duplicate_faces;
      continue;
    }
    faces.push_back(face);
  }

  // Compact the vertices to those in use.
  std::vector<int> used(welded.rows(), -1);
  int num_used = 0;
  for (const auto& face : faces)
    for (int v : face)
      if (used[v] < 0) used[v] = num_used++;
  report.unused_vertices = static_cast<int>(welded.rows()) - num_used;
  TriangleMesh mesh;
  mesh.vertices.resize(num_used, 3);
  for (Eigen::Index v = 0; v < welded.rows(); ++v)
    if (used[v] >= 0) mesh.vertices.row(used[v]) = welded.row(v);
  mesh.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.faces(static_cast<Eigen::Index>(f), k) = used[faces[f][k]];
  if (mesh.num_faces() == 0) {
    analyse_topology(mesh, report);
    return mesh;
  }

  // Orientation: breadth-first over manifold edges, each face wound against its already-placed
  // neighbour. A patch keeps the winding most of its faces had.
  const auto edges = edge_faces(mesh);
  std::vector<int> flip(mesh.num_faces(), -1);
  std::vector<int> patch_faces;
  for (int seed = 0; seed < mesh.num_faces(); ++seed) {
    if (flip[seed] >= 0) continue;
    patch_faces.clear();
    flip[seed] = 0;
    patch_faces.push_back(seed);
    for (size_t head = 0; head < patch_faces.size(); ++head) {
      const int f = patch_faces[head];
      for (int k = 0; k < 3; ++k) {
        int from = mesh.faces(f, k), to = mesh.faces(f, (k + 1) % 3);
        if (flip[f]) std::swap(from, to);
        const auto& around = edges.at(edge_key(from, to));
        if (around.size() != 2) continue;
        const auto [g, l] = around[0].first == f ? around[1] : around[0];
        // g as stored runs its edge from faces(g, l) to faces(g, l+1); consistent means to -> from.
        const int wanted = mesh.faces(g, l) == from ? 1 : 0;
        if (flip[g] < 0) {
          flip[g] = wanted;
          patch_faces.push_back(g);
        }
      }
    }
    const size_t flipped =
        std::count_if(patch_faces.begin(), patch_faces.end(), [&](int f) { return flip[f]; });
    if (2 * flipped > patch_faces.size())
      for (int f : patch_faces) flip[f] = 1 - flip[f];
  }
  for (int f = 0; f < mesh.num_faces(); ++f)
    if (flip[f]) flip_face(mesh, f), ++report.flipped_faces;

  // Outward: each component with negative volume is turned inside out, unless it lies inside another
  // component (then it bounds a cavity, or a shell inside a shell, and its winding is kept).
  std::vector<int> label;
  const int num_components = face_components(mesh, edges, label);
  std::vector<std::vector<int>> part_faces(num_components);
  for (int f = 0; f < mesh.num_faces(); ++f) part_faces[label[f]].push_back(f);
  constexpr int kMaxNestingChecks = 64;  // beyond this many components, nesting is not looked for
  for (int c = 0; c < num_components; ++c) {
    // Volume about the component's own centroid, so an open component's answer does not depend on where
    // the file's origin is.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int f : part_faces[c]) centroid += mesh.vertices.row(mesh.faces(f, 0)).transpose();
    centroid /= static_cast<double>(part_faces[c].size());
    double volume = 0.0;
    for (int f : part_faces[c]) {
      const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose() - centroid;
      const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose() - centroid;
      const Eigen::Vector3d d = mesh.vertices.row(mesh.faces(f, 2)).transpose() - centroid;
      volume += a.dot(b.cross(d));
    }
    if (volume >= 0.0) continue;
    bool nested = false;
    if (num_components <= kMaxNestingChecks) {
      const Eigen::Vector3d probe = mesh.vertices.row(mesh.faces(part_faces[c][0], 0));
      for (int other = 0; other < num_components && !nested; ++other)
        if (other != c)
          nested = std::abs(detail::brute_force_winding_number(mesh, part_faces[other], probe)) > 0.5;
    }
    if (nested) continue;
    for (int f : part_faces[c]) {
      flip_face(mesh, f);
      report.flipped_faces += flip[f] ? -1 : 1;
    }
  }
  analyse_topology(mesh, report);
  return mesh;
}

std::vector<std::string> MeshReport::defects() const {
  std::vector<std::string> out;
  if (boundary_edges > 0)
    out.push_back(std::to_string(boundary_edges) +
                  " boundary edges (edges with one face: the mesh has holes)");
  if (non_manifold_edges > 0)
    out.push_back(std::to_string(non_manifold_edges) +
                  " non-manifold edges (edges with three or more faces)");
  if (non_manifold_vertices > 0)
    out.push_back(std::to_string(non_manifold_vertices) +
                  " non-manifold vertices (faces around the vertex form more than one fan)");
  if (orientation_conflicts > 0)
    out.push_back(std::to_string(orientation_conflicts) +
                  " edges whose two faces cannot be wound consistently (non-orientable)");
  if (self_intersections > 0)
    out.push_back(std::to_string(self_intersections) + " pairs of intersecting faces (self-intersection)");
  return out;
}

std::vector<std::string> MeshReport::repairs() const {
  std::vector<std::string> out;
  if (merged_vertices > 0) out.push_back("merged " + std::to_string(merged_vertices) + " duplicate vertices");
  if (degenerate_faces > 0)
    out.push_back("dropped " + std::to_string(degenerate_faces) + " degenerate faces");
  if (duplicate_faces > 0) out.push_back("dropped " + std::to_string(duplicate_faces) + " duplicate faces");
  if (unused_vertices > 0) out.push_back("dropped " + std::to_string(unused_vertices) + " unused vertices");
  if (flipped_faces > 0) out.push_back("re-wound " + std::to_string(flipped_faces) + " faces");
  return out;
}

}  // namespace dexsynth
