#include "dexsynth/geometry/object_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <numeric>
#include <regex>
#include <unordered_map>

#include <Eigen/Geometry>

#include "cgal_backend.h"
#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/geometry/winding_number.h"

namespace dexsynth {

const char* to_string(SignRule rule) {
  return rule == SignRule::kPseudoNormal ? "pseudo-normal" : "winding number";
}
const char* to_string(ConvexPieceSource source) {
  return source == ConvexPieceSource::kShipped ? "shipped" : "convex hull";
}
const char* to_string(MassSource source) { return source == MassSource::kMesh ? "mesh" : "convex pieces"; }

struct ObjectModel::Data {
  std::string name;
  std::filesystem::path path;
  std::optional<ProceduralShape> shape;
  TriangleMesh mesh;
  int num_file_pieces = 0;
  MeshReport report;
  SignRule rule = SignRule::kPseudoNormal;
  std::string rule_reason;
  Eigen::Vector3d p_FO = Eigen::Vector3d::Zero();
  std::uint64_t hash = 0;
  std::unique_ptr<detail::ClosestPointTree> tree;
  WindingNumberTree winding;
  std::vector<Eigen::Vector3d> face_normal, vertex_normal,
      edge_normal;  // edge: 3 per face, edge k = (k, k+1)
  MassProperties mass, pieces_mass;
  MassSource mass_source = MassSource::kMesh;
  std::optional<MassProperties> mesh_mass;
  ConvexPieces pieces;
  bool grid_loaded = false;
  // ObjectOptions::solid_with_pieces: per piece its face planes (outward unit normal n, offset n . a) and
  // a closest-point tree.
  bool solid_with_pieces = false;
  std::vector<std::vector<std::pair<Eigen::Vector3d, double>>> piece_planes;
  std::vector<std::unique_ptr<detail::ClosestPointTree>> piece_trees;
};

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

void compute_normals(const TriangleMesh& mesh, std::vector<Eigen::Vector3d>& face_normal,
                     std::vector<Eigen::Vector3d>& vertex_normal, std::vector<Eigen::Vector3d>& edge_normal);

TriangleMesh closed_hull(const Points3& points, const std::string& what) {
  require_input(points.rows() >= 4, what + ": fewer than 4 points, no convex hull");
  TriangleMesh hull = detail::convex_hull(points);
  require_input(hull.num_faces() >= 4, what + ": the points are flat (coplanar), no convex hull with volume");
  return hull;
}

/// Shipped convex pieces beside `path`: collision/contact*.stl (in numeric order) or collision/vhacd.obj.
std::vector<std::filesystem::path> shipped_piece_files(const std::filesystem::path& path) {
  const std::filesystem::path folder = path.parent_path() / "collision";
  std::vector<std::filesystem::path> files;
  std::error_code error;
  if (!std::filesystem::is_directory(folder, error)) return files;
  if (std::filesystem::is_regular_file(folder / "vhacd.obj", error)) return {folder / "vhacd.obj"};
  const std::regex contact(R"(contact(\d+)\.stl)", std::regex::icase);
  std::vector<std::pair<long, std::filesystem::path>> numbered;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    std::smatch match;
    const std::string file = entry.path().filename().string();
    if (std::regex_match(file, match, contact))
      numbered.emplace_back(std::stol(match[1].str()), entry.path());
  }
  std::sort(numbered.begin(), numbered.end());
  for (auto& [number, file] : numbered) files.push_back(file);
  return files;
}

}  // namespace

ObjectModel ObjectModel::from_mesh_file(const std::filesystem::path& path, const ObjectOptions& options) {
  std::vector<TriangleMesh> pieces = load_mesh_pieces(path, options.scale);
  return build(std::move(pieces), path.stem().string(), path, std::nullopt, options);
}

ObjectModel ObjectModel::from_mesh(const TriangleMesh& mesh, const std::string& name,
                                   const ObjectOptions& options) {
  require_input(mesh.num_faces() > 0, "mesh '" + name + "': contains no triangles");
  require_input(mesh.vertices.allFinite(), "mesh '" + name + "': a vertex is not finite (NaN or infinity)");
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      require_input(mesh.faces(f, k) >= 0 && mesh.faces(f, k) < mesh.num_vertices(),
                    "mesh '" + name + "': face " + std::to_string(f) + " refers to vertex " +
                        std::to_string(mesh.faces(f, k)) + " but the mesh has " +
                        std::to_string(mesh.num_vertices()) + " vertices");
  TriangleMesh scaled = mesh;
  for (int a = 0; a < 3; ++a) scaled.vertices.col(a) *= options.scale[a];
  return build({scaled}, name, {}, std::nullopt, options);
}

