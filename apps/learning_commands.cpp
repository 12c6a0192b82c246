// `dexsynth dro train` and `dexsynth dro predict`: the learned D(R,O) network (docs/LEARNING.md). They live
// in their own program, dexsynth-learn, which `dexsynth dro train|predict` runs: libtorch takes about
// 0.6 s to load, which every other dexsynth command would otherwise pay.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <system_error>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/learning/inference.h"
#include "dexsynth/learning/training.h"
#include "dexsynth/solver/options_json.h"
#include "network_init.h"
#include "run_cli.h"
#include "synthesis_cli.h"

namespace dexsynth::cli {
namespace {

using learning::DroNetConfig;

DroNetConfig parse_config(const std::string& name) {
  if (name == "small") return DroNetConfig::small();
  if (name == "paper") return DroNetConfig::paper();
  throw UsageError("--config: '" + name + "' is neither 'small' nor 'paper'");
}

// Keeps the first line (the header) and the rows of steps <= `step` of a CSV log: a resumed run's log then
// reads as the uninterrupted run's.
void truncate_log(const std::filesystem::path& path, int64_t step) {
  std::ifstream in(path);
  if (!in) return;
  std::string header, line, kept;
  std::getline(in, header);
  kept = header + "\n";
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (std::stoll(line.substr(0, line.find(','))) > step) break;
    kept += line + "\n";
  }
  in.close();
  std::ofstream(path, std::ios::trunc) << kept;
}

void add_train(CLI::App& app) {
  struct Args {
    std::string dataset, hand, out, config = "small", object_cloud = "random", q = "q";
    int64_t steps = 1000, batch = 8, checkpoint_every = 50, validation = 32;
    double learning_rate = 1e-4, validate_fraction = 0.125;
    std::uint64_t seed = 0;
    int threads = 2;
    bool resume = false, quiet = false, progress = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* command = app.add_subcommand(
      "train",
      "Train the D(R,O) network on a grasp dataset (dataset build's grasps.h5 or a filtered file): the "
      "paper's losses (L1 on D, KL, SE(3), penetration depth), Adam; every --checkpoint-every steps and at "
      "the end OUT/checkpoint.pt (for --resume, which continues a run exactly) and OUT/model.pt (weights "
      "only, for `dro predict`) are written atomically, OUT/train_log.csv and OUT/validation.csv (unseen "
      "objects) as it goes");
  command->add_option("--dataset", args->dataset, "Grasp dataset (HDF5, with its object table)")
      ->required()
      ->check(existing_file());
  command->add_option("--hand", args->hand, "Hand URDF the dataset's grasps are of")
      ->required()
      ->check(existing_file());
  command
      ->add_option("--out", args->out,
                   "Output folder (checkpoint.pt, model.pt, train_log.csv, validation.csv, split.json)")
      ->required();
  command->add_option("--config", args->config, "Network size: small (2 CPU cores) or paper")
      ->capture_default_str();
  command->add_option("--steps", args->steps, "Optimiser steps in all (a resumed run stops there too)")
      ->capture_default_str();
  command->add_option("--batch-size", args->batch, "Grasps per step")->capture_default_str();
  command->add_option("--lr", args->learning_rate, "Adam's learning rate")->capture_default_str();
  command->add_option("--checkpoint-every", args->checkpoint_every, "Steps between model files")
      ->capture_default_str();
  command->add_option("--validation-grasps", args->validation, "Grasps of unseen objects evaluated")
      ->capture_default_str();
  command->add_option("--object-cloud", args->object_cloud, "random (noisy) or partial (appendix C)")
      ->capture_default_str();
  command->add_option("--q", args->q, "The grasps' dataset: q, or a filtered file's paper/q_final")
      ->capture_default_str();
  command
      ->add_option("--validate-fraction", args->validate_fraction,
                   "Objects held out as unseen (dataset export's split with the same seed)")
      ->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of the weights, batches, data and split")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "libtorch threads (results depend on it)")
      ->capture_default_str();
  command->add_flag("--resume", args->resume, "Continue the run in OUT from its checkpoint.pt");
  command->add_flag("--quiet", args->quiet, "No progress line");
  command->add_flag("--progress", args->progress, "Progress line even when stderr is not a terminal");
  command->callback([args] {
    require_usage(args->steps > 0, "--steps: must be > 0");
    require_usage(args->checkpoint_every > 0, "--checkpoint-every: must be > 0");
    require_usage(args->threads > 0, "--threads: must be > 0");
    DroNetConfig config = parse_config(args->config);
    learning::TrainingDataOptions data_options;
    data_options.points = static_cast<int>(config.points);
    data_options.object_cloud =
        as_usage([&] { return learning::object_cloud_from_string(args->object_cloud, "--object-cloud"); });
    data_options.q_dataset = args->q;
    data_options.validate_fraction = args->validate_fraction;
    data_options.split_seed = args->seed;
    data_options.seed = args->seed;
    as_usage([&] { data_options.validate(); });
    learning::TrainOptions options;
    options.batch_size = args->batch;
    options.learning_rate = args->learning_rate;
    options.seed = args->seed;
    options.validation_grasps = args->validation;
    learning::set_compute_threads(args->threads);

    const std::filesystem::path out(args->out), model_file = out / "model.pt";
    const std::filesystem::path checkpoint_file = out / "checkpoint.pt";
    const std::filesystem::path log_file = out / "train_log.csv", validation_file = out / "validation.csv";
    require_usage(args->resume || !std::filesystem::exists(checkpoint_file),
                  "--out '" + args->out + "' holds a checkpoint.pt already: add --resume to continue it");
    std::filesystem::create_directories(out);
    const HandModel hand = learning::hand_at_cloud_size(args->hand, data_options.points);
    const learning::DroTrainingSet data = learning::DroTrainingSet::load(args->dataset, hand, data_options);
    learning::DroTrainer trainer(data, config, options);
    // The object split in the D(R,O) code's form (split_train_validate_objects.json): the same as
    // `dataset export --format dro` with the same seed and fraction.
    std::ofstream(out / "split.json", std::ios::trunc)
        << nlohmann::json{{"train", data.split().train}, {"validate", data.split().validate}}.dump(1) << "\n";
    if (args->resume && std::filesystem::exists(checkpoint_file)) trainer.resume(checkpoint_file);
    if (trainer.steps_done() == 0) {
      std::ofstream(log_file, std::ios::trunc) << "step,epoch,total,l1,kl,se3,depth,skipped,seconds\n";
      std::ofstream(validation_file, std::ios::trunc) << "step,total,l1,kl,se3,depth,prior_l1,grasps\n";
    } else {
      truncate_log(log_file, trainer.steps_done());
      truncate_log(validation_file, trainer.steps_done());
    }
    std::cerr << "dro train: " << data.train_examples().size() << " grasps on " << data.split().train.size()
              << " train objects, " << data.validate_examples().size() << " on "
              << data.split().validate.size() << " unseen; " << learning::parameter_count(*trainer.model())
              << " parameters; step " << trainer.steps_done() << " of " << args->steps << "\n";
    ProgressLine progress("dro train", "steps", show_progress(args->quiet, args->progress));
    std::ofstream log(log_file, std::ios::app), validation(validation_file, std::ios::app);
    log << std::setprecision(9);
    validation << std::setprecision(9);
    const auto checkpoint = [&] {
      const learning::Evaluation e = trainer.evaluate();
      validation << trainer.steps_done() << "," << e.total << "," << e.l1 << "," << e.kl << "," << e.se3
                 << "," << e.depth << "," << e.prior_l1 << "," << e.grasps << "\n";
      validation.flush();
      log.flush();
      trainer.save(checkpoint_file);
      trainer.save(model_file, /*with_optimizer=*/false);
      return e;
    };
    double recent = NAN;
    while (trainer.steps_done() < args->steps) {
      const auto start = std::chrono::steady_clock::now();
      const learning::StepRecord r = trainer.step();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      log << r.step << "," << r.epoch << "," << r.total << "," << r.l1 << "," << r.kl << "," << r.se3 << ","
          << r.depth << "," << (r.skipped ? 1 : 0) << "," << seconds << "\n";
      recent = std::isnan(recent) ? r.total : 0.9 * recent + 0.1 * r.total;
      std::ostringstream label;
      label << "loss " << std::setprecision(4) << recent
            << (r.skipped ? " (a step skipped: non-finite)" : "");
      progress.update(static_cast<long>(trainer.steps_done()), static_cast<long>(args->steps), label.str());
      if (trainer.steps_done() % args->checkpoint_every == 0 || trainer.steps_done() == args->steps)
        checkpoint();
    }
    progress.finish();
    if (!std::filesystem::exists(checkpoint_file)) checkpoint();  // --steps reached before this run started
    const learning::Evaluation e = trainer.evaluate();
    std::cout << "dro train: step " << trainer.steps_done() << "; unseen objects (" << e.grasps
              << " grasps): L1 " << std::setprecision(4) << 1000 * e.l1 << " mm with the posterior, "
              << 1000 * e.prior_l1 << " mm with the prior; -> " << model_file.string() << "\n";
  });
}

void add_predict(CLI::App& app) {
  struct Args {
    std::string hand, object, model, out;
    int n = 16;
    std::uint64_t seed = 0;
    bool recovery_only = false, quiet = false;
    SynthesisArgs synthesis;
  };
  auto args = std::make_shared<Args>();
  CLI::App* command = app.add_subcommand(
      "predict",
      "Grasps from a trained D(R,O) network: the hand's cloud at -n random orientations (joints near their "
      "lower limits) and the object's cloud -> matrices (prior latent) -> multilateration, Kabsch, IK -> "
      "refinement with the energies of `generate` (or --recovery-only); writes the grasp file of `refine`");
  command->add_option("--hand", args->hand, "Hand URDF (the one the model was trained on)")
      ->required()
      ->check(existing_file());
  command->add_option("--object", args->object, "Object mesh (OBJ, STL, PLY) or a procedural spec")
      ->required()
      ->check(object_argument());
  command->add_option("--model", args->model, "Model file of `dro train` (OUT/model.pt)")
      ->required()
      ->check(existing_file());
  command->add_option("-n,--num-grasps", args->n, "Grasps")->capture_default_str();
  command->add_option("--out", args->out, "Output grasp file (HDF5, written atomically at the end)")
      ->required();
  command->add_option("--seed", args->seed, "Seed of the orientations, latents, object cloud, contacts")
      ->capture_default_str();
  command->add_flag("--recovery-only", args->recovery_only,
                    "No refinement: the recovered grasps as they are (the seed's own pipeline)");
  add_synthesis_options(command, args->synthesis);
  command->add_flag("--quiet", args->quiet, "No summary line");
  command->callback([args] {
    require_usage(args->n > 0, "-n: must be > 0");
    require_writable_output(args->out, "--out");
    dro::RefineOptions options;
    options.synthesis = as_usage(
        [&] { return make_synthesis_options(args->synthesis, dro::refinement_synthesis_defaults()); });
    options.synthesis.seed = args->seed;
    if (args->recovery_only) options.synthesis.solver = RefinementSolver::kExploreOnly;
    // One grasp's forward pass is too small to share (docs/BENCHMARKS.md, dro_net_bench); --threads goes
    // to the refinement.
    learning::set_compute_threads(1);
    const learning::LoadedModel loaded = learning::load_model(args->model);
    const HandModel hand = learning::hand_for_model(loaded, args->model, args->hand);
    const SynthesisTarget target = load_synthesis_target(args->object, args->synthesis.distance, args->seed,
                                                         {}, args->synthesis.solid_with_pieces());
    const auto start = std::chrono::steady_clock::now();
    const SurfaceSamples surface = learning::network_surface_samples(loaded, *target.model, args->seed);
    const learning::PredictedMatrices predicted =
        learning::predict_matrices(loaded, hand, surface, args->n, args->seed);
    std::vector<dro::RefineInput> inputs;
    for (size_t i = 0; i < predicted.distances.size(); ++i)
      inputs.push_back(dro::RefineInput::matrix(predicted.distances[i], predicted.object_W[i]));
    const double network_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const dro::RefineResult result = dro::refine_batch(hand, target.view(), inputs, options);
    Table table = synthesis_table(hand, result.as_synthesis_result());
    table.set_attribute("object", target.model->name());
    nlohmann::json run = nlohmann::json::parse(synthesis_options_json(options.synthesis));
    run["command"] = "dro predict";
    run["hand_urdf"] = args->hand;
    run["object"] = args->object;
    run["model"] = args->model;
    run["model_step"] = loaded.info.step;
    run["seed"] = args->seed;
    run["recovery_only"] = args->recovery_only;
    run["version"] = DEXSYNTH_VERSION;
    table.set_attribute("options", run.dump());
    write_table(args->out, table);
    if (args->quiet) return;
    std::cout << "dro predict: " << result.grasps.size() << " grasps of " << hand.name() << " on "
              << target.model->name() << ": network " << std::fixed << std::setprecision(2) << network_seconds
              << " s, recovery and refinement " << result.seconds << " s -> " << args->out << "\n";
  });
}

}  // namespace
}  // namespace dexsynth::cli

int main(int argc, char** argv) {
  CLI::App app{
      "dexsynth-learn: the learned D(R,O) network (run as `dexsynth dro train|predict`, and as `dexsynth "
      "generate|dataset build` with --init dro:MODEL)"};
  app.set_version_flag("--version", std::string("dexsynth ") + DEXSYNTH_VERSION);
  app.require_subcommand(1);
  dexsynth::cli::set_network_starts_factory(
      [](const std::string& model, const std::string& hand_urdf, int threads) {
        // One grasp's forward pass is too small to share (docs/BENCHMARKS.md, dro_net_bench): --threads runs
        // grasps side by side instead.
        dexsynth::learning::set_compute_threads(1);
        auto starts = std::make_shared<const dexsynth::learning::NetworkStarts>(model, hand_urdf, threads);
        return [starts](const dexsynth::ObjectModel& object, std::uint64_t seed, std::uint64_t first_index,
                        int count) { return (*starts)(object, seed, first_index, count); };
      });
  dexsynth::cli::add_train(app);
  dexsynth::cli::add_predict(app);
  dexsynth::cli::add_generate_command(app);
  dexsynth::cli::add_dataset_commands(app);
  return dexsynth::cli::run_cli(app, argc, argv);
}
