#include "dexsynth/sim/sim_object.h"

#include "dexsynth/geometry/mass_properties.h"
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

}  // namespace

SimMassProperties compute_mass_properties(const std::vector<TriangleMesh>& pieces, double density,
                                          std::optional<double> mass) {
  require_input(!pieces.empty(), "object: no convex pieces");
  std::vector<MassProperties> each;
  for (const TriangleMesh& piece : pieces) {
    require_input(piece.num_faces() > 0, "object: a convex piece has no faces");
    MassProperties properties = mesh_mass_properties(piece);
    // An inward-wound piece counts positively: each piece is a solid of its own.
    if (properties.volume < 0.0)
      properties.volume = -properties.volume, properties.unit_inertia = -properties.unit_inertia;
    each.push_back(properties);
  }
  const MassProperties total = combine_mass_properties(each);
  require_input(total.volume > 0.0 && std::isfinite(total.volume),
                "object: the convex pieces enclose no volume (" + std::to_string(total.volume) +
                    " m^3); pieces must be closed meshes");
  SimMassProperties props;
  props.volume = total.volume;
  if (mass) {
    require_input(*mass > 0.0 && std::isfinite(*mass), "object: mass override must be positive");
    props.mass = *mass;
  } else {
    require_input(density > 0.0 && std::isfinite(density), "object: density must be positive");
    props.mass = density * total.volume;
  }
  props.I_Cm = (props.mass / total.volume) * total.unit_inertia;
  props.p_OCm = total.center_of_mass;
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
  if (fs::is_regular_file(path))
    return sim_object_from_model(ObjectModel::from_mesh_file(path, options), density);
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
