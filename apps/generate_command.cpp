// `dexsynth generate`: grasp synthesis for one hand and one object, written as an HDF5 grasp file.

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "network_init.h"
#include "synthesis_cli.h"

namespace dexsynth::cli {

void add_generate_command(CLI::App& app) {
  struct Args {
    std::string hand, object, out, init = "random";
    int num_grasps = 16;
    std::uint64_t seed = 0;
    bool quiet = false;
    SynthesisArgs synthesis;
  };
  auto args = std::make_shared<Args>();
  CLI::App* command = app.add_subcommand(
      "generate",
      "Synthesise grasps: initialise around the object, explore (annealing with contact switches), refine "
      "with Ipopt or NLopt; writes q (full joint vector) and every energy term to an HDF5 file");
  command->add_option("--hand", args->hand, "Hand URDF")->required()->check(existing_file());
  command
      ->add_option("--object", args->object,
                   "Object mesh (OBJ, STL, PLY) or a procedural spec such as sphere:0.04, box:0.05,0.05,0.1, "
                   "cylinder:0.03,0.1")
      ->required()
      ->check(object_argument());
  command->add_option("-n,--num-grasps", args->num_grasps, "Number of grasps")->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of every random choice")->capture_default_str();
  command->add_option("--out", args->out, "Output HDF5 file (written when the run ends, atomically)")
      ->required();
  add_init_option(command, args->init);
  add_synthesis_options(command, args->synthesis);
  command->add_flag("--quiet", args->quiet, "No progress line (it is shown only on a terminal anyway)");
  command->callback([args] {
    require_usage(args->num_grasps > 0,
                  "-n/--num-grasps: " + std::to_string(args->num_grasps) + " must be >= 1");
    SynthesisOptions options = make_synthesis_options(args->synthesis);
    require_writable_output(args->out, "--out");
    const std::string model = init_model_file(args->init);
    // dexsynth hands the command over to dexsynth-learn here, before it has read anything.
    const ChunkStarts starts =
        model.empty() ? ChunkStarts{} : network_starts(model, args->hand, args->synthesis.threads);
    const HandModel hand = HandModel::from_urdf(args->hand);
    options.num_grasps = args->num_grasps;
    options.seed = args->seed;
    // An unwritable output failed above, before any file was read, not after the run.
    SynthesisTarget target = load_synthesis_target(args->object, args->synthesis.distance, args->seed, {},
                                                   args->synthesis.solid_with_pieces());
    target.prepare_retries(hand, options);

    double network_seconds = 0.0;
    if (starts) {
      const auto start = std::chrono::steady_clock::now();
      options.initial_q_full = starts(*target.model, args->seed, 0, args->num_grasps);
      network_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    ProgressLine progress("generate", "grasps", show_progress(args->quiet, false));
    const SynthesisResult result =
        synthesize(hand, target.view(), options, [&](int done, int total) { progress.update(done, total); });
    progress.finish();

    Table table = synthesis_table(hand, result);
    table.set_attribute("object", target.model->name());
    nlohmann::json run = nlohmann::json::parse(synthesis_options_json(options));
    run["hand_urdf"] = args->hand;
    run["object"] = args->object;
    run["num_grasps"] = args->num_grasps;
    run["seed"] = args->seed;
    run["init"] = args->init;
    run["distance"] = to_string(target.field->mode());
    run["solid"] = args->synthesis.solid;
    run["version"] = DEXSYNTH_VERSION;
    table.set_attribute("options", run.dump());
    write_table(args->out, table);

    const int n = static_cast<int>(result.grasps.size());
    std::vector<double> distance, penetration;
    int made_again = 0;
    for (const SynthesizedGrasp& grasp : result.grasps) {
      distance.push_back(grasp.max_contact_distance);
      penetration.push_back(grasp.max_penetration);
      made_again += grasp.attempts > 1;
    }
    std::sort(distance.begin(), distance.end());
    std::sort(penetration.begin(), penetration.end());
    std::cout << "generate: " << n << " grasps of " << hand.name() << " on " << target.model->name() << " in "
              << std::fixed << std::setprecision(2) << result.seconds << " s ("
              << n / std::max(result.seconds, 1e-9) << " grasps/s)";
    if (starts) std::cout << " after " << network_seconds << " s in the network and its recovery";
    if (n > 0)
      std::cout << "; median max contact distance " << 1000 * distance[n / 2]
                << " mm, median max penetration " << 1000 * penetration[n / 2] << " mm";
    if (made_again > 0)
      std::cout << "; " << made_again
                << " made again (crossed fingers, or a pre-grasp sunk into the convex pieces)";
    std::cout << " -> " << args->out << "\n";
  });
}

}  // namespace dexsynth::cli