ObjectModel ObjectModel::procedural(const ProceduralShape& shape, int segments,
                                    const ObjectOptions& options) {
  require_input(
      options.scale == Eigen::Vector3d::Ones(),
      "procedural object " + shape.describe() + ": scale the size parameters instead of options.scale");
  return build({shape.tessellate(segments)}, shape.describe(), {}, shape, options);
}

ObjectModel ObjectModel::build(std::vector<TriangleMesh> pieces, const std::string& name,
                               const std::filesystem::path& path, std::optional<ProceduralShape> shape,
                               const ObjectOptions& options) {
  const std::string what = "mesh '" + (path.empty() ? name : path.string()) + "'";
  auto data = std::make_shared<Data>();
  data->name = name;
  data->path = path;
  data->shape = shape;
  data->num_file_pieces = static_cast<int>(pieces.size());

  // Clean-up and diagnosis.
  data->mesh = repair_mesh(merge_meshes(pieces), options.repair, data->report);
  require_input(data->mesh.num_faces() > 0, what + ": every face is degenerate (zero area) after clean-up (" +
                                                std::to_string(data->report.input_faces) +
                                                " faces in the file)");
  require_input(data->mesh.surface_area() > 0, what + ": zero surface area");
  if (options.check_self_intersections)
    data->report.self_intersections =
        static_cast<int>(detail::self_intersecting_faces(data->mesh, 1000).size());
  const MeshReport& report = data->report;

  // Sign rule.
  const std::vector<std::string> defects = report.defects();
  if (report.pseudo_normal_sign_valid()) {
    data->rule = SignRule::kPseudoNormal;
    data->rule_reason = "watertight, manifold, consistently oriented and free of self-intersections";
  } else {
    std::string list;
    for (const std::string& defect : defects) list += (list.empty() ? "" : "; ") + defect;
    if (list.empty()) list = "self-intersections not checked";
    require_input(options.open_mesh != OpenMeshPolicy::kRefuse,
                  what + ": not watertight or not clean (" + list +
                      "), and the options refuse such meshes (OpenMeshPolicy::kRefuse)");
    data->rule = SignRule::kWindingNumber;
    data->rule_reason = list + ": the pseudo-normal sign is not reliable, inside is winding number > 1/2";
  }

  // Convex pieces.
  std::vector<std::filesystem::path> piece_files;
  if (!options.convex_pieces_file.empty())
    piece_files = {options.convex_pieces_file};
  else if (options.find_shipped_pieces && !path.empty())
    piece_files = shipped_piece_files(path);
  if (!piece_files.empty()) {
    data->pieces.source = ConvexPieceSource::kShipped;
    for (const auto& file : piece_files) {
      for (TriangleMesh& piece : load_mesh_pieces(file, options.scale)) {
        // The hull of a convex piece is the piece itself, closed and wound outwards.
        data->pieces.pieces.push_back(
            closed_hull(piece.vertices, "convex piece file '" + file.string() + "'"));
      }
    }
    data->pieces.origin = piece_files.size() == 1
                              ? piece_files.front().string()
                              : (piece_files.front().parent_path() / "contact*.stl").string() + " (" +
                                    std::to_string(piece_files.size()) + " files)";
  } else {
    data->pieces.source = ConvexPieceSource::kConvexHull;
    data->pieces.pieces.push_back(closed_hull(data->mesh.vertices, what));
    data->pieces.origin = "convex hull of the mesh";
  }

  // Mass properties.
  std::vector<MassProperties> piece_mass;
  for (const TriangleMesh& piece : data->pieces.pieces)
    piece_mass.push_back(dexsynth::mesh_mass_properties(piece));
  data->pieces_mass = combine_mass_properties(piece_mass);
  if (report.closed()) {
    data->mesh_mass = dexsynth::mesh_mass_properties(data->mesh);
    require_input(data->mesh_mass->volume > 0, what + ": closed but encloses no volume");
    data->mass = *data->mesh_mass;
    data->mass_source = MassSource::kMesh;
  } else {
    data->mass = data->pieces_mass;
    data->mass_source = MassSource::kConvexPieces;
  }

  if (options.recenter_at_center_of_mass) {
    data->p_FO = data->mass.center_of_mass;
    data->mesh.vertices.rowwise() -= data->p_FO.transpose();
    for (TriangleMesh& piece : data->pieces.pieces) piece.vertices.rowwise() -= data->p_FO.transpose();
    data->mass = data->mass.translated(-data->p_FO);
    data->pieces_mass = data->pieces_mass.translated(-data->p_FO);
    if (data->mesh_mass) data->mesh_mass = data->mesh_mass->translated(-data->p_FO);
  }

  // Query structures.
  compute_normals(data->mesh, data->face_normal, data->vertex_normal, data->edge_normal);
  data->tree = std::make_unique<detail::ClosestPointTree>(data->mesh);
  data->winding = WindingNumberTree(data->mesh, options.winding_accuracy);
  data->solid_with_pieces = options.solid_with_pieces;
  if (data->solid_with_pieces)
    for (const TriangleMesh& piece : data->pieces.pieces) {
      std::vector<std::pair<Eigen::Vector3d, double>> planes;
      for (int f = 0; f < piece.num_faces(); ++f) {
        const Eigen::Vector3d a = piece.vertices.row(piece.faces(f, 0));
        const Eigen::Vector3d b = piece.vertices.row(piece.faces(f, 1));
        const Eigen::Vector3d c = piece.vertices.row(piece.faces(f, 2));
        const Eigen::Vector3d n = (b - a).cross(c - a);
        if (n.norm() > 1e-18) planes.emplace_back(n.normalized(), n.normalized().dot(a));
      }
      data->piece_planes.push_back(std::move(planes));
      data->piece_trees.push_back(std::make_unique<detail::ClosestPointTree>(piece));
    }

  std::uint64_t hash = 1469598103934665603ull;
  hash = fnv1a(data->mesh.vertices.data(), sizeof(double) * data->mesh.vertices.size(), hash);
  hash = fnv1a(data->mesh.faces.data(), sizeof(int) * data->mesh.faces.size(), hash);
  const int rule = static_cast<int>(data->rule);
  hash = fnv1a(&rule, sizeof rule, hash);
  hash = fnv1a(&options.winding_accuracy, sizeof(double), hash);
  if (data->solid_with_pieces)
    for (const TriangleMesh& piece : data->pieces.pieces)
      hash = fnv1a(piece.vertices.data(), sizeof(double) * piece.vertices.size(), hash);
  data->hash = hash;

  ObjectModel model;
  model.data_ = data;
  if (options.build_grid) {
    std::error_code error;
    std::filesystem::path grid_file = options.grid_file;
    bool cached = false;
    if (grid_file.empty() && !options.grid_cache_directory.empty()) {
      char name[96];
      std::snprintf(name, sizeof name, "%016llx-%.6g-%.6g.grid", static_cast<unsigned long long>(hash),
                    options.grid.cell_size, options.grid.padding);
      grid_file = options.grid_cache_directory / name;
      cached = true;
    }
    if (!grid_file.empty() && std::filesystem::exists(grid_file, error)) {
      model.grid_ = std::make_shared<DistanceGrid>(DistanceGrid::load(grid_file, hash, options.grid));
      data->grid_loaded = true;
    } else {
      const ObjectModel& exact = model;
      model.grid_ = std::make_shared<DistanceGrid>(DistanceGrid::build(
          data->mesh.min_corner(), data->mesh.max_corner(), options.grid,
          [&exact](const Eigen::Vector3d& p, Eigen::Vector3d& gradient) {
            return exact.signed_distance(p, &gradient);
          },
          hash));
      if (!cached && !grid_file.empty()) model.grid_->save(grid_file);
      if (cached) {
        // The cache is an optimisation: a folder that cannot be made or written leaves the grid in memory.
        std::filesystem::create_directories(options.grid_cache_directory, error);
        try {
          model.grid_->save(grid_file);
        } catch (const InputError&) {
        }
      }
    }
  }
  return model;
}

