#include "synthesis_cli.h"

#include <iomanip>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include "cli_parsing.h"
#include "dexsynth/core/error.h"

namespace dexsynth::cli {
namespace {

const std::vector<std::pair<std::string, double EnergyWeights::*>>& weight_fields() {
  static const std::vector<std::pair<std::string, double EnergyWeights::*>> fields = {
      {"force_closure", &EnergyWeights::force_closure},
      {"force_closure_rank", &EnergyWeights::force_closure_rank},
      {"wrench_resistance", &EnergyWeights::wrench_resistance},
      {"contact_distance", &EnergyWeights::contact_distance},
      {"hand_penetration", &EnergyWeights::hand_penetration},
      {"joint_limits", &EnergyWeights::joint_limits},
      {"palm_orientation", &EnergyWeights::palm_orientation},
      {"table", &EnergyWeights::table},
      {"self_penetration", &EnergyWeights::self_penetration},
      {"object_in_hand", &EnergyWeights::object_in_hand}};
  return fields;
}

std::string weight_defaults() {
  const EnergyWeights defaults;
  std::ostringstream text;
  for (const auto& [name, field] : weight_fields())
    text << (text.tellp() > 0 ? ", " : "") << name << "=" << defaults.*field;
  return text.str();
}

void set_weight(EnergyWeights& weights, const std::string& item) {
  const size_t equal = item.find('=');
  require_usage(equal != std::string::npos && equal > 0, "--weight: expected TERM=VALUE, got '" + item + "'");
  const std::string name = item.substr(0, equal), value = item.substr(equal + 1);
  for (const auto& [known, field] : weight_fields()) {
    if (known != name) continue;
    char* end = nullptr;
    const double number = std::strtod(value.c_str(), &end);
    require_usage(!value.empty() && *end == '\0' && std::isfinite(number) && number >= 0.0,
                  "--weight " + name + ": '" + value + "' is not a finite number >= 0");
    weights.*field = number;
    return;
  }
  throw UsageError("--weight: unknown term '" + name + "' (terms: " + weight_defaults() + ")");
}

void set_nlopt_option(NloptOptions& nlopt, const std::string& item) {
  const size_t equal = item.find('=');
  require_usage(equal != std::string::npos && equal > 0,
                "--nlopt-option: expected NAME=VALUE, got '" + item + "'");
  const std::string name = item.substr(0, equal), value = item.substr(equal + 1);
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  require_usage(!value.empty() && *end == '\0' && std::isfinite(number) && number > 0.0,
                "--nlopt-option " + name + ": '" + value + "' is not a finite number > 0");
  if (name == "max_evaluations") {
    require_usage(number == std::floor(number) && number <= 1e9,
                  "--nlopt-option max_evaluations: '" + value + "' is not a whole number");
    nlopt.max_evaluations = static_cast<int>(number);
  } else if (name == "relative_x_tolerance") {
    nlopt.relative_x_tolerance = number;
  } else if (name == "relative_f_tolerance") {
    nlopt.relative_f_tolerance = number;
  } else if (name == "max_seconds") {
    nlopt.max_seconds = number;
  } else {
    throw UsageError("--nlopt-option: unknown option '" + name +
                     "' (options: max_evaluations, relative_x_tolerance, relative_f_tolerance, max_seconds)");
  }
}

}  // namespace

void add_synthesis_options(CLI::App* command, SynthesisArgs& args) {
  command
      ->add_option("--solver", args.solver,
                   "Refinement: nlopt:ALGORITHM (e.g. nlopt:LD_SLSQP, nlopt:LD_LBFGS, "
                   "nlopt:LN_BOBYQA), ipopt (Gauss-Newton Hessian) or explore-only")
      ->capture_default_str();
  command->add_option("--palm-direction", args.palm_direction,
                      "Keep the palm facing x,y,z (world; e.g. 0,0,-1 for top-down grasps)");
  command->add_option("--palm-cone", args.palm_cone, "Half-angle of the palm cone, degrees")
      ->capture_default_str();
  command->add_option("--table", args.table_height,
                      "A table plane z = HEIGHT (m): no part of the hand below it");
  command->add_option("--threads", args.threads, "Worker threads (0: all cores); results do not depend on it")
      ->capture_default_str();
  command->add_option("--explore-steps", args.explore_steps,
                      "Annealing steps before refinement (default 200)");
  command->add_option("--candidates", args.candidates, "Contact candidates per finger")
      ->capture_default_str();
  command
      ->add_option("--contact-links", args.contact_links,
                   "Contacts per finger: 1 on the fingertip, 2 or 3 also on the phalanges before it "
                   "(power grasps; docs/SYNTHESIS.md)")
      ->capture_default_str();
  command
      ->add_option(
          "--distance", args.distance,
          "Object distance query: default (analytic for procedural, cached grid for meshes), cached, "
          "exact, analytic")
      ->check(CLI::IsMember({"default", "cached", "exact", "analytic"}))
      ->capture_default_str();
  command
      ->add_option("--solid", args.solid,
                   "What the grasp is made against: the mesh, or the mesh united with its convex pieces "
                   "(mesh+pieces: what the simulator collides with; the pieces fill a mug's cavity)")
      ->check(CLI::IsMember({"mesh", "mesh+pieces"}))
      ->capture_default_str();
  command->add_option("--ipopt-option", args.ipopt_options,
                      "Passed to Ipopt as NAME=VALUE (numbers as numeric or integer options, else strings); "
                      "repeatable, e.g. --ipopt-option mu_strategy=adaptive --ipopt-option max_iter=50");
  command->add_option("--nlopt-option", args.nlopt_options,
                      "NLopt's stopping rules as NAME=VALUE, repeatable: max_evaluations (default " +
                          std::to_string(NloptOptions{}.max_evaluations) +
                          "), relative_x_tolerance (default 1e-6; refine: 1e-4, docs/DRO.md), "
                          "relative_f_tolerance, max_seconds");
  command->add_option(
      "--weight", args.weights,
      "An energy term's weight as TERM=VALUE (>= 0), repeatable; terms and defaults: " + weight_defaults() +
          " (force_closure_rank: DFC's rank term, off at 0; wrench_resistance: forces in friction cones "
          "against pushes and twists, 0 for the earlier grasps; palm_orientation, "
          "table: with --palm-direction, --table; self_penetration, object_in_hand: unless "
          "--no-link-penetration)");
  command->add_flag("--link-penetration,!--no-link-penetration", args.link_penetration,
                    "Penalise self-penetration and object points inside the hand (convex hulls of the links' "
                    "collision geometry; on by default, --no-link-penetration for the earlier behaviour)");
  command
      ->add_option("--pregrasp-distance", args.pregrasp_distance,
                   "Each grasp's pre-grasp: every contact this far off the surface along the normal, in m, "
                   "stored with the grasp (q_pregrasp); the strict test closes from it. 0: no closing poses "
                   "(strict then closes from a fraction of each joint's range, as before)")
      ->capture_default_str();
  command
      ->add_option("--squeeze-distance", args.squeeze_distance,
                   "Each grasp's squeeze (q_squeeze): every contact aimed this far inside, in m; the strict "
                   "test's grip after closing")
      ->capture_default_str();
  command
      ->add_option(
          "--squeeze-force", args.squeeze_force,
          "Squeeze by force instead (N, 0: by --squeeze-distance): every contact presses with at least "
          "this normal force, the forces balanced against each other inside friction cones, for a "
          "position controller of joint stiffness --squeeze-stiffness (q_squeeze = q_touch + J^T f / kp)")
      ->capture_default_str();
  command
      ->add_option(
          "--squeeze-stiffness", args.squeeze_stiffness,
          "The finger joints' stiffness (N m / rad) the --squeeze-force squeeze is made for: the strict "
          "test's finger kp")
      ->capture_default_str();
  command
      ->add_option(
          "--attempts", args.attempts,
          "Attempts per grasp: a grasp with its fingers crossed (more than 5 mm, as --retry-check measures "
          "it), its pre-grasp sunk more than --retry-piece-depth into the object's convex pieces, its "
          "closing moving the object beyond --retry-closing-move or --retry-closing-turn, or its "
          "wrench-resistance energy above --retry-wrench, is synthesised again from a fresh start, at most "
          "this many times in all; the one that breaks the limits least is kept. 1: never (the earlier "
          "behaviour)")
      ->capture_default_str();
  command
      ->add_option("--retry-piece-depth", args.retry_piece_depth,
                   "With --attempts: how deep (m) the hand at the pre-grasp may sit inside the object's "
                   "convex pieces (what the simulator collides with) before the grasp is made again: the "
                   "strict test's own limit, since --retry-closing-move shows whether a shallower one "
                   "pushes the object away (0.002 before the closing check, 0.004 before the balanced "
                   "squeeze)")
      ->capture_default_str();
  command
      ->add_option("--retry-wrench", args.retry_wrench,
                   "With --attempts: the wrench-resistance energy (unweighted) above which a grasp is made "
                   "again, since its contacts resist a push only with large forces; 0: not checked (the "
                   "earlier behaviour)")
      ->capture_default_str();
  command
      ->add_option("--retry-pregrasp", args.retry_pregrasp,
                   "With --attempts: a pre-grasp sunk or crossed beyond the limits first opens further, its "
                   "contacts in steps of --pregrasp-distance off the surface up to this far (m), before the "
                   "grasp is made again, e.g. 0.02; 0: never")
      ->capture_default_str();
  command
      ->add_option(
          "--retry-check", args.retry_check,
          "With --attempts: what measures crossed fingers and a sunk pre-grasp: the simulator "
          "(MuJoCo's own depths in the strict test's scene, as the test measures them) or probes (48 "
          "points per link against the links' and the pieces' hulls; the earlier behaviour)")
      ->check(CLI::IsMember({"simulator", "probes"}))
      ->capture_default_str();
  command
      ->add_option("--retry-closing-move", args.retry_closing_move,
                   "With --attempts and --retry-check simulator: a grasp whose closing in the strict test's "
                   "scene (pre-grasp, grasp, squeeze, before any force) moves the object more than this "
                   "(m) or turns it more than --retry-closing-turn is made again; 0: not checked (the "
                   "earlier behaviour)")
      ->capture_default_str();
  command
      ->add_option("--retry-closing-turn", args.retry_closing_turn_degrees,
                   "With --retry-closing-move: the object's rotation while the hand closes, degrees, above "
                   "which the grasp is made again")
      ->capture_default_str();
}

SynthesisOptions make_synthesis_options(const SynthesisArgs& args, const SynthesisOptions& defaults) {
  // Checked here, before any file is read, as well as by synthesize(): a bad value is a usage error.
  require_usage(args.threads >= 0,
                "--threads: " + std::to_string(args.threads) + " must be >= 0 (0: all cores)");
  require_usage(args.candidates >= 1, "--candidates: " + std::to_string(args.candidates) + " must be >= 1");
  require_usage(args.contact_links >= 1 && args.contact_links <= 3,
                "--contact-links: " + std::to_string(args.contact_links) + " must be 1, 2 or 3");
  require_usage(args.explore_steps >= -1,
                "--explore-steps: " + std::to_string(args.explore_steps) + " must be >= 0");
  require_usage(std::isfinite(args.palm_cone) && args.palm_cone >= 0 && args.palm_cone <= 180,
                "--palm-cone: " + std::to_string(args.palm_cone) + " must be within [0, 180] degrees");
  require_usage(!std::isinf(args.table_height), "--table: must be a finite height");
  SynthesisOptions options = defaults;
  options.threads = args.threads;
  options.candidates_per_finger = args.candidates;
  options.contact_links_per_finger = args.contact_links;
  if (!args.contact_file.empty()) {
    require_usage(std::filesystem::exists(args.contact_file),
                  "--contacts '" + args.contact_file + "': no such file");
    options.contact_file = std::filesystem::absolute(args.contact_file);
  }
  if (args.explore_steps >= 0) options.explorer.steps = args.explore_steps;
  options.link_penetration = args.link_penetration;
  for (const auto& [value, name] : {std::pair{args.pregrasp_distance, "--pregrasp-distance"},
                                    std::pair{args.squeeze_distance, "--squeeze-distance"}})
    require_usage(std::isfinite(value) && value >= 0 && value <= 0.05,
                  std::string(name) + ": " + std::to_string(value) + " must be within [0, 0.05] m");
  options.closing_poses.pregrasp_distance = args.pregrasp_distance;
  options.closing_poses.squeeze_distance = args.squeeze_distance;
  require_usage(std::isfinite(args.squeeze_force) && args.squeeze_force >= 0 && args.squeeze_force <= 100,
                "--squeeze-force: " + std::to_string(args.squeeze_force) + " must be within [0, 100] N");
  require_usage(std::isfinite(args.squeeze_stiffness) && args.squeeze_stiffness > 0,
                "--squeeze-stiffness: " + std::to_string(args.squeeze_stiffness) + " must be > 0 N m / rad");
  options.closing_poses.squeeze_force = args.squeeze_force;
  options.closing_poses.squeeze_stiffness = args.squeeze_stiffness;
  require_usage(args.attempts >= 1 && args.attempts <= 100,
                "--attempts: " + std::to_string(args.attempts) + " must be within [1, 100]");
  options.retry.max_attempts = args.attempts;
  require_usage(
      std::isfinite(args.retry_piece_depth) && args.retry_piece_depth > 0 && args.retry_piece_depth <= 0.05,
      "--retry-piece-depth: " + std::to_string(args.retry_piece_depth) + " must be within (0, 0.05] m");
  require_usage(std::isfinite(args.retry_wrench) && args.retry_wrench >= 0,
                "--retry-wrench: " + std::to_string(args.retry_wrench) + " must be >= 0 (0: not checked)");
  options.retry.max_piece_penetration = args.retry_piece_depth;
  options.retry.max_wrench_resistance = args.retry_wrench;
  require_usage(std::isfinite(args.retry_pregrasp) && args.retry_pregrasp >= 0 && args.retry_pregrasp <= 0.1,
                "--retry-pregrasp: " + std::to_string(args.retry_pregrasp) + " must be within [0, 0.1] m");
  options.retry.max_pregrasp_distance = args.retry_pregrasp;
  options.retry.simulator_depths = args.retry_check == "simulator";
  require_usage(std::isfinite(args.retry_closing_move) && args.retry_closing_move >= 0 &&
                    args.retry_closing_move <= 0.1,
                "--retry-closing-move: " + std::to_string(args.retry_closing_move) +
                    " must be within [0, 0.1] m (0: not checked)");
  require_usage(std::isfinite(args.retry_closing_turn_degrees) && args.retry_closing_turn_degrees > 0 &&
                    args.retry_closing_turn_degrees <= 180,
                "--retry-closing-turn: " + std::to_string(args.retry_closing_turn_degrees) +
                    " must be within (0, 180] degrees");
  options.retry.max_closing_displacement = args.retry_closing_move;
  options.retry.max_closing_rotation = args.retry_closing_turn_degrees * std::numbers::pi / 180.0;
  if (args.solver == "ipopt") {
    options.solver = RefinementSolver::kIpopt;
  } else if (args.solver == "explore-only") {
    options.solver = RefinementSolver::kExploreOnly;
  } else if (args.solver.rfind("nlopt:", 0) == 0) {
    options.solver = RefinementSolver::kNlopt;
    options.nlopt.algorithm = args.solver.substr(6);
    as_usage([&] { check_nlopt_algorithm(options.nlopt.algorithm); });
  } else {
    throw UsageError("--solver: '" + args.solver + "' is not ipopt, nlopt:ALGORITHM or explore-only");
  }
  for (const std::string& item : args.ipopt_options) {
    const size_t equal = item.find('=');
    require_usage(equal != std::string::npos && equal > 0,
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
  for (const std::string& item : args.nlopt_options) set_nlopt_option(options.nlopt, item);
  for (const std::string& item : args.weights) set_weight(options.weights, item);
  if (!args.palm_direction.empty()) {
    const Eigen::Vector3d direction = parse_vector3(args.palm_direction, "--palm-direction");
    require_usage(direction.norm() > 1e-9,
                  "--palm-direction: '" + args.palm_direction + "' is the zero vector");
    options.palm = PalmConstraint{direction, args.palm_cone};
  }
  if (std::isfinite(args.table_height))
    options.table = TableConstraint{Eigen::Vector3d::UnitZ(), args.table_height};
  as_usage([&] { check_synthesis_options(options); });  // options that contradict each other
  return options;
}

ProgressLine::ProgressLine(std::string what, std::string unit, bool enabled)
    : what_(std::move(what)),
      unit_(std::move(unit)),
      enabled_(enabled),
      begin_(std::chrono::steady_clock::now()),
      last_(begin_) {}

void ProgressLine::update(long done, long total, const std::string& label) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (first_done_ < 0) {
    first_done_ = done;  // work found done at a resume does not count in the rate
    begin_ = now;
  }
  if (done < total && now - last_ < std::chrono::milliseconds(200)) return;
  last_ = now;
  const double seconds = std::chrono::duration<double>(now - begin_).count();
  const double rate = seconds > 0 ? (done - first_done_) / seconds : 0.0;
  std::ostringstream line;
  line << "\r" << what_ << ": " << done << "/" << total << " " << unit_ << ", " << std::fixed
       << std::setprecision(1) << rate << " " << unit_ << "/s, ETA ";
  if (rate > 0) {
    const long eta = static_cast<long>((total - done) / rate);
    line << eta / 3600 << "h" << std::setw(2) << std::setfill('0') << (eta / 60) % 60 << "m" << std::setw(2)
         << eta % 60 << "s";
  } else {
    line << "?";
  }
  if (!label.empty()) line << "  " << label;
  line << "    ";
  std::cerr << line.str() << std::flush;
}

void ProgressLine::finish() {
  if (enabled_ && first_done_ >= 0) std::cerr << "\n";
}

bool show_progress(bool quiet, bool forced) { return forced || (!quiet && isatty(STDERR_FILENO)); }

}  // namespace dexsynth::cli
