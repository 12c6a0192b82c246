#pragma once
// Parsing of comma-separated numeric options, shared by the commands.

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Core>

#include "dexsynth/core/error.h"

namespace dexsynth::cli {

/// "v1,v2,..." as finite numbers; throws InputError naming `option` and the offending item.
inline std::vector<double> parse_numbers(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    require_input(
        used > 0 && item.find_first_not_of(" \t", used) == std::string::npos && std::isfinite(value),
        option + ": '" + item + "' is not a finite number (expected comma-separated values)");
    values.push_back(value);
  }
  return values;
}

/// "x,y,z" as a vector.
inline Eigen::Vector3d parse_vector3(const std::string& text, const std::string& option) {
  const std::vector<double> values = parse_numbers(text, option);
  require_input(values.size() == 3, option + ": '" + text + "' is not three comma-separated numbers");
  return {values[0], values[1], values[2]};
}

/// Throws InputError unless a file can be created at `path` (its folder exists and is writable), so that a
/// long run fails before it starts, not after.
inline void require_writable_output(const std::string& path, const std::string& option) {
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  require_input(std::filesystem::is_directory(folder),
                option + " '" + path + "': folder '" + folder.string() + "' does not exist");
  require_input(::access(folder.c_str(), W_OK) == 0, option + " '" + path + "': folder '" + folder.string() +
                                                         "' is not writable (" + std::strerror(errno) + ")");
}

}  // namespace dexsynth::cli