std::filesystem::path default_grid_cache_directory() {
  if (const char* set = std::getenv("DEXSYNTH_CACHE_DIR"); set && *set)
    return std::string(set) == "off" ? std::filesystem::path() : std::filesystem::path(set);
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "dexsynth";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".cache" / "dexsynth";
  return {};
}

namespace {

void compute_normals(const TriangleMesh& mesh, std::vector<Eigen::Vector3d>& face_normal,
                     std::vector<Eigen::Vector3d>& vertex_normal, std::vector<Eigen::Vector3d>& edge_normal) {
  const int F = mesh.num_faces();
  face_normal.resize(F);
  vertex_normal.assign(mesh.num_vertices(), Eigen::Vector3d::Zero());
  edge_normal.assign(3 * static_cast<size_t>(F), Eigen::Vector3d::Zero());
  std::unordered_map<std::uint64_t, std::vector<int>> edges;
  edges.reserve(2 * static_cast<size_t>(F));
  for (int f = 0; f < F; ++f) {
    face_normal[f] = mesh.face_area_vector(f).normalized();
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3), c = mesh.faces(f, (k + 2) % 3);
      const Eigen::Vector3d u = (mesh.vertices.row(b) - mesh.vertices.row(a)).normalized();
      const Eigen::Vector3d v = (mesh.vertices.row(c) - mesh.vertices.row(a)).normalized();
      const double angle = std::acos(std::clamp(u.dot(v), -1.0, 1.0));
      vertex_normal[a] += angle * face_normal[f];
      edges[edge_key(a, b)].push_back(f);
    }
  }
  for (auto& n : vertex_normal) n.normalize();
  for (int f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int g : edges[edge_key(mesh.faces(f, k), mesh.faces(f, (k + 1) % 3))]) sum += face_normal[g];
      edge_normal[3 * f + k] = sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : face_normal[f];
    }
}

}  // namespace

