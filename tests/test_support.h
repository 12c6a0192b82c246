#pragma once
// Where tests find the real hands and objects (DEXSYNTH_ASSETS, see README) and the project's own assets.

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace dexsynth::testing {

/// The shared assets folder: $DEXSYNTH_ASSETS, else ../shared/assets beside the source tree. Tests that
/// need it fail (not skip) when it is missing, so a green run always means the real assets were used.
inline std::filesystem::path shared_assets() {
  const char* from_environment = std::getenv("DEXSYNTH_ASSETS");
  const std::filesystem::path dir = from_environment ? from_environment : DEXSYNTH_DEFAULT_ASSETS;
  if (!std::filesystem::is_directory(dir / "hands")) {
    ADD_FAILURE() << "shared assets not found at '" << dir.string() << "': set DEXSYNTH_ASSETS";
  }
  return dir;
}

/// Assets shipped in this repository (the demo hand).
inline std::filesystem::path project_assets() {
  return std::filesystem::path(DEXSYNTH_SOURCE_DIR) / "assets";
}

inline std::filesystem::path demo_hand_urdf() { return project_assets() / "demo_hand" / "demo_hand.urdf"; }

/// Every hand URDF in the shared assets, as (label, path).
inline std::vector<std::pair<std::string, std::filesystem::path>> shared_hand_urdfs() {
  const std::filesystem::path hands = shared_assets() / "hands";
  return {{"allegro_left", hands / "allegro_hand/allegro_hand_left.urdf"},
          {"allegro_right", hands / "allegro_hand/allegro_hand_right.urdf"},
          {"barrett", hands / "barrett_hand/bhand_model.urdf"},
          {"shadow_right", hands / "shadow_hand/shadow_hand_right.urdf"},
          {"shadow_left", hands / "shadow_hand/shadow_hand_left.urdf"},
          {"leap_right", hands / "leap_hand/leap_hand_right.urdf"},
          {"inspire_right", hands / "inspire_hand/inspire_hand_right.urdf"},
          {"inspire_left", hands / "inspire_hand/inspire_hand_left.urdf"}};
}

}  // namespace dexsynth::testing
