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

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/procedural.h"

namespace dexsynth::cli {

/// Bad input on the command line itself, as opposed to a file's contents (InputError): an option's value
/// out of range or malformed, options that contradict each other, an input path that does not exist, an
/// output that cannot be created. main() exits with status 2 for these (and CLI11's parse errors), 1 for
/// an InputError.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

/// Throws UsageError(message) unless `condition` holds.
inline void require_usage(bool condition, const std::string& message) {
  if (!condition) throw UsageError(message);
}

/// Runs `check` (a library's validation of option values), turning its InputError into a UsageError.
template <typename Check>
auto as_usage(const Check& check) {
  try {
    return check();
  } catch (const UsageError&) {
    throw;
  } catch (const InputError& error) {
    throw UsageError(error.what());
  }
}

/// Runs `read` (a reader of the file `path`), making sure its InputError names the file.
template <typename Read>
auto as_file_error(const std::string& path, const Read& read) {
  try {
    return read();
  } catch (const UsageError&) {
    throw;
  } catch (const InputError& error) {
    const std::string what = error.what();
    if (what.find(path) != std::string::npos) throw;
    throw InputError("'" + path + "': " + what);
  }
}

/// The CLI11 check of an input file option: the file exists (refused at parse time, so with status 2).
inline CLI::Validator existing_file() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (std::filesystem::is_directory(value)) return "'" + value + "': is a folder, not a file";
        if (!std::filesystem::exists(value)) return "'" + value + "': no such file";
        return {};
      },
      "FILE");
}

/// The CLI11 check of an object argument: an existing path (mesh, folder), else a procedural spec that
/// parses (sphere:0.04); refused at parse time, so with status 2, naming the option and the value.
inline CLI::Validator object_argument() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        if (std::filesystem::exists(value)) return {};
        if (value.find(':') == std::string::npos)
          return "'" + value + "': no such file (nor a procedural spec such as sphere:0.04)";
        try {
          ProceduralShape::parse(value);
        } catch (const InputError& error) {
          return error.what();
        }
        return {};
      },
      "MESH|SPEC");
}

/// Throws UsageError unless `path` (given to `option`) exists.
inline void require_existing_input(const std::string& path, const std::string& option) {
  require_usage(std::filesystem::exists(path), option + " '" + path + "': no such file");
}

/// "v1,v2,..." as finite numbers; throws UsageError naming `option` and the offending item.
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
    require_usage(
        used > 0 && item.find_first_not_of(" \t", used) == std::string::npos && std::isfinite(value),
        option + ": '" + item + "' is not a finite number (expected comma-separated values)");
    values.push_back(value);
  }
  return values;
}

/// "x,y,z" as a vector.
inline Eigen::Vector3d parse_vector3(const std::string& text, const std::string& option) {
  const std::vector<double> values = parse_numbers(text, option);
  require_usage(values.size() == 3, option + ": '" + text + "' is not three comma-separated numbers");
  return {values[0], values[1], values[2]};
}

/// Throws UsageError unless a file can be created at `path` (its folder exists and is writable, and `path`
/// is not a folder), so that a long run fails before it starts, not after.
inline void require_writable_output(const std::string& path, const std::string& option) {
  require_usage(!path.empty(), option + ": empty path");
  require_usage(!std::filesystem::is_directory(path), option + " '" + path + "': is a folder, not a file");
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  require_usage(std::filesystem::is_directory(folder),
                option + " '" + path + "': folder '" + folder.string() + "' does not exist");
  // errno read after access(), not while the message is built (argument order is unspecified).
  const bool writable = ::access(folder.c_str(), W_OK) == 0;
  const int reason = errno;
  require_usage(writable, option + " '" + path + "': folder '" + folder.string() + "' is not writable (" +
                              std::strerror(reason) + ")");
}

}  // namespace dexsynth::cli
