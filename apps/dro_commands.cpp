// `dexsynth refine` (a D(R,O) matrix, target points or a rough grasp in, refined grasps out in the grasp
// file format of `generate`) and `dexsynth dro matrix|perturb` (exact matrices of grasps, with optional
// noise; rough starts from grasps). docs/DRO.md, docs/FORMAT.md.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"
#include "run_cli.h"
#include "synthesis_cli.h"

namespace dexsynth::cli {
namespace {

/// What `refine --in` holds, as inputs, with the grasps the matrices came from when the file says.
struct LoadedInputs {
  std::vector<dro::RefineInput> inputs;
  std::string kind;         ///< "matrices", "points" or "grasps"
  Eigen::MatrixXd truth_q;  ///< n x num_full, or empty
};

LoadedInputs load_inputs(const HandModel& hand, const std::string& path, const std::string& object_cloud) {
  LoadedInputs loaded;
  const std::string where = "--in '" + path + "'";
  require_usage(std::filesystem::exists(path), where + ": no such file");
  // File errors name the file; prefixed with the option they came from.
  auto with_option = [](const auto& read) {
    try {
      return read();
    } catch (const InputError& error) {
      throw InputError("--in: " + std::string(error.what()));
    }
  };
  if (with_option([&] { return dro::is_matrix_file(path); })) {
    const dro::MatrixSet set = with_option([&] { return dro::read_matrices(path, object_cloud); });
    // Every hand's cloud has 512 points: only the file's own record tells another hand's matrix apart.
    require_input(set.hand.empty() || set.hand == hand.name(),
                  where + ": the matrices are of hand '" + set.hand + "' (attribute hand), --hand is '" +
                      hand.name() + "'");
    require_input(set.joint_names.empty() || set.joint_names == hand.full_joint_names(),
                  where + ": attribute joint_names differs from the joints of --hand '" + hand.name() + "'");
    loaded.kind = "matrices";
    for (size_t i = 0; i < set.distances.size(); ++i)
      loaded.inputs.push_back(dro::RefineInput::matrix(set.distances[i], set.object_at(i), set.rows));
    if (set.q.size() > 0 && set.q.cols() == hand.num_full()) loaded.truth_q = set.q;
    return loaded;
  }
  std::vector<int> rows;
  const std::vector<Points3> points = with_option([&] { return dro::read_target_points(path, rows); });
  if (!points.empty()) {
    loaded.kind = "points";
    for (const Points3& cloud : points) loaded.inputs.push_back(dro::RefineInput::points(cloud, rows));
    return loaded;
  }
  const GraspSet grasps = read_grasp_file(path);
  check_joint_names(grasps, hand, where);
  loaded.kind = "grasps";
  for (Eigen::Index i = 0; i < grasps.q.rows(); ++i)
    loaded.inputs.push_back(dro::RefineInput::configuration(grasps.q.row(i).transpose()));
  return loaded;
}

dro::Multilateration parse_multilateration(const std::string& text) {
  if (text == "closed-form") return dro::Multilateration::kClosedForm;
  if (text == "robust") return dro::Multilateration::kRobust;
  throw UsageError("--multilateration: '" + text + "' is not closed-form or robust");
}

dro::IkSolver parse_ik(const std::string& text) {
  if (text == "gauss-newton") return dro::IkSolver::kGaussNewton;
  if (text == "nlopt") return dro::IkSolver::kNlopt;
  if (text == "ipopt") return dro::IkSolver::kIpopt;
  throw UsageError("--ik: '" + text + "' is not gauss-newton, nlopt or ipopt");
}

/// Rotation angle between two rotations, degrees.
double angle_degrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

/// Per refined grasp: the recovery's residuals, and (when the matrices' grasps are known) its errors.
void add_recovery_columns(Table& table, const HandModel& hand, const std::vector<dro::RefinedGrasp>& grasps,
                          const std::vector<int>& input_index, const LoadedInputs& loaded) {
  const int n = static_cast<int>(grasps.size());
  Eigen::MatrixXd start(n, hand.num_full());
  std::vector<double> link_rms, ik_rms, cloud_rms, start_energy, ranking;
  std::vector<std::int32_t> iterations, index;
  std::vector<double> point_error, link_position_error, link_angle_error, cloud_error;
  const bool truth = loaded.truth_q.rows() > 0;
  HandData data(hand);
  for (int i = 0; i < n; ++i) {
    const dro::RefinedGrasp& g = grasps[i];
    start.row(i) = g.start_q_full.transpose();
    link_rms.push_back(g.recovery.link_rms);
    ik_rms.push_back(g.recovery.ik_rms);
    cloud_rms.push_back(g.recovery.cloud_rms);
    iterations.push_back(g.recovery.ik_iterations);
    start_energy.push_back(g.start_energy);
    ranking.push_back(g.ranking_energy);
    index.push_back(input_index[i]);
    if (!truth || g.recovery.q_full.size() == 0) continue;
    const Eigen::VectorXd q_true = loaded.truth_q.row(input_index[i]).transpose();
    const dro::RefineInput& input = loaded.inputs[input_index[i]];
    const Points3 p_true = dro::robot_points(hand, q_true, input.rows);
    point_error.push_back((g.recovery.points_W - p_true).rowwise().norm().mean());
    forward_kinematics(hand, data, q_true);
    double position = 0.0, angle = 0.0;
    int links = 0;
    for (const dro::LinkFit& fit : g.recovery.links) {
      if (!fit.determined) continue;
      position += (fit.X_WL.translation() - data.X_WL[fit.link].translation()).norm();
      angle += angle_degrees(fit.X_WL.linear(), data.X_WL[fit.link].linear());
      ++links;
    }
    link_position_error.push_back(links ? position / links : NAN);
    link_angle_error.push_back(links ? angle / links : NAN);
    cloud_error.push_back((dro::robot_points(hand, g.recovery.q_full) - dro::robot_points(hand, q_true))
                              .rowwise()
                              .norm()
                              .maxCoeff());
  }
  table.arrays["dro_input_index"] = Array::from(std::move(index));
  table.arrays["dro_start_q"] = Array::from(start);
  table.arrays["dro_start_energy"] = Array::from(std::move(start_energy));
  table.arrays["dro_ranking_energy"] = Array::from(std::move(ranking));
  table.arrays["dro_link_rms"] = Array::from(std::move(link_rms));
  table.arrays["dro_ik_rms"] = Array::from(std::move(ik_rms));
  table.arrays["dro_cloud_rms"] = Array::from(std::move(cloud_rms));
  table.arrays["dro_ik_iterations"] = Array::from(std::move(iterations));
  if (static_cast<int>(point_error.size()) == n && n > 0) {
    table.arrays["dro_point_error"] = Array::from(std::move(point_error));
    table.arrays["dro_link_position_error"] = Array::from(std::move(link_position_error));
    table.arrays["dro_link_angle_error"] = Array::from(std::move(link_angle_error));
    table.arrays["dro_recovered_cloud_error"] = Array::from(std::move(cloud_error));
  }
}

double median(std::vector<double> values) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

void add_refine_command(CLI::App& app) {
  struct Args {
    std::string hand, object, in, out, object_cloud, multilateration = "robust", ik = "gauss-newton";
    std::uint64_t seed = 0;
    double target_weight = 0.0, table_height = NAN, palm_cone = 15.0;
    int contact_passes = 2, orientations = 32, top = 5;
    bool tabletop = false, quiet = false, plain_fit = false;
    SynthesisArgs synthesis;
  };
  auto args = std::make_shared<Args>();
  CLI::App* command = app.add_subcommand(
      "refine",
      "Refine D(R,O) matrices, target robot points or rough grasps into grasps: multilateration, per-link "
      "Kabsch, joints by linearised least squares, then the DFC energies of `generate` with contacts from "
      "the nearest candidates; writes the grasp file format of `generate` (validate and dataset read it)");
  command->add_option("--hand", args->hand, "Hand URDF")->required()->check(existing_file());
  command->add_option("--object", args->object, "Object mesh (OBJ, STL, PLY) or a procedural spec")
      ->required()
      ->check(object_argument());
  command
      ->add_option(
          "--in", args->in,
          "MATRICES.h5 (`distances`, `object_points`), MATRICES.npy (with --object-cloud), POINTS.h5 "
          "(`points`) or GRASPS.h5 (`q`, `joint_names`); docs/FORMAT.md")
      ->required()
      ->check(existing_file());
  command->add_option("--object-cloud", args->object_cloud,
                      "For a .npy matrix: the object points .npy (N_O x 3 or n x N_O x 3); default "
                      "<in stem>.object_points.npy");
  command->add_option("--out", args->out, "Output grasp file (HDF5, written atomically at the end)")
      ->required();
  command->add_option("--multilateration", args->multilateration, "closed-form (the seed's) or robust")
      ->capture_default_str();
  command->add_flag(
      "--plain-fit", args->plain_fit,
      "Per-link Kabsch without reweighting (the seed's; default: Cauchy IRLS against wrong points)");
  command->add_option("--ik", args->ik, "Joint recovery: gauss-newton (the seed's), nlopt or ipopt")
      ->capture_default_str();
  command
      ->add_option("--target-weight", args->target_weight,
                   "Weight of the term keeping the refined cloud near the recovered points (mean squared "
                   "distance, m^2; 0: off)")
      ->capture_default_str();
  command
      ->add_option("--contact-passes", args->contact_passes, "Solves with contacts chosen again after each")
      ->capture_default_str();
  command->add_option("--seed", args->seed, "Seed of the contact candidates (and of tabletop synthesis)")
      ->capture_default_str();
  command->add_flag(
      "--tabletop", args->tabletop,
      "The seed's tabletop mode: --orientations palm directions from top-down to side, one grasp "
      "each with the palm cone and the table, the --top best written, best first (one input is "
      "turned about the object to face each direction; or give one input per orientation)");
  command->add_option("--orientations", args->orientations, "Tabletop: palm orientations")
      ->capture_default_str();
  command->add_option("--top", args->top, "Tabletop: grasps kept, best first")->capture_default_str();
  command->add_option("--tabletop-cone", args->palm_cone, "Tabletop: palm cone half-angle, degrees")
      ->capture_default_str();
  command->add_option("--table-height", args->table_height,
                      "Tabletop: table plane z (default: the object's lowest surface point)");
  add_synthesis_options(command, args->synthesis);
  command->add_flag("--quiet", args->quiet, "No summary line");
  command->callback([args] {
    const HandModel hand = HandModel::from_urdf(args->hand);
    dro::RefineOptions options;
    options.synthesis = as_usage(
        [&] { return make_synthesis_options(args->synthesis, dro::refinement_synthesis_defaults()); });
    options.synthesis.seed = args->seed;
    options.multilateration.method = parse_multilateration(args->multilateration);
    options.recovery.solver = parse_ik(args->ik);
    options.recovery.robust_fit = !args->plain_fit;
    options.target_weight = args->target_weight;
    options.contact_passes = args->contact_passes;
    require_usage(args->target_weight >= 0 && std::isfinite(args->target_weight),
                  "--target-weight: must be a finite number >= 0");
    require_usage(args->contact_passes >= 1, "--contact-passes: must be >= 1");
    require_writable_output(args->out, "--out");
    const LoadedInputs loaded = load_inputs(hand, args->in, args->object_cloud);
    require_input(!loaded.inputs.empty(), "--in '" + args->in + "': holds no inputs");
    SynthesisTarget target = load_synthesis_target(args->object, args->synthesis.distance, args->seed, {},
                                                   args->synthesis.solid_with_pieces());
    if (args->tabletop) target.prepare_retries(hand, options.synthesis);  // its grasps are synthesised

    dro::RefineResult result;
    std::vector<int> input_index;
    std::vector<Eigen::Vector3d> palm_directions;
    try {
      if (args->tabletop) {
        dro::TabletopOptions tabletop;
        tabletop.orientations = args->orientations;
        tabletop.top = args->top;
        tabletop.palm_cone_degrees = args->palm_cone;
        tabletop.table_height = args->table_height;
        tabletop.refine = options;
        const dro::TabletopResult made = dro::tabletop(hand, target.view(), loaded.inputs, tabletop);
        result.term_names = made.candidates.term_names;
        result.seconds = made.candidates.seconds;
        for (int index : made.top) {
          result.grasps.push_back(made.candidates.grasps[index]);
          input_index.push_back(loaded.inputs.size() == 1 ? 0 : index);
          palm_directions.push_back(made.palm_directions_W[index]);
        }
      } else {
        result = dro::refine_batch(hand, target.view(), loaded.inputs, options);
        for (size_t i = 0; i < result.grasps.size(); ++i) input_index.push_back(static_cast<int>(i));
      }
    } catch (const InputError& error) {
      // The inputs are checked before any work: name the file they came from.
      throw InputError("--in '" + args->in + "', " + error.what());
    }
    // The grasp file of `generate`, plus the recovery's columns.
    Table table = synthesis_table(hand, result.as_synthesis_result());
    add_recovery_columns(table, hand, result.grasps, input_index, loaded);
    if (args->tabletop) {
      Eigen::MatrixXd directions(palm_directions.size(), 3);
      for (size_t i = 0; i < palm_directions.size(); ++i) directions.row(i) = palm_directions[i].transpose();
      table.arrays["tabletop_palm_direction"] = Array::from(directions);
    }
    table.set_attribute("object", target.model->name());
    nlohmann::json run = nlohmann::json::parse(synthesis_options_json(options.synthesis));
    run["command"] = "refine";
    run["hand_urdf"] = args->hand;
    run["object"] = args->object;
    run["in"] = args->in;
    run["input_kind"] = loaded.kind;
    run["seed"] = args->seed;
    run["multilateration"] = args->multilateration;
    run["ik"] = args->ik;
    run["robust_fit"] = !args->plain_fit;
    run["target_weight"] = args->target_weight;
    run["contact_passes"] = args->contact_passes;
    run["distance"] = to_string(target.field->mode());
    if (args->tabletop) {
      run["tabletop"] = {
          {"orientations", args->orientations},
          {"top", args->top},
          {"palm_cone_degrees", args->palm_cone},
          {"table_height",
           std::isnan(args->table_height) ? nlohmann::json(nullptr) : nlohmann::json(args->table_height)}};
    }
    run["version"] = DEXSYNTH_VERSION;
    table.set_attribute("options", run.dump());
    write_table(args->out, table);

    if (args->quiet) return;
    std::vector<double> gap, depth;
    for (const dro::RefinedGrasp& g : result.grasps) {
      gap.push_back(g.grasp.max_contact_distance);
      depth.push_back(g.grasp.max_penetration);
    }
    std::cout << "refine: " << result.grasps.size() << " grasps of " << hand.name() << " on "
              << target.model->name() << " from " << loaded.inputs.size() << " " << loaded.kind << " in "
              << std::fixed << std::setprecision(3) << result.seconds << " s; median max contact distance "
              << std::setprecision(2) << 1000 * median(gap) << " mm, median max penetration "
              << 1000 * median(depth) << " mm -> " << args->out << "\n";
  });
}

// `dro train` and `dro predict` run dexsynth-learn, installed beside this program where the build had
// libtorch (DEXSYNTH_WITH_TORCH): only those commands then pay libtorch's loading time. Every argument
// after the command's name goes to it as it is, --help included.
void add_learning_commands(CLI::App* dro_command) {
  const std::pair<const char*, const char*> commands[] = {
      {"train",
       "Train the learned D(R,O) network on a grasp dataset (needs a build with libtorch: docs/LEARNING.md); "
       "`dexsynth dro train --help` for its options"},
      {"predict",
       "Grasps from a trained D(R,O) network: matrices -> recovery -> refinement (needs a build with "
       "libtorch); `dexsynth dro predict --help` for its options"}};
  for (const auto& [name, description] : commands) {
    CLI::App* command = dro_command->add_subcommand(name, description);
    command->prefix_command();
    command->allow_extras();
    command->set_help_flag();
    const std::string subcommand = name;
    command->callback([command, subcommand] {
      // argv[0] is what the user typed, so that its usage lines read `dexsynth dro train ...`.
      std::vector<std::string> arguments{"dexsynth dro", subcommand};
      for (const std::string& argument : command->remaining()) arguments.push_back(argument);
      run_learning_program(std::move(arguments), "`dro " + subcommand + "`");
    });
  }
}

void add_dro_subcommands(CLI::App& app) {
  CLI::App* dro_command = app.add_subcommand(
      "dro", "D(R,O) matrices: exact matrices of grasps (training targets, tests), rough starts");
  dro_command->require_subcommand(1);

  struct MatrixArgs {
    std::string hand, object, in, out;
    std::uint64_t seed = 0;
    int points = 512;
    double noise = 0.0, corrupt = 0.0, corrupt_offset = 0.03;
    bool float32 = false, shared_cloud = false;
  };
  auto m = std::make_shared<MatrixArgs>();
  CLI::App* matrix = dro_command->add_subcommand(
      "matrix", "The exact D(R,O) matrix of every grasp on a seeded object cloud (optionally with noise)");
  matrix->add_option("--hand", m->hand, "Hand URDF")->required()->check(existing_file());
  matrix->add_option("--object", m->object, "Object mesh or procedural spec")
      ->required()
      ->check(object_argument());
  matrix->add_option("--in", m->in, "Grasps HDF5 (`q`, `joint_names`)")->required()->check(existing_file());
  matrix->add_option("--out", m->out, "MATRICES.h5 (every field) or MATRICES.npy (+ .object_points.npy)")
      ->required();
  matrix->add_option("--points", m->points, "Object points per cloud")->capture_default_str();
  matrix->add_option("--seed", m->seed, "Seed of the clouds and the noise")->capture_default_str();
  matrix->add_flag("--shared-cloud", m->shared_cloud, "One object cloud for every grasp (default: one each)");
  matrix->add_option("--noise", m->noise, "Gaussian noise on every distance, m (results clamped at 0)")
      ->capture_default_str();
  matrix
      ->add_option("--corrupt", m->corrupt,
                   "Fraction of rows replaced by the distances of their point moved --corrupt-offset in a "
                   "random direction")
      ->capture_default_str();
  matrix->add_option("--corrupt-offset", m->corrupt_offset, "m")->capture_default_str();
  matrix->add_flag("--float32", m->float32, "Write float32 (default float64)");
  matrix->callback([m] {
    require_usage(m->points >= 4, "--points: at least 4");
    require_usage(m->noise >= 0 && std::isfinite(m->noise), "--noise: must be >= 0");
    require_usage(m->corrupt >= 0 && m->corrupt <= 1, "--corrupt: must be within [0, 1]");
    const HandModel hand = HandModel::from_urdf(m->hand);
    const GraspSet grasps = read_grasp_file(m->in);
    check_joint_names(grasps, hand, "--in '" + m->in + "'");
    require_input(grasps.q.rows() > 0, "--in '" + m->in + "': no grasps");
    require_writable_output(m->out, "--out");
    const SynthesisTarget target = load_synthesis_target(m->object, "default", m->seed);
    dro::MatrixSet set;
    set.float32 = m->float32;
    set.q = grasps.q;
    set.joint_names = hand.full_joint_names();
    set.hand = hand.name();
    set.object = target.model->name();
    for (Eigen::Index i = 0; i < grasps.q.rows(); ++i) {
      Random random(split_seed(m->seed, static_cast<std::uint64_t>(i)));
      if (i == 0 || !m->shared_cloud)
        set.object_W.push_back(target.model->sample_surface(m->points, random).points);
      const Eigen::VectorXd q = grasps.q.row(i).transpose();
      Points3 robot = dro::robot_points(hand, q);
      for (Eigen::Index k = 0; k < robot.rows(); ++k)
        if (m->corrupt > 0 && random.uniform() < m->corrupt)
          robot.row(k) += m->corrupt_offset * random.unit_vector().transpose();
      Eigen::MatrixXd distances = dro::distance_matrix(robot, set.object_W.back());
      if (m->noise > 0)
        for (Eigen::Index e = 0; e < distances.size(); ++e)
          distances.data()[e] = std::max(0.0, distances.data()[e] + m->noise * random.normal());
      set.distances.push_back(std::move(distances));
    }
    dro::write_matrices(m->out, set);
    std::cout << "dro matrix: " << set.distances.size() << " matrices " << set.distances[0].rows() << " x "
              << set.distances[0].cols() << " -> " << m->out << "\n";
  });

  struct PerturbArgs {
    std::string hand, in, out;
    std::uint64_t seed = 0;
    double translation = 0.02, rotation = 15.0, joints = 0.1;
  };
  auto p = std::make_shared<PerturbArgs>();
  CLI::App* perturb = dro_command->add_subcommand(
      "perturb",
      "Rough starts: every grasp's base moved and turned, its joints moved (seeded), as a grasp file");
  perturb->add_option("--hand", p->hand, "Hand URDF")->required()->check(existing_file());
  perturb->add_option("--in", p->in, "Grasps HDF5 (`q`, `joint_names`)")->required()->check(existing_file());
  perturb->add_option("--out", p->out, "Grasps HDF5")->required();
  perturb->add_option("--translation", p->translation, "Base offset, m, in a random direction")
      ->capture_default_str();
  perturb->add_option("--rotation", p->rotation, "Base turn about the palm, degrees, random axis")
      ->capture_default_str();
  perturb->add_option("--joints", p->joints, "Each joint moved by +-this fraction of its range (random sign)")
      ->capture_default_str();
  perturb->add_option("--seed", p->seed, "Seed")->capture_default_str();
  perturb->callback([p] {
    const HandModel hand = HandModel::from_urdf(p->hand);
    GraspSet grasps = read_grasp_file(p->in);
    check_joint_names(grasps, hand, "--in '" + p->in + "'");
    require_writable_output(p->out, "--out");
    const PalmFrame palm = estimate_palm_frame(hand);
    const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
    HandData data(hand);
    for (Eigen::Index i = 0; i < grasps.q.rows(); ++i) {
      Random random(split_seed(p->seed, static_cast<std::uint64_t>(i)));
      Eigen::VectorXd q = hand.independent_from_full(grasps.q.row(i).transpose());
      for (int j = HandModel::kNumVirtual; j < q.size(); ++j)
        if (std::isfinite(lower[j]) && std::isfinite(upper[j]))
          q[j] = std::clamp(q[j] + (random.uniform() < 0.5 ? -1 : 1) * p->joints * (upper[j] - lower[j]),
                            lower[j], upper[j]);
      // The base turned about the palm centre (so the turn does not also move the hand far) and moved.
      forward_kinematics(hand, data, hand.full_from_independent(q));
      const Eigen::Vector3d centre = data.X_WL[palm.link] * palm.centre_P;
      Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
      turn.linear() = Eigen::AngleAxisd(p->rotation * M_PI / 180.0, random.unit_vector()).toRotationMatrix();
      turn.translation() = centre - turn.linear() * centre + p->translation * random.unit_vector();
      q = with_base_pose(hand, turn * data.X_WL[hand.base_link()], q);
      grasps.q.row(i) = hand.full_from_independent(q).transpose();
    }
    grasps.hand = hand.name();
    write_grasp_file(p->out, grasps);
    std::cout << "dro perturb: " << grasps.q.rows() << " grasps -> " << p->out << "\n";
  });
  add_learning_commands(dro_command);
}

}  // namespace

void add_dro_commands(CLI::App& app) {
  add_refine_command(app);
  add_dro_subcommands(app);
}

}  // namespace dexsynth::cli
