// The dexsynth command line: one subcommand per job, `--help` on each.

#include <CLI/CLI.hpp>

#include "commands.h"
#include "run_cli.h"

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
  return dexsynth::cli::run_cli(app, argc, argv);
}
