#include "network_init.h"

#include <filesystem>

#include "cli_parsing.h"
#include "run_cli.h"

namespace dexsynth::cli {
namespace {
NetworkStartsFactory& factory() {
  static NetworkStartsFactory instance;
  return instance;
}
}  // namespace

void add_init_option(CLI::App* command, std::string& init) {
  command
      ->add_option(
          "--init", init,
          "Where each grasp starts: random (around the object) or dro:MODEL, the pose recovered from "
          "a trained D(R,O) network's matrix (a model.pt of `dro train`; needs a build with libtorch)")
      ->capture_default_str();
}

std::string init_model_file(const std::string& init) {
  if (init == "random") return {};
  require_usage(init.rfind("dro:", 0) == 0 && init.size() > 4,
                "--init: '" + init + "' is neither 'random' nor 'dro:MODEL'");
  const std::string model = init.substr(4);
  require_usage(std::filesystem::is_regular_file(model), "--init: model file '" + model + "' does not exist");
  return model;
}

void set_network_starts_factory(NetworkStartsFactory made) { factory() = std::move(made); }

ChunkStarts network_starts(const std::string& model_file, const std::string& hand_urdf, int threads) {
  if (factory()) return factory()(model_file, hand_urdf, threads);
  run_learning_program(command_line(), "--init dro:MODEL");
}

}  // namespace dexsynth::cli
