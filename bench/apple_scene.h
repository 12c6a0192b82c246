#pragma once
// The synthesis benchmarks' fixture: a shared hand and the ContactDB apple with its cached distance grid
// (as `generate` uses) and 4096 surface samples, loaded once per hand and kept for the process.

#include <map>
#include <memory>
#include <string>

#include "bench_support.h"
#include "dexsynth/energies/object_model_field.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::bench {

struct AppleScene {
  HandModel hand;
  ObjectModel object;
  std::unique_ptr<ObjectModelField> field;
  SurfaceSamples surface;
  SynthesisObject view() const { return {*field, surface}; }
};

/// The scene of the hand at `hand_path` (below the shared assets' hands/); built on first use.
inline const AppleScene& apple_scene(const std::string& hand_path) {
  static std::map<std::string, std::unique_ptr<AppleScene>> cache;
  auto& entry = cache[hand_path];
  if (!entry) {
    const auto assets = shared_assets();
    entry = std::unique_ptr<AppleScene>(
        new AppleScene{HandModel::from_urdf(assets / "hands" / hand_path),
                       ObjectModel::from_mesh_file(assets / "objects/contactdb/apple/apple.stl"),
                       nullptr,
                       {}});
    entry->field = std::make_unique<ObjectModelField>(entry->object, DistanceMode::kCached);
    Random random(1);
    entry->surface = entry->object.sample_surface(4096, random);
  }
  return *entry;
}

}  // namespace dexsynth::bench
