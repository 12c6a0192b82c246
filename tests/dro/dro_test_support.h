#pragma once
// Shared scenes of the D(R,O) tests: real hands, real objects (exact distance, no grid: fast to load), and
// configurations placed around the object by the synthesis initialiser.

#include <map>
#include <memory>
#include <string>

#include "dexsynth/dro/refine.h"
#include "dexsynth/energies/object_model_field.h"
#include "dexsynth/geometry/object_model.h"
#include "test_support.h"

namespace dexsynth::testing {

inline const HandModel& hand_named(const std::string& label) {
  static std::map<std::string, std::unique_ptr<HandModel>> cache;
  auto& entry = cache[label];
  if (!entry)
    for (const auto& [name, path] : shared_hand_urdfs())
      if (name == label) entry = std::make_unique<HandModel>(HandModel::from_urdf(path));
  return *entry;
}

struct TestObject {
  std::unique_ptr<ObjectModel> model;
  std::unique_ptr<ObjectModelField> field;
  SurfaceSamples surface;
  SynthesisObject view() const { return {*field, surface}; }
  /// 512 surface points (the object cloud of a matrix), seeded.
  Points3 cloud(std::uint64_t seed, int count = 512) const {
    Random random(seed);
    return model->sample_surface(count, random).points;
  }
};

/// A ContactDB object by name (apple, cylindermedium, ...), exact distance queries.
inline const TestObject& object_named(const std::string& name) {
  static std::map<std::string, std::unique_ptr<TestObject>> cache;
  auto& entry = cache[name];
  if (!entry) {
    entry = std::make_unique<TestObject>();
    ObjectOptions options;
    options.build_grid = false;
    entry->model = std::make_unique<ObjectModel>(
        ObjectModel::from_mesh_file(shared_assets() / "objects/contactdb" / name / (name + ".stl"), options));
    entry->field = std::make_unique<ObjectModelField>(*entry->model, DistanceMode::kExact);
    Random random(5);
    entry->surface = entry->model->sample_surface(2048, random);
  }
  return *entry;
}

/// A configuration the synthesis initialiser places around the object (palm facing it, joints jittered
/// around the canonical pose): what a grasp looks like before refinement.
inline Eigen::VectorXd placed_configuration(const HandModel& hand, const TestObject& object,
                                            std::uint64_t seed) {
  Random random(seed);
  const SynthesisOptions options;
  return hand.full_from_independent(
      initial_configuration(hand, estimate_palm_frame(hand), object.view(), options, random));
}

}  // namespace dexsynth::testing
