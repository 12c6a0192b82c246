// `dexsynth generate`: grasp synthesis for one hand and one object, written as an HDF5 grasp file.

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/energies/object_model_field.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/sim/grasp_file.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::cli {
namespace {

/// A terminal progress line on stderr: count, rate and ETA.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), begin_(std::chrono::steady_clock::now()) {}
  void update(int done, int total) {
    if (!enabled_) return;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin_).count();
    const double rate = seconds > 0 ? done / seconds : 0.0;
    std::cerr << "\rgenerate: " << done << "/" << total << " grasps, " << std::fixed << std::setprecision(1)
              << rate << " grasps/s, ETA " << (rate > 0 ? (total - done) / rate : 0.0) << " s   "
              << std::flush;
    if (done == total) std::cerr << "\n";
  }

 private:
  bool enabled_;
  std::chrono::steady_clock::time_point begin_;
};

}  // namespace

void add_generate_command(CLI::App& app) {
  struct Args {
    std::string hand, object, out, solver = "nlopt:LD_SLSQP", palm_direction, distance = "default";
    int num_grasps = 16, threads = 0, explore_steps = -1, candidates = 24;
    std::uint64_t seed = 0;
    double palm_cone = 30.0, table_height = NAN;
    bool quiet = false, link_penetration = false;
    std::vector<std::string> ipopt_options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* command = app.add_subcommand(
      "generate",
      "Synthesise grasps: initialise around the object, explore (annealing with contact switches), refine "
      "with Ipopt or NLopt; writes q (full joint vector) and every energy term to an HDF5 file");
  command->add_option("--hand", args->hand, "Hand URDF")->required();
  command
      ->add_option("--object", args->object,
                   "Object mesh (OBJ, STL, PLY) or a procedural spec such as sphere:0.04, box:0.05,0.05,0.1, "
                   "cylinder:0.03,0.1")
      ->required();
  command->add_option("-n,--num-grasps", args->num_grasps, "Number of grasps")->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of every random choice")->capture_default_str();
  command->add_option("--out", args->out, "Output HDF5 file")->required();
  command
      ->add_option("--solver", args->solver,
                   "Refinement: nlopt:ALGORITHM (e.g. nlopt:LD_SLSQP, nlopt:LD_LBFGS, "
                   "nlopt:LN_BOBYQA), ipopt (Gauss-Newton Hessian) or explore-only")
      ->capture_default_str();
  command->add_option("--palm-direction", args->palm_direction,
                      "Keep the palm facing x,y,z (world; e.g. 0,0,-1 for top-down grasps)");
  command->add_option("--palm-cone", args->palm_cone, "Half-angle of the palm cone, degrees")
      ->capture_default_str();
  command->add_option("--table", args->table_height,
                      "A table plane z = HEIGHT (m): no part of the hand below it");
  command->add_option("--threads", args->threads, "Worker threads (0: all cores)")->capture_default_str();
  command->add_option("--explore-steps", args->explore_steps,
                      "Annealing steps before refinement (default 200)");
  command->add_option("--candidates", args->candidates, "Contact candidates per finger")
      ->capture_default_str();
  command
      ->add_option(
          "--distance", args->distance,
          "Object distance query: default (analytic for procedural, cached grid for meshes), cached, "
          "exact, analytic")
      ->check(CLI::IsMember({"default", "cached", "exact", "analytic"}));
  command->add_option("--ipopt-option", args->ipopt_options,
                      "Passed to Ipopt as NAME=VALUE (numbers as numeric or integer options, else strings); "
                      "repeatable, e.g. --ipopt-option mu_strategy=adaptive --ipopt-option max_iter=50");
  command->add_flag("--link-penetration", args->link_penetration,
                    "Also penalise self-penetration and object points inside the hand (convex hulls of the "
                    "links' collision geometry)");
  command->add_flag("--quiet", args->quiet, "No progress line (it is shown only on a terminal anyway)");
  command->callback([args] {
    const HandModel hand = HandModel::from_urdf(args->hand);
    const bool is_file = std::filesystem::exists(args->object);
    ObjectOptions object_options;
    const ObjectModel object =
        !is_file && args->object.find(':') != std::string::npos
            ? ObjectModel::procedural(ProceduralShape::parse(args->object), 64, object_options)
            : ObjectModel::from_mesh_file(args->object, object_options);
    const DistanceMode mode = args->distance == "default"  ? ObjectModelField::default_mode(object)
                              : args->distance == "cached" ? DistanceMode::kCached
                              : args->distance == "exact"  ? DistanceMode::kExact
                                                           : DistanceMode::kAnalytic;
    const ObjectModelField field(object, mode);
    Random surface_random(args->seed ^ 0x5eed5eedULL);
    const SynthesisObject target{field, object.sample_surface(4096, surface_random)};

    SynthesisOptions options;
    options.num_grasps = args->num_grasps;
    options.seed = args->seed;
    options.threads = args->threads;
    options.candidates_per_finger = args->candidates;
    if (args->explore_steps >= 0) options.explorer.steps = args->explore_steps;
    options.link_penetration = args->link_penetration;
    if (args->solver == "ipopt") {
      options.solver = RefinementSolver::kIpopt;
    } else if (args->solver == "explore-only") {
      options.solver = RefinementSolver::kExploreOnly;
    } else if (args->solver.rfind("nlopt:", 0) == 0) {
      options.solver = RefinementSolver::kNlopt;
      options.nlopt.algorithm = args->solver.substr(6);
    } else {
      throw InputError("--solver: '" + args->solver + "' is not ipopt, nlopt:ALGORITHM or explore-only");
    }
    for (const std::string& item : args->ipopt_options) {
      const size_t equal = item.find('=');
      require_input(equal != std::string::npos && equal > 0,
                    "--ipopt-option: expected NAME=VALUE, got '" + item + "'");
      const std::string name = item.substr(0, equal), value = item.substr(equal + 1);
      char* end = nullptr;
      const long integer = std::strtol(value.c_str(), &end, 10);
      if (!value.empty() && *end == '\0') {
        options.ipopt.integer_options[name] = static_cast<int>(integer);
        continue;
      }
      const double number = std::strtod(value.c_str(), &end);
      if (!value.empty() && *end == '\0')
        options.ipopt.numeric_options[name] = number;
      else
        options.ipopt.string_options[name] = value;
    }
    if (!args->palm_direction.empty())
      options.palm = PalmConstraint{parse_vector3(args->palm_direction, "--palm-direction"), args->palm_cone};
    if (std::isfinite(args->table_height))
      options.table = TableConstraint{Eigen::Vector3d::UnitZ(), args->table_height};

    // Fail on an unwritable output now, not after the run.
    Hdf5Writer writer(args->out);
    ProgressLine progress(!args->quiet && isatty(STDERR_FILENO));
    const SynthesisResult result =
        synthesize(hand, target, options, [&](int done, int total) { progress.update(done, total); });

    const int n = static_cast<int>(result.grasps.size());
    GraspSet grasps;
    grasps.q.resize(n, hand.num_full());
    Eigen::MatrixXd terms(n, static_cast<Eigen::Index>(result.term_names.size()));
    std::vector<double> energy, explore_energy, contact_distance, penetration, initial_energy;
    std::vector<std::int32_t> iterations, converged;
    std::vector<std::string> status;
    Eigen::MatrixXi contacts(n, static_cast<int>(hand.finger_tips().size()));
    for (int i = 0; i < n; ++i) {
      const GraspResult& grasp = result.grasps[i];
      grasps.q.row(i) = grasp.q_full.transpose();
      for (size_t t = 0; t < grasp.terms.size(); ++t) terms(i, static_cast<Eigen::Index>(t)) = grasp.terms[t];
      energy.push_back(grasp.energy);
      explore_energy.push_back(grasp.explore_energy);
      contact_distance.push_back(grasp.max_contact_distance);
      penetration.push_back(grasp.max_penetration);
      initial_energy.push_back(grasp.summary.initial_energy);
      iterations.push_back(grasp.summary.iterations);
      converged.push_back(grasp.summary.converged ? 1 : 0);
      status.push_back(grasp.summary.status.empty() ? "explore-only" : grasp.summary.status);
      for (size_t f = 0; f < grasp.contacts.size(); ++f) contacts(i, static_cast<int>(f)) = grasp.contacts[f];
    }
    writer.write("q", grasps.q);
    writer.attribute("joint_names", hand.full_joint_names());
    writer.attribute("hand", hand.name());
    writer.attribute("object", object.name());
    writer.write("energy", energy);
    writer.write("energy_terms", terms);
    writer.dataset_attribute("energy_terms", "term_names", nlohmann::json(result.term_names).dump());
    for (size_t t = 0; t < result.term_names.size(); ++t)
      writer.write("energy_" + result.term_names[t],
                   std::vector<double>(terms.col(static_cast<Eigen::Index>(t)).data(),
                                       terms.col(static_cast<Eigen::Index>(t)).data() + n));
    writer.write("explore_energy", explore_energy);
    writer.write("max_contact_distance", contact_distance);
    writer.write("max_penetration", penetration);
    writer.write("solver_initial_energy", initial_energy);
    writer.write("solver_iterations", iterations);
    writer.write("solver_converged", converged);
    writer.write("solver_status", status);
    writer.write("contacts", contacts);
    const nlohmann::json run = {
        {"hand_urdf", args->hand},
        {"object", args->object},
        {"num_grasps", args->num_grasps},
        {"seed", args->seed},
        {"solver", args->solver},
        {"distance", to_string(mode)},
        {"explore_steps", options.explorer.steps},
        {"candidates_per_finger", options.candidates_per_finger},
        {"palm_direction", args->palm_direction},
        {"palm_cone_degrees", args->palm_cone},
        {"table_height",
         std::isfinite(args->table_height) ? nlohmann::json(args->table_height) : nlohmann::json(nullptr)},
        {"weights",
         {{"force_closure", options.weights.force_closure},
          {"contact_distance", options.weights.contact_distance},
          {"hand_penetration", options.weights.hand_penetration},
          {"joint_limits", options.weights.joint_limits},
          {"palm_orientation", options.weights.palm_orientation},
          {"table", options.weights.table}}},
        {"version", DEXSYNTH_VERSION}};
    writer.attribute("options", run.dump());
    writer.close();

    std::vector<double> sorted_distance = contact_distance, sorted_penetration = penetration;
    std::sort(sorted_distance.begin(), sorted_distance.end());
    std::sort(sorted_penetration.begin(), sorted_penetration.end());
    std::cout << "generate: " << n << " grasps of " << hand.name() << " on " << object.name() << " in "
              << std::fixed << std::setprecision(2) << result.seconds << " s ("
              << n / std::max(result.seconds, 1e-9) << " grasps/s); median max contact distance "
              << 1000 * sorted_distance[n / 2] << " mm, median max penetration "
              << 1000 * sorted_penetration[n / 2] << " mm -> " << args->out << "\n";
  });
}

}  // namespace dexsynth::cli