namespace {
constexpr double kWindingAmbiguity = 0.3;
}  // namespace

DistanceQuery ObjectModel::query(const Eigen::Vector3d& p_OQ) const {
  const Data& data = *data_;
  DistanceQuery out;
  data.tree->closest(p_OQ, out.p_OC, out.face);
  const Eigen::Vector3d offset = p_OQ - out.p_OC;
  const double distance = offset.norm();
  // The closest feature: barycentric coordinates of p_OC tell face interior, edge or vertex.
  const int f = out.face;
  const Eigen::Vector3d a = data.mesh.vertices.row(data.mesh.faces(f, 0));
  const Eigen::Vector3d b = data.mesh.vertices.row(data.mesh.faces(f, 1));
  const Eigen::Vector3d c = data.mesh.vertices.row(data.mesh.faces(f, 2));
  const Eigen::Vector3d e0 = b - a, e1 = c - a, r = out.p_OC - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = r.dot(e0), d21 = r.dot(e1);
  const double denominator = d00 * d11 - d01 * d01;
  const double w1 = (d11 * d20 - d01 * d21) / denominator, w2 = (d00 * d21 - d01 * d20) / denominator;
  const double w[3] = {1.0 - w1 - w2, w1, w2};
  constexpr double kTolerance = 1e-7;
  const bool zero[3] = {w[0] < kTolerance, w[1] < kTolerance, w[2] < kTolerance};
  const int zeros = zero[0] + zero[1] + zero[2];
  Eigen::Vector3d normal;
  if (zeros == 0) {
    normal = data.face_normal[f];
  } else if (zeros == 1) {
    const int m = zero[0] ? 0 : (zero[1] ? 1 : 2);  // the edge opposite vertex m runs from m+1 to m+2
    normal = data.edge_normal[3 * f + (m + 1) % 3];
  } else {
    const int m = !zero[0] ? 0 : (!zero[1] ? 1 : 2);
    normal = data.vertex_normal[data.mesh.faces(f, m)];
  }
  bool inside;
  if (data.rule == SignRule::kPseudoNormal) {
    inside = offset.dot(normal) < 0.0;
  } else {
    // The hierarchical value is within about 0.15 of the exact sum (docs/GEOMETRY.md); only when it is
    // near 1/2 can that flip the answer, and then the exact sum decides.
    double winding = data.winding(p_OQ);
    if (std::abs(winding - 0.5) < kWindingAmbiguity) winding = dexsynth::winding_number(data.mesh, p_OQ);
    inside = winding > 0.5;
    normal = data.face_normal[f];
  }
  out.distance = inside ? -distance : distance;
  const double tiny = 1e-12;
  out.gradient = distance > tiny ? Eigen::Vector3d((inside ? -1.0 : 1.0) * offset / distance) : normal;
  if (data.solid_with_pieces) unite_with_pieces(p_OQ, out);
  return out;
}

