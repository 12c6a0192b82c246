#pragma once
// Where benchmarks find the real hands and objects: $DEXSYNTH_ASSETS, else ../shared/assets.

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace dexsynth::bench {

inline std::filesystem::path shared_assets() {
  const char* from_environment = std::getenv("DEXSYNTH_ASSETS");
  const std::filesystem::path dir = from_environment ? from_environment : DEXSYNTH_DEFAULT_ASSETS;
  if (!std::filesystem::is_directory(dir / "hands"))
    throw std::runtime_error("shared assets not found at '" + dir.string() + "': set DEXSYNTH_ASSETS");
  return dir;
}

}  // namespace dexsynth::bench
