// `dexsynth object info|sdf|grid-error`.

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/geometry/object_model.h"

namespace dexsynth::cli {
namespace {

/// MESH is a file, or a procedural spec such as sphere:0.05 (see ProceduralShape::parse).
ObjectModel load_object(const std::string& mesh, const ObjectOptions& options) {
  const bool is_file = std::filesystem::exists(mesh);
  if (!is_file && mesh.find(':') != std::string::npos)
    return ObjectModel::procedural(ProceduralShape::parse(mesh), 64, options);
  return ObjectModel::from_mesh_file(mesh, options);
}

nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json object_info_json(const ObjectModel& model, double density) {
  const MeshReport& report = model.report();
  const MassProperties& mass = model.mass_properties();
  nlohmann::json info;
  info["name"] = model.name();
  info["file"] = model.source_path().string();
  info["file_pieces"] = model.num_file_pieces();
  info["vertices"] = model.mesh().num_vertices();
  info["faces"] = model.mesh().num_faces();
  info["components"] = report.components;
  info["watertight"] = report.watertight();
  info["defects"] = report.defects();
  info["repairs"] = report.repairs();
  info["self_intersecting_face_pairs"] = report.self_intersections;
  info["sign_rule"] = to_string(model.sign_rule());
  info["sign_rule_reason"] = model.sign_rule_reason();
  info["surface_area"] = model.mesh().surface_area();
  info["density"] = density;
  info["mass_source"] = to_string(model.mass_source());
  info["volume"] = mass.volume;
  info["mass"] = mass.mass(density);
  info["center_of_mass"] = vector_json(mass.center_of_mass);
  const Eigen::Matrix3d inertia = mass.inertia(density);
  info["inertia"] = {vector_json(inertia.row(0)), vector_json(inertia.row(1)), vector_json(inertia.row(2))};
  if (model.mesh_mass_properties()) info["mesh_volume"] = model.mesh_mass_properties()->volume;
  info["convex_pieces"] = {{"source", to_string(model.convex_pieces().source)},
                           {"from", model.convex_pieces().origin},
                           {"count", model.convex_pieces().pieces.size()},
                           {"volume", model.pieces_mass_properties().volume}};
  info["bounding_box"] = {{"min", vector_json(model.min_corner())}, {"max", vector_json(model.max_corner())}};
  info["p_FO"] = vector_json(model.p_FO());
  return info;
}

void print_object_info(const ObjectModel& model, double density) {
  const nlohmann::json info = object_info_json(model, density);
  auto v3 = [](const nlohmann::json& v) {
    std::ostringstream out;
    out << std::fixed << std::setprecision(5) << "(" << v[0].get<double>() << ", " << v[1].get<double>()
        << ", " << v[2].get<double>() << ")";
    return out.str();
  };
  std::cout << "object " << model.name();
  if (!model.source_path().empty()) std::cout << " (" << model.source_path().string() << ")";
  std::cout << "\n  pieces in file: " << model.num_file_pieces() << ", after clean-up " << info["vertices"]
            << " vertices, " << info["faces"] << " faces, " << info["components"] << " components\n";
  for (const auto& repair : info["repairs"]) std::cout << "  repaired: " << repair.get<std::string>() << "\n";
  if (model.report().watertight() && model.report().self_intersections == 0) {
    std::cout << "  watertight: yes\n";
  } else {
    std::cout << "  watertight: " << (model.report().watertight() ? "yes, but" : "no") << "\n";
    for (const auto& defect : info["defects"]) std::cout << "    " << defect.get<std::string>() << "\n";
  }
  std::cout << "  sign rule: " << info["sign_rule"].get<std::string>() << " ("
            << info["sign_rule_reason"].get<std::string>() << ")\n";
  std::cout << std::setprecision(6) << "  volume: " << info["volume"].get<double>() << " m^3 (from "
            << info["mass_source"].get<std::string>() << ")\n"
            << "  mass at " << density << " kg/m^3: " << info["mass"].get<double>() << " kg\n"
            << "  centre of mass: " << v3(info["center_of_mass"]) << " m\n"
            << "  bounding box: " << v3(info["bounding_box"]["min"]) << " to "
            << v3(info["bounding_box"]["max"]) << " m\n"
            << "  convex pieces: " << info["convex_pieces"]["count"] << " ("
            << info["convex_pieces"]["source"].get<std::string>() << ": "
            << info["convex_pieces"]["from"].get<std::string>() << "), volume "
            << info["convex_pieces"]["volume"].get<double>() << " m^3\n";
}

}  // namespace

void add_object_commands(CLI::App& app) {
  CLI::App* object = app.add_subcommand("object", "Inspect an object mesh: defects, mass, signed distance");
  object->require_subcommand(1);

  struct InfoArgs {
    std::string mesh;
    double density = 500.0, scale = 1.0;
    bool json = false, recenter = false;
  };
  auto info_args = std::make_shared<InfoArgs>();
  CLI::App* info = object->add_subcommand(
      "info", "Pieces, watertight or not and why, volume, mass, centre of mass, bounding box, convex pieces");
  info->add_option("mesh", info_args->mesh,
                   "Mesh file (OBJ, STL, PLY) or a procedural spec, e.g. sphere:0.05")
      ->required()
      ->check(object_argument());
  info->add_option("--density", info_args->density, "Density in kg/m^3 (default 500)");
  info->add_option("--scale", info_args->scale, "Multiply every coordinate (default 1)");
  info->add_flag("--recenter", info_args->recenter, "Move the centre of mass to the origin");
  info->add_flag("--json", info_args->json, "Print one JSON object instead of text");
  info->callback([info_args] {
    require_usage(std::isfinite(info_args->density) && info_args->density > 0, "--density must be positive");
    require_usage(std::isfinite(info_args->scale) && info_args->scale != 0,
                  "--scale: must be finite and non-zero");
    ObjectOptions options;
    options.build_grid = false;
    options.scale.setConstant(info_args->scale);
    options.recenter_at_center_of_mass = info_args->recenter;
    const ObjectModel model = load_object(info_args->mesh, options);
    if (info_args->json)
      std::cout << object_info_json(model, info_args->density).dump(2) << "\n";
    else
      print_object_info(model, info_args->density);
  });

  struct SdfArgs {
    std::string mesh, points, grid_file;
    double scale = 1.0, cell_size = GridOptions{}.cell_size;
    bool cached = false, recenter = false;
  };
  auto sdf_args = std::make_shared<SdfArgs>();
  CLI::App* sdf = object->add_subcommand(
      "sdf", "Signed distance and outward gradient: one 'x y z' per line in, one 'distance nx ny nz' out");
  sdf->add_option("mesh", sdf_args->mesh, "Mesh file or procedural spec")
      ->required()
      ->check(object_argument());
  sdf->add_option("--points", sdf_args->points,
                  "Text file with one 'x y z' per line (metres); '-' reads stdin")
      ->required();
  sdf->add_flag("--cached", sdf_args->cached, "Use the cached grid instead of the exact query");
  sdf->add_option("--cell-size", sdf_args->cell_size, "Grid cell size in metres (with --cached)");
  sdf->add_option("--grid-file", sdf_args->grid_file,
                  "Load the grid from / save it to this file (with --cached)");
  sdf->add_option("--scale", sdf_args->scale, "Multiply every coordinate (default 1)");
  sdf->add_flag("--recenter", sdf_args->recenter, "Move the centre of mass to the origin first");
  sdf->callback([sdf_args] {
    require_usage(std::isfinite(sdf_args->scale) && sdf_args->scale != 0,
                  "--scale: must be finite and non-zero");
    require_usage(std::isfinite(sdf_args->cell_size) && sdf_args->cell_size > 0,
                  "--cell-size: must be positive");
    std::ifstream file;
    std::istream* in = &std::cin;
    if (sdf_args->points != "-") {
      file.open(sdf_args->points);
      require_usage(file.good(), "--points: cannot open '" + sdf_args->points + "'");
      in = &file;
    }
    std::vector<Eigen::Vector3d> points;
    int line_number = 0;
    for (std::string line; std::getline(*in, line);) {
      ++line_number;
      if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#')
        continue;
      std::istringstream fields(line);
      Eigen::Vector3d p;
      std::string rest;
      const bool ok = static_cast<bool>(fields >> p.x() >> p.y() >> p.z()) && !(fields >> rest);
      require_input(ok && p.allFinite(), "--points '" + sdf_args->points + "': line " +
                                             std::to_string(line_number) +
                                             " is not three finite numbers 'x y z'");
      points.push_back(p);
    }
    ObjectOptions options;
    options.build_grid = sdf_args->cached;
    options.grid.cell_size = sdf_args->cell_size;
    options.grid_file = sdf_args->grid_file;
    options.scale.setConstant(sdf_args->scale);
    options.recenter_at_center_of_mass = sdf_args->recenter;
    const ObjectModel model = load_object(sdf_args->mesh, options);
    std::cout << std::setprecision(9);
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector3d gradient;
      const double d =
          sdf_args->cached ? model.cached_signed_distance(p, &gradient) : model.signed_distance(p, &gradient);
      std::cout << d << " " << gradient.x() << " " << gradient.y() << " " << gradient.z() << "\n";
    }
  });