void ObjectModel::unite_with_pieces(const Eigen::Vector3d& p_OQ, DistanceQuery& out) const {
  const Data& data = *data_;
  for (size_t k = 0; k < data.piece_planes.size(); ++k) {
    // The largest plane value: the exact signed distance inside a convex piece, a lower bound outside.
    double depth = -std::numeric_limits<double>::infinity();
    const Eigen::Vector3d* normal = nullptr;
    for (const auto& [n, offset] : data.piece_planes[k]) {
      const double value = n.dot(p_OQ) - offset;
      if (value > depth) {
        depth = value;
        normal = &n;
      }
    }
    if (depth >= out.distance || normal == nullptr) continue;  // this piece cannot be nearer
    if (depth <= 0.0) {
      out.distance = depth;
      out.gradient = *normal;
      out.p_OC = p_OQ - depth * *normal;
      out.face = -1;
      continue;
    }
    Eigen::Vector3d p_OC;
    int face = -1;
    data.piece_trees[k]->closest(p_OQ, p_OC, face);
    const double distance = (p_OQ - p_OC).norm();
    if (distance < out.distance) {
      out.distance = distance;
      out.gradient = distance > 1e-12 ? Eigen::Vector3d((p_OQ - p_OC) / distance) : *normal;
      out.p_OC = p_OC;
      out.face = -1;
    }
  }
}

double ObjectModel::signed_distance(const Eigen::Vector3d& p_OQ, Eigen::Vector3d* gradient,
                                    Eigen::Vector3d* p_OC) const {
  const DistanceQuery result = query(p_OQ);
  if (gradient) *gradient = result.gradient;
  if (p_OC) *p_OC = result.p_OC;
  return result.distance;
}

void ObjectModel::signed_distances(const Points3& p_OQ, Eigen::VectorXd& distance, Points3* gradient) const {
  distance.resize(p_OQ.rows());
  if (gradient) gradient->resize(p_OQ.rows(), 3);
  parallel_for_chunks(Eigen::Index(0), Eigen::Index(p_OQ.rows()), [&](const auto& range) {
    for (Eigen::Index i = range.begin(); i < range.end(); ++i) {
      const DistanceQuery result = query(p_OQ.row(i).transpose());
      distance[i] = result.distance;
      if (gradient) gradient->row(i) = result.gradient.transpose();
    }
  });
}

double ObjectModel::winding_number(const Eigen::Vector3d& p_OQ) const { return data_->winding(p_OQ); }

const DistanceGrid& ObjectModel::grid() const {
  require_input(grid_ != nullptr,
                "object '" + data_->name + "': built without a distance grid (options.build_grid)");
  return *grid_;
}

bool ObjectModel::grid_loaded_from_file() const { return data_->grid_loaded; }

SurfaceSamples ObjectModel::sample_surface(int count, Random& random) const {
  return dexsynth::sample_surface(data_->mesh, count, random);
}

const std::string& ObjectModel::name() const { return data_->name; }
const std::filesystem::path& ObjectModel::source_path() const { return data_->path; }
const std::optional<ProceduralShape>& ObjectModel::shape() const { return data_->shape; }
const TriangleMesh& ObjectModel::mesh() const { return data_->mesh; }
int ObjectModel::num_file_pieces() const { return data_->num_file_pieces; }
const MeshReport& ObjectModel::report() const { return data_->report; }
SignRule ObjectModel::sign_rule() const { return data_->rule; }
const std::string& ObjectModel::sign_rule_reason() const { return data_->rule_reason; }
const Eigen::Vector3d& ObjectModel::p_FO() const { return data_->p_FO; }
Eigen::Vector3d ObjectModel::min_corner() const { return data_->mesh.min_corner(); }
Eigen::Vector3d ObjectModel::max_corner() const { return data_->mesh.max_corner(); }
std::uint64_t ObjectModel::content_hash() const { return data_->hash; }
const MassProperties& ObjectModel::mass_properties() const { return data_->mass; }
MassSource ObjectModel::mass_source() const { return data_->mass_source; }
const std::optional<MassProperties>& ObjectModel::mesh_mass_properties() const { return data_->mesh_mass; }
const MassProperties& ObjectModel::pieces_mass_properties() const { return data_->pieces_mass; }
const ConvexPieces& ObjectModel::convex_pieces() const { return data_->pieces; }

