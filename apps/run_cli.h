#pragma once
// What every dexsynth program does with its parsed command line: run it, and turn each kind of failure
// into its exit status and one line on stderr.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace dexsynth::cli {

/// Parses and runs `app`. Returns 0 on success (and for --help, --version), 2 for a malformed command line
/// or a usage error, 1 when the input or the system failed (a full disk, an I/O error) or for an internal
/// error.
int run_cli(CLI::App& app, int argc, char** argv);

/// The command line run_cli was given, argv[0] included.
const std::vector<std::string>& command_line();

/// Replaces this process by dexsynth-learn beside it (the commands that need libtorch) with `arguments`
/// (argv[0] first: what its usage lines call the program). Throws InputError naming `what` when the
/// build made no dexsynth-learn.
[[noreturn]] void run_learning_program(std::vector<std::string> arguments, const std::string& what);

}  // namespace dexsynth::cli
