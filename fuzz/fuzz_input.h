#pragma once
// Shared by the libFuzzer targets: the readers take a path, so each input is written to a temporary file
// (one per process, reused) with the extension the reader dispatches on; a reader may throw InputError
// (a refused file, the expected outcome) and nothing else. Any other exception, a crash, a leak or a
// sanitizer report is a finding.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "dexsynth/core/error.h"

namespace dexsynth::fuzz {

/// A per-process file named with `extension` ("urdf", "stl", ...) holding the bytes.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size, const std::string& extension,
                                         const std::string& stem = "input") {
  static const std::filesystem::path folder = [] {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("dexsynth-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  const std::filesystem::path path = folder / (stem + "." + extension);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `read`; an InputError is a refusal (fine), anything else aborts so that libFuzzer keeps the input.
template <typename Read>
void expect_only_input_errors(const Read& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::exception& error) {
    std::fprintf(stderr, "fuzz: not an InputError: %s\n", error.what());
    std::abort();
  }
}

}  // namespace dexsynth::fuzz