GridErrorStats measure_grid_error(const ObjectModel& model, int count, double band, std::uint64_t seed) {
  const DistanceGrid& grid = model.grid();
  Random random(seed);
  const SurfaceSamples samples = model.sample_surface(count, random);
  Points3 points(count, 3);
  for (int i = 0; i < count; ++i)
    points.row(i) = samples.points.row(i) + random.uniform(-band, band) * samples.normals.row(i);
  Eigen::VectorXd exact;
  Points3 exact_gradient;
  model.signed_distances(points, exact, &exact_gradient);
  std::vector<double> errors, angles;
  for (int i = 0; i < count; ++i) {
    if (std::abs(exact[i]) > band) continue;
    Eigen::Vector3d gradient;
    const double cached = grid.query(points.row(i).transpose(), &gradient);
    errors.push_back(std::abs(cached - exact[i]));
    const double cosine = std::clamp(gradient.dot(exact_gradient.row(i).transpose()), -1.0, 1.0);
    angles.push_back(std::acos(cosine) * 180.0 / std::numbers::pi);
  }
  GridErrorStats stats;
  stats.points = static_cast<int>(errors.size());
  if (errors.empty()) return stats;
  auto quantile = [](std::vector<double> values, double q) {
    const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * static_cast<double>(values.size())));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return values[k];
  };
  stats.max_error = *std::max_element(errors.begin(), errors.end());
  stats.median_error = quantile(errors, 0.5);
  stats.p99_error = quantile(errors, 0.99);
  stats.max_gradient_degrees = *std::max_element(angles.begin(), angles.end());
  stats.median_gradient_degrees = quantile(angles, 0.5);
  return stats;
}

SurfaceSamples partial_view(const SurfaceSamples& cloud, Random& random, Eigen::Vector3d* direction) {
  const Eigen::Index n = cloud.points.rows();
  const Eigen::Vector3d r = random.unit_vector();
  if (direction) *direction = r;
  SurfaceSamples out;
  if (n == 0) return out;
  const Eigen::RowVector3d centroid = cloud.points.colwise().mean();
  std::vector<std::pair<double, Eigen::Index>> projection(n);
  for (Eigen::Index i = 0; i < n; ++i)
    projection[i] = {(cloud.points.row(i) - centroid).dot(r.transpose()), i};
  // Keep the half with the largest projection (ties by index, so the result is deterministic).
  const Eigen::Index keep = n / 2;
  std::nth_element(projection.begin(), projection.begin() + (n - keep), projection.end());
  std::vector<Eigen::Index> kept;
  for (auto it = projection.begin() + (n - keep); it != projection.end(); ++it) kept.push_back(it->second);
  std::sort(kept.begin(), kept.end());
  out.points.resize(keep, 3);
  out.normals.resize(keep, 3);
  for (Eigen::Index i = 0; i < keep; ++i) {
    out.points.row(i) = cloud.points.row(kept[i]);
    out.normals.row(i) = cloud.normals.row(kept[i]);
  }
  return out;
}

SurfaceSamples farthest_point_subset(const SurfaceSamples& samples, int count, Random& random) {
  SurfaceSamples out;
  const int n = static_cast<int>(samples.points.rows());
  if (n == 0 || count <= 0) return out;
  const std::vector<int> chosen = farthest_point_sampling(
      samples.points, count, static_cast<int>(random.index(static_cast<std::uint64_t>(n))));
  out.points.resize(static_cast<Eigen::Index>(chosen.size()), 3);
  out.normals.resize(static_cast<Eigen::Index>(chosen.size()), 3);
  for (size_t i = 0; i < chosen.size(); ++i) {
    out.points.row(static_cast<Eigen::Index>(i)) = samples.points.row(chosen[i]);
    out.normals.row(static_cast<Eigen::Index>(i)) = samples.normals.row(chosen[i]);
  }
  return out;
}

}  // namespace dexsynth
