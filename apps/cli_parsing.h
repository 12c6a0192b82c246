#pragma once
// Parsing of comma-separated numeric options, shared by the commands.

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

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

}  // namespace dexsynth::cli
