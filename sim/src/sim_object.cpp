#include "dexsynth/sim/sim_object.h"

#include "dexsynth/geometry/object_model.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"

namespace dexsynth {
namespace {

bool is_mesh_file(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".stl" || ext == ".obj" || ext == ".ply" || ext == ".off";
}

// Signed volume of one piece about `origin`.
double piece_volume(const TriangleMesh& mesh, const Eigen::Vector3d& origin) {
  double volume = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose() - origin;
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose() - origin;
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose() - origin;
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

}  // namespace

SimMassProperties compute_mass_properties(const std::vector<TriangleMesh>& pieces, double density,
                                       std::optional<double> mass) {
  require_input(!pieces.empty(), "object: no convex pieces");
  // Integrate about a point inside the bounds, so that far-off objects keep their precision.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const TriangleMesh& piece : pieces) {
    require_input(piece.num_faces() > 0, "object: a convex piece has no faces");
    lo = lo.cwiseMin(piece.min_corner());
    hi = hi.cwiseMax(piece.max_corner());
  }
  const Eigen::Vector3d origin = 0.5 * (lo + hi);

  double volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   // integral of x dV
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of x x^T dV
  for (const TriangleMesh& piece : pieces) {
    // An inward-wound piece counts positively: each piece is a solid of its own.
    const double sign = piece_volume(piece, origin) < 0.0 ? -1.0 : 1.0;
    for (int f = 0; f < piece.num_faces(); ++f) {
      const Eigen::Vector3d a = piece.vertices.row(piece.faces(f, 0)).transpose() - origin;
      const Eigen::Vector3d b = piece.vertices.row(piece.faces(f, 1)).transpose() - origin;
      const Eigen::Vector3d c = piece.vertices.row(piece.faces(f, 2)).transpose() - origin;
      // Tetrahedron (0, a, b, c): volume, first moment, and V/20 (sum v v^T + s s^T) for the second.
      const double v = sign * a.dot(b.cross(c)) / 6.0;
      const Eigen::Vector3d s = a + b + c;
      volume += v;
      first += v * s / 4.0;
      second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  }
  require_input(volume > 0.0 && std::isfinite(volume), "object: the convex pieces enclose no volume (" +
                                                           std::to_string(volume) +
                                                           " m^3); pieces must be closed meshes");
  SimMassProperties props;
  props.volume = volume;
  if (mass) {
    require_input(*mass > 0.0 && std::isfinite(*mass), "object: mass override must be positive");
    props.mass = *mass;
  } else {
    require_input(density > 0.0 && std::isfinite(density), "object: density must be positive");
    props.mass = density * volume;
  }
  const double rho = props.mass / volume;
  const Eigen::Vector3d c = first / volume;  // centre of mass relative to origin
  // Second moment about the centre of mass, then inertia = tr(C) I - C.
  const Eigen::Matrix3d C = rho * (second - volume * c * c.transpose());
  props.I_Cm = C.trace() * Eigen::Matrix3d::Identity() - C;
  props.p_OCm = origin + c;
  return props;
}

SimMassProperties compute_mass_properties(const SimObject& object) {
  return compute_mass_properties(object.convex_pieces, object.density, object.mass_override);
}

SimObject sim_object_from_model(const ObjectModel& model, double density) {
  SimObject object;
  object.name = model.name();
  object.density = density;
  object.convex_pieces = model.convex_pieces().pieces;
  return object;
}

SimObject load_sim_object(const std::string& spec, double density) {
  namespace fs = std::filesystem;
  const fs::path path(spec);
  ObjectOptions options;
  options.build_grid = false;
  if (!fs::exists(path) && spec.find(':') != std::string::npos)
    return sim_object_from_model(ObjectModel::procedural(ProceduralShape::parse(spec), 64, options), density);
  require_input(fs::exists(path), "object '" + path.string() + "': no such file or folder");
  if (fs::is_regular_file(path)) return sim_object_from_model(ObjectModel::from_mesh_file(path, options), density);
  SimObject object;
  object.density = density;
  fs::path folder = path;
  if (fs::is_directory(path) && fs::is_directory(path / "collision")) folder = path / "collision";
  object.name = (fs::is_directory(path) ? path.filename() : path.stem()).string();
  if (object.name.empty()) object.name = path.parent_path().filename().string();
  if (fs::is_directory(folder)) {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder))
      if (entry.is_regular_file() && is_mesh_file(entry.path())) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    require_input(!files.empty(),
                  "object folder '" + folder.string() + "': no mesh files (.stl, .obj, .ply)");
    for (const fs::path& file : files)
      for (TriangleMesh& piece : load_mesh_pieces(file)) object.convex_pieces.push_back(std::move(piece));
  }
  return object;
}

}  // namespace dexsynth
