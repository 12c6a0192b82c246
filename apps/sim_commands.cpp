// `dexsynth validate`, `dexsynth render` and `dexsynth heuristic-grasps`: the physics success test on
// MuJoCo, pictures of grasps, and plausible grasps made without the optimiser.

#include <chrono>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include <tbb/info.h>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/core/random.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/fast_paths.h"
#include "dexsynth/sim/render.h"
#include "dexsynth/sim/results_file.h"
#include "dexsynth/sim/validator.h"
#include "sim_cli.h"

namespace dexsynth::cli {
namespace {

struct CommonArgs {
  std::string hand, object;
  ProtocolArgs protocol;
};

void add_common(CLI::App* command, CommonArgs& args) {
  command->add_option("--hand", args.hand, "Hand URDF")->required()->check(existing_file());
  command
      ->add_option(
          "--object", args.object,
          "Object: a mesh file (simulated through its shipped convex pieces, else its convex hull), a "
          "procedural spec such as sphere:0.04, a folder of piece files, or an object folder with "
          "collision/ (ContactDB layout)")
      ->required()
      ->check(object_argument());
  add_protocol_options(command, args.protocol);
}

}  // namespace

void add_protocol_options(CLI::App* command, ProtocolArgs& args) {
  command->add_option("--protocol", args.protocol, "Success test: paper or strict (constants below)")
      ->check(CLI::IsMember(Protocol::preset_names()))
      ->capture_default_str();
  command->add_option("--density", args.density, "Override the protocol's object density, kg/m^3");
  command->add_option("--mass", args.mass, "Override the object mass, kg (inertia scaled)");
  command->add_option(
      "--override", args.overrides,
      "Per-hand controller override JOINT=+1|-1|0 (increasing closes, decreasing closes, hold); "
      "repeatable; optional, the closing directions are derived from the kinematics");
  command->add_flag("--ignore-closing-poses", args.ignore_closing_poses,
                    "Close from the controller's fractions of each joint's range even where a grasp has its "
                    "own pre-grasp and squeeze (q_pregrasp, q_squeeze; strict uses them by default)");
  command->footer("Protocols (every constant is also written to the output's `protocol` attribute):\n  " +
                  Protocol::paper().describe() + "\n  " + Protocol::strict().describe() + "\n");
}

Protocol make_protocol(const ProtocolArgs& args) {
  Protocol protocol = Protocol::preset(args.protocol);
  // A value given must be used or refused, never ignored.
  if (!std::isnan(args.density)) {
    require_usage(std::isfinite(args.density) && args.density > 0.0,
                  "--density: " + std::to_string(args.density) + " must be a positive number (kg/m^3)");
    protocol.density = args.density;
  }
  if (!std::isnan(args.mass)) {
    require_usage(std::isfinite(args.mass) && args.mass > 0.0,
                  "--mass: " + std::to_string(args.mass) + " must be a positive number (kg)");
    protocol.object_mass = args.mass;
  }
  if (args.ignore_closing_poses) protocol.grasp_closing_poses = false;
  as_usage([&] { protocol.validate(); });
  return protocol;
}

ValidateOptions make_validate_options(const ProtocolArgs& args) {
  ValidateOptions options;
  for (const std::string& item : args.overrides) {
    const size_t equal = item.find('=');
    require_usage(equal != std::string::npos && equal > 0,
                  "--override: expected JOINT=+1|-1|0, got '" + item + "'");
    const std::string value = item.substr(equal + 1);
    require_usage(value == "1" || value == "+1" || value == "-1" || value == "0",
                  "--override " + item + ": direction must be +1, -1 or 0");
    options.controller.overrides[item.substr(0, equal)] = std::stoi(value);
  }
  return options;
}

void add_fast_paths_flag(CLI::App* command, bool& no_fast_paths) {
  command->add_flag("--no-fastpaths", no_fast_paths,
                    "MuJoCo's own code instead of dexsynth's faster evaluation of its linear algebra and "
                    "convex collision (the same results; as DEXSYNTH_NO_FASTPATHS=1)");
}

void apply_fast_paths_flag(bool no_fast_paths) {
  if (no_fast_paths) set_mujoco_fast_paths(false);
}

void add_sim_commands(CLI::App& app) {
  // validate
  struct ValidateArgs {
    CommonArgs common;
    std::string in, out, mjcf;
    int threads = 0;
    bool all_directions = false, no_fast_paths = false;
  };
  auto v = std::make_shared<ValidateArgs>();
  CLI::App* validate = app.add_subcommand(
      "validate",
      "Physics success test of grasps on MuJoCo 2.2.2: close (seed D controller), then push the object");
  add_common(validate, v->common);
  validate
      ->add_option("--in", v->in, "Grasps: HDF5 with `q` (n x num_full float64) and attribute `joint_names`")
      ->required()
      ->check(existing_file());
  validate->add_option("--out", v->out, "Results HDF5 (input q, success, per-grasp diagnostics, protocol)")
      ->required();
  validate->add_option("--threads", v->threads, "Worker threads (0: all cores); results do not depend on it");
  validate->add_flag(
      "--all-directions", v->all_directions,
      "strict: test all six directions even after one fails (default: stop, as DexGraspBench)");
  validate->add_option("--mjcf", v->mjcf,
                       "Also write the generated MuJoCo scene (MJCF) here, for inspection");
  add_fast_paths_flag(validate, v->no_fast_paths);
  validate->callback([v] {
    apply_fast_paths_flag(v->no_fast_paths);
    // The command line first (status 2), then the files (status 1).
    require_usage(v->threads >= 0,
                  "--threads: " + std::to_string(v->threads) + " must be >= 0 (0: all cores)");
    const Protocol protocol = make_protocol(v->common.protocol);
    ValidateOptions options = make_validate_options(v->common.protocol);
    require_writable_output(v->out, "--out");
    if (!v->mjcf.empty()) require_writable_output(v->mjcf, "--mjcf");
    const HandModel hand = HandModel::from_urdf(v->common.hand);
    const SimObject object = load_sim_object(v->common.object);
    GraspSet grasps = read_grasp_file(v->in);
    check_joint_names(grasps, hand, "--in '" + v->in + "'");
    options.run_all_directions = v->all_directions;
    const SimScene scene = SimScene::build(hand, object, protocol);
    if (!v->mjcf.empty()) {
      std::ofstream file(v->mjcf);
      require_usage(static_cast<bool>(file), "--mjcf: cannot write '" + v->mjcf + "'");
      file << scene.mjcf();
    }
    const auto start = std::chrono::steady_clock::now();
    const std::vector<GraspResult> results =
        validate_batch(scene, grasps.q, options, v->threads, grasps.q_pregrasp, grasps.q_squeeze);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (grasps.hand.empty()) grasps.hand = hand.name();
    write_validation_results(v->out, grasps, results, scene, DEXSYNTH_VERSION);
    int succeeded = 0, filtered = 0, flagged = 0, diverged = 0;
    for (const GraspResult& r : results) {
      succeeded += r.success;
      filtered += r.filter_success;
      flagged += r.penetration_flagged;
      diverged += r.diverged;
    }
    const int threads = v->threads > 0 ? v->threads : tbb::info::default_concurrency();
    std::cout << "validate: " << results.size() << " grasps of " << hand.name() << " on " << object.name
              << " (" << scene.object_mass().mass << " kg) under '" << protocol.name << "': " << succeeded
              << " succeeded, " << filtered << " pass the filter, " << flagged << " flagged for penetration, "
              << diverged << " diverged; " << seconds << " s on " << threads << " threads -> " << v->out
              << "\n";
  });

  // render
  struct RenderArgs {
    CommonArgs common;
    std::string in, out;
    int index = 0, size = 400;
    bool after = false, no_fast_paths = false;
  };
  auto r = std::make_shared<RenderArgs>();
  CLI::App* render =
      app.add_subcommand("render", "PNG of a grasp (hand collision geometry and object), 3 views");
  add_common(render, r->common);
  render->add_option("--in", r->in, "Grasps HDF5 (as for validate)")->required()->check(existing_file());
  render->add_option("--index", r->index, "Which grasp (row of q)");
  render->add_option("--out", r->out, "PNG file")->required();
  render->add_option("--size", r->size, "Pixels per view");
  render->add_flag("--after", r->after, "Second row: after the protocol's test (the object where it ended)");
  add_fast_paths_flag(render, r->no_fast_paths);
  render->callback([r] {
    apply_fast_paths_flag(r->no_fast_paths);
    require_usage(r->size >= 16 && r->size <= 8192,
                  "--size: " + std::to_string(r->size) + " must be within [16, 8192]");
    const Protocol protocol = make_protocol(r->common.protocol);
    require_writable_output(r->out, "--out");
    const HandModel hand = HandModel::from_urdf(r->common.hand);
    const SimObject object = load_sim_object(r->common.object);
    const GraspSet grasps = read_grasp_file(r->in);
    check_joint_names(grasps, hand, "--in '" + r->in + "'");
    require_usage(r->index >= 0 && r->index < grasps.q.rows(),
                  "--index " + std::to_string(r->index) + ": the file has " +
                      std::to_string(grasps.q.rows()) + " grasps");
    RenderOptions options;
    options.view_width = options.view_height = r->size;
    options.after = r->after;
    GraspResult result;
    // The grasp's own closing poses, as `validate` reads them (strict closes along them).
    std::optional<ControllerTargets> poses;
    if (grasps.q_pregrasp.rows() > 0)
      poses = ControllerTargets{grasps.q_pregrasp.row(r->index).transpose(),
                                grasps.q_squeeze.row(r->index).transpose()};
    const Image image = render_grasp(hand, object, protocol, grasps.q.row(r->index).transpose(), options,
                                     r->after ? &result : nullptr, poses ? &*poses : nullptr);
    write_png(r->out, image);
    std::cout << "render: grasp " << r->index << " -> " << r->out << " (" << image.width << " x "
              << image.height << ")";
    if (r->after)
      std::cout << "; under '" << protocol.name
                << "': " << (result.success ? "success" : "failure " + result.failure) << ", "
                << result.contacts_after_closing << " contacts after closing";
    std::cout << "\n";
  });

  // heuristic-grasps
  struct HeuristicArgs {
    CommonArgs common;
    std::string out;
    int count = 16;
    std::uint64_t seed = 0;
    double max_angle = 3.141592653589793;
  };
  auto h = std::make_shared<HeuristicArgs>();
  CLI::App* heuristic =
      app.add_subcommand("heuristic-grasps",
                         "Plausible grasps without the optimiser: the hand placed around the object at "
                         "seeded random orientations, "
                         "then each closing joint turned until it touches (for demos, tests and benchmarks)");
  add_common(heuristic, h->common);
  heuristic->add_option("--out", h->out, "Grasps HDF5 (q and joint_names)")->required();
  heuristic->add_option("--count", h->count, "Number of grasps");
  heuristic->add_option("--seed", h->seed, "Seed of the orientations");
  heuristic->add_option("--max-angle", h->max_angle,
                        "Largest roll/pitch/yaw of the hand about the object, rad");
  heuristic->callback([h] {
    require_usage(h->count >= 1, "--count: " + std::to_string(h->count) + " must be >= 1");
    const Protocol protocol = make_protocol(h->common.protocol);
    require_writable_output(h->out, "--out");
    const HandModel hand = HandModel::from_urdf(h->common.hand);
    const SimObject object = load_sim_object(h->common.object);
    const SimScene scene = SimScene::build(hand, object, protocol);
    Random random(h->seed);
    GraspSet grasps;
    grasps.joint_names = hand.full_joint_names();
    grasps.hand = hand.name();
    grasps.object = object.name;
    grasps.q.resize(h->count, hand.num_full());
    for (int i = 0; i < h->count; ++i) {
      const Eigen::Vector3d angles(random.uniform(-h->max_angle, h->max_angle),
                                   random.uniform(-h->max_angle, h->max_angle),
                                   random.uniform(-h->max_angle, h->max_angle));
      grasps.q.row(i) = place_and_close(scene, hand.canonical_full_configuration(), angles).transpose();
    }
    write_grasp_file(h->out, grasps);
    std::cout << "heuristic-grasps: " << h->count << " grasps of " << hand.name() << " on " << object.name
              << " -> " << h->out << "\n";
  });
}

}  // namespace dexsynth::cli