  struct GridErrorArgs {
    std::vector<std::string> meshes;
    double cell_size = GridOptions{}.cell_size, band = 0.005;
    int points = 20000;
    std::uint64_t seed = 1;
  };
  auto error_args = std::make_shared<GridErrorArgs>();
  CLI::App* grid_error = object->add_subcommand(
      "grid-error",
      "Error of the cached grid against the exact query near the surface (a Markdown table row each)");
  grid_error->add_option("meshes", error_args->meshes, "Mesh files or procedural specs")
      ->required()
      ->check(object_argument());
  grid_error->add_option("--cell-size", error_args->cell_size, "Grid cell size in metres");
  grid_error->add_option("--band", error_args->band, "Only points within this distance of the surface (m)");
  grid_error->add_option("--points", error_args->points, "Points drawn per object");
  grid_error->add_option("--seed", error_args->seed, "Random seed");
  grid_error->callback([error_args] {
    std::cout
        << "| object | faces | sign rule | grid nodes | build s | points | median mm | p99 mm | max mm | "
           "median grad deg | max grad deg |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& mesh : error_args->meshes) {
      ObjectOptions options;
      options.grid.cell_size = error_args->cell_size;
      const auto start = std::chrono::steady_clock::now();
      const ObjectModel model = load_object(mesh, options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const GridErrorStats stats =
          measure_grid_error(model, error_args->points, error_args->band, error_args->seed);
      const Eigen::Vector3i size = model.grid().size();
      std::cout << std::fixed << "| " << model.name() << " | " << model.mesh().num_faces() << " | "
                << to_string(model.sign_rule()) << " | " << size.x() << "x" << size.y() << "x" << size.z()
                << " | " << std::setprecision(2) << seconds << " | " << stats.points << " | "
                << std::setprecision(4) << 1e3 * stats.median_error << " | " << 1e3 * stats.p99_error << " | "
                << 1e3 * stats.max_error << " | " << std::setprecision(2) << stats.median_gradient_degrees
                << " | " << stats.max_gradient_degrees << " |" << std::endl;
    }
  });
}

}  // namespace dexsynth::cli
