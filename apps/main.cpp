// The dexsynth command line: one subcommand per job, `--help` on each.

#include <iostream>

#include <CLI/CLI.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"dexsynth: physically stable grasp synthesis for multi-fingered hands"};
  app.set_version_flag("--version", std::string("dexsynth ") + DEXSYNTH_VERSION);
  app.require_subcommand(1);
  dexsynth::cli::add_hand_commands(app);
  dexsynth::cli::add_object_commands(app);
  dexsynth::cli::add_generate_command(app);
  dexsynth::cli::add_sim_commands(app);
  dexsynth::cli::add_dataset_commands(app);
  dexsynth::cli::add_dro_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    // --help and --version end here with status 0; a malformed command line with 2 (CLI11's own codes,
    // 104 to 114, say nothing a caller can rely on).
    return app.exit(error) == 0 ? 0 : 2;
  } catch (const dexsynth::cli::UsageError& error) {
    std::cerr << "dexsynth: error: " << error.what() << "\n";
    return 2;
  } catch (const dexsynth::InputError& error) {
    std::cerr << "dexsynth: error: " << error.what() << "\n";
    return 1;
  } catch (const std::exception& error) {
    std::cerr << "dexsynth: internal error: " << error.what() << "\n";
    return 1;
  }
  return 0;
}
