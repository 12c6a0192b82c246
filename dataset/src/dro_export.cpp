#include "dexsynth/dataset/dro_export.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/random.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/geometry/object_model.h"

namespace dexsynth {

ObjectSplit split_objects(const std::vector<std::string>& names, double validate_fraction,
                          std::uint64_t seed) {
  require_input(
      std::isfinite(validate_fraction) && validate_fraction >= 0 && validate_fraction < 1,
      "object split: the validate fraction " + std::to_string(validate_fraction) + " must be within [0, 1)");
  require_input(std::set<std::string>(names.begin(), names.end()).size() == names.size(),
                "object split: an object name is listed twice");
  std::vector<std::pair<std::uint64_t, std::string>> ranked;
  for (const std::string& name : names) ranked.emplace_back(split_seed(seed, fnv1a(name)), name);
  std::sort(ranked.begin(), ranked.end());
  const std::size_t n = names.size();
  // At least one object held out when asked, and never every object (nothing would be left to train on).
  std::size_t count = static_cast<std::size_t>(std::lround(validate_fraction * static_cast<double>(n)));
  count = n < 2 ? 0 : validate_fraction > 0 ? std::clamp<std::size_t>(count, 1, n - 1) : 0;
  ObjectSplit split;
  for (std::size_t i = 0; i < n; ++i) (i < count ? split.validate : split.train).push_back(ranked[i].second);
  std::sort(split.train.begin(), split.train.end());
  std::sort(split.validate.begin(), split.validate.end());
  return split;
}

ObjectSplit write_dro_objects(const Table& dataset, const DroExportOptions& options,
                              const std::filesystem::path& folder,
                              const std::filesystem::path& objects_file) {
  require_input(options.cloud_points > 0 && options.cloud_samples >= options.cloud_points,
                "export: the cloud needs 0 < points <= samples");
  const std::vector<std::string>& names = dataset.at("objects/name", "export").text();
  const std::vector<std::string>& sources = dataset.at("objects/source", "export").text();
  const std::vector<std::string>& status = dataset.at("objects/status", "export").text();
  std::vector<std::string> loaded;
  std::vector<std::size_t> rows;
  for (std::size_t o = 0; o < names.size(); ++o) {
    if (status.at(o) != "ok") continue;
    require_input(names[o].find('+') != std::string::npos && names[o].find('/') == std::string::npos,
                  "export: object name '" + names[o] + "' is not COLLECTION+NAME");
    loaded.push_back(names[o]);
    rows.push_back(o);
  }
  const ObjectSplit split = split_objects(loaded, options.validate_fraction, options.seed);
  const std::set<std::string> validate(split.validate.begin(), split.validate.end());
  ObjectOptions object_options;
  object_options.build_grid = false;  // only the mesh and its surface are read
  std::vector<std::uint8_t> is_validate;
  Eigen::MatrixXd clouds(static_cast<Eigen::Index>(loaded.size()) * options.cloud_points, 6);
  for (std::size_t k = 0; k < loaded.size(); ++k) {
    const std::string& name = loaded[k];
    const std::string collection = name.substr(0, name.find('+')), stem = name.substr(name.find('+') + 1);
    ObjectModel model = [&] {
      try {
        return load_object_model(sources[rows[k]], object_options);
      } catch (const InputError& error) {
        throw InputError("export: object '" + name + "' (" + sources[rows[k]] + "): " + error.what());
      }
    }();
    const std::filesystem::path mesh_folder = folder / "data_urdf" / "object" / collection / stem;
    std::filesystem::create_directories(mesh_folder);
    write_binary_stl(model.mesh(), mesh_folder / (stem + ".stl"));
    Random random(split_seed(options.seed, fnv1a(name)));
    const SurfaceSamples samples = model.sample_surface(options.cloud_samples, random);
    const SurfaceSamples cloud = farthest_point_subset(samples, options.cloud_points, random);
    const Eigen::Index first = static_cast<Eigen::Index>(k) * options.cloud_points;
    clouds.block(first, 0, options.cloud_points, 3) = cloud.points;
    clouds.block(first, 3, options.cloud_points, 3) = cloud.normals;
    is_validate.push_back(validate.count(name) ? 1 : 0);
  }
  Table objects;
  objects.arrays["name"] = Array::from(loaded);
  objects.arrays["validate"] = Array::bools(is_validate);
  objects.arrays["cloud"] = Array::from(clouds);
  objects.arrays["cloud"].attributes["columns"] =
      "x, y, z, nx, ny, nz (m, object frame), objects in `name` order";
  write_table(objects_file, objects);
  return split;
}

}  // namespace dexsynth
