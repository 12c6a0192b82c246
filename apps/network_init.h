#pragma once
// `--init` of `generate` and `dataset build`: the random initialiser of `synthesize`, or a trained D(R,O)
// network's starts (dro:MODEL, docs/LEARNING.md). The network lives in dexsynth-learn, which links
// libtorch; dexsynth hands a command with --init dro:MODEL over to it, whole.

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "dexsynth/dataset/build.h"

namespace dexsynth::cli {

void add_init_option(CLI::App* command, std::string& init);

/// The model file of an --init value: empty for "random", MODEL for "dro:MODEL". Throws UsageError for
/// anything else, or for a model file that does not exist.
std::string init_model_file(const std::string& init);

/// How dexsynth-learn makes the starts of a model for a hand on `threads` (learning::NetworkStarts).
using NetworkStartsFactory =
    std::function<ChunkStarts(const std::string& model_file, const std::string& hand_urdf, int threads)>;
void set_network_starts_factory(NetworkStartsFactory factory);

/// The starts of a model for a hand. Where no factory is set (dexsynth), the command line that is running
/// is run again by dexsynth-learn beside this program, and this does not return.
ChunkStarts network_starts(const std::string& model_file, const std::string& hand_urdf, int threads);

}  // namespace dexsynth::cli
