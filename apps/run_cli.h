#pragma once
// What every dexsynth program does with its parsed command line: run it, and turn each kind of failure
// into its exit status and one line on stderr.

#include <CLI/CLI.hpp>

namespace dexsynth::cli {

/// Parses and runs `app`. Returns 0 on success (and for --help, --version), 2 for a malformed command line
/// or a usage error, 1 when the input or the system failed (a full disk, an I/O error) or for an internal
/// error.
int run_cli(CLI::App& app, int argc, char** argv);

}  // namespace dexsynth::cli
