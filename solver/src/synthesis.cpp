#include "dexsynth/solver/synthesis.h"

#include "dexsynth/core/hash.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include <tbb/task_arena.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/energies/hand_collision.h"

namespace dexsynth {
namespace {

constexpr double kDegree = M_PI / 180.0;

/// A unit vector within `cone` radians of `axis`, uniform over the spherical cap.
Eigen::Vector3d jitter_direction(const Eigen::Vector3d& axis, double cone, Random& random) {
  const double cos_angle = 1.0 - random.uniform() * (1.0 - std::cos(cone));
  const double sin_angle = std::sqrt(std::max(0.0, 1.0 - cos_angle * cos_angle));
  const double phi = 2 * M_PI * random.uniform();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  return (cos_angle * axis + sin_angle * (std::cos(phi) * u + std::sin(phi) * v)).normalized();
}

double truncated_normal(double mean, double sigma, double low, double high, Random& random) {
  for (int attempt = 0; attempt < 32; ++attempt) {
    const double value = random.normal(mean, sigma);
    if (value >= low && value <= high) return value;
  }
  return std::clamp(mean, low, high);
}

}  // namespace

LinkPenetration LinkPenetration::of(const HandModel& hand, const SynthesisObject& object) {
  LinkPenetration out{HandCollisionModel::shared(hand), Points3(0, 3)};
  if (object.surface.points.rows() > 0)
    for (int index : farthest_point_sampling(object.surface.points, 256, 0)) {
      out.object_points.conservativeResize(out.object_points.rows() + 1, 3);
      out.object_points.row(out.object_points.rows() - 1) = object.surface.points.row(index);
    }
  return out;
}

GraspEnergy build_synthesis_energy(const HandModel& hand, const SynthesisObject& object,
                                   const PalmFrame& palm, const SynthesisOptions& options,
                                   const LinkPenetration* link_penetration) {
  GraspEnergy energy = GraspEnergy::with_default_terms(hand, object.field, options.weights);
  if (link_penetration) {
    std::vector<LinkPoint> cloud;
    for (int k = 0; k < hand.point_cloud().size(); ++k)
      cloud.push_back({hand.point_cloud().link[k], hand.point_cloud().p_L.row(k).transpose()});
    const HandCollisionModel& collision = *link_penetration->collision;
    energy.add(std::make_shared<SelfPenetrationTerm>(collision, cloud), options.weights.self_penetration);
    energy.add(std::make_shared<ObjectInHandTerm>(collision, link_penetration->object_points),
               options.weights.object_in_hand);
  }
  if (options.palm)
    energy.add(std::make_shared<PalmOrientationTerm>(palm, options.palm->direction_W,
                                                     options.palm->cone_degrees * kDegree),
               options.weights.palm_orientation);
  if (options.table) {
    std::vector<LinkPoint> probes;
    const HandPointCloud& cloud = hand.point_cloud();
    for (int k = 0; k < cloud.size(); ++k) probes.push_back({cloud.link[k], cloud.p_L.row(k).transpose()});
    energy.add(std::make_shared<TablePlaneTerm>(probes, options.table->normal_W, options.table->offset),
               options.weights.table);
  }
  return energy;
}

void check_synthesis_options(const SynthesisOptions& options) {
  if (options.palm) {
    require_input(options.palm->direction_W.allFinite() && options.palm->direction_W.norm() > 1e-9,
                  "synthesis: --palm-direction must be a non-zero vector");
    require_input(options.palm->cone_degrees >= 0 && options.palm->cone_degrees <= 180,
                  "synthesis: the palm cone must be within [0, 180] degrees");
  }
  if (options.palm && options.table) {
    // A palm that must face up along the table normal would have to sit under the object, below the table.
    const double angle = std::acos(std::clamp(
        options.palm->direction_W.normalized().dot(options.table->normal_W.normalized()), -1.0, 1.0));
    require_input(
        angle + options.palm->cone_degrees * kDegree > M_PI / 2,
        "synthesis: contradictory constraints: every palm direction allowed by the palm cone points up "
        "from below the table plane");
  }
  if (options.solver == RefinementSolver::kNlopt) check_nlopt_algorithm(options.nlopt.algorithm);
  for (const auto& [value, name] : {std::pair{options.closing_poses.pregrasp_distance, "--pregrasp-distance"},
                                    std::pair{options.closing_poses.squeeze_distance, "--squeeze-distance"}})
    require_input(
        std::isfinite(value) && value >= 0 && value <= 0.05,
        std::string("synthesis: ") + name + " must be within [0, 0.05] m, got " + std::to_string(value));
  require_input(
      options.retry.max_attempts >= 1 && options.retry.max_attempts <= 100 &&
          std::isfinite(options.retry.max_self_penetration) && options.retry.max_self_penetration > 0 &&
          std::isfinite(options.retry.max_piece_penetration) && options.retry.max_piece_penetration > 0 &&
          std::isfinite(options.retry.max_wrench_resistance) && options.retry.max_wrench_resistance >= 0,
      "synthesis: retry needs max_attempts within [1, 100], positive max_self_penetration and "
      "max_piece_penetration, and max_wrench_resistance >= 0 (got " +
          std::to_string(options.retry.max_attempts) + ", " +
          std::to_string(options.retry.max_self_penetration) + ", " +
          std::to_string(options.retry.max_piece_penetration) + ", " +
          std::to_string(options.retry.max_wrench_resistance) + ")");
  require_input(std::isfinite(options.retry.max_pregrasp_distance) &&
                    options.retry.max_pregrasp_distance >= 0 && options.retry.max_pregrasp_distance <= 0.1,
                "synthesis: retry.max_pregrasp_distance must be within [0, 0.1] m, got " +
                    std::to_string(options.retry.max_pregrasp_distance));
  require_input(options.contact_links_per_finger >= 1 && options.contact_links_per_finger <= 3,
                "synthesis: contact_links_per_finger must be 1, 2 or 3 (got " +
                    std::to_string(options.contact_links_per_finger) + ")");
  require_input(
      std::isfinite(options.closing_poses.squeeze_force) && options.closing_poses.squeeze_force >= 0 &&
          options.closing_poses.squeeze_force <= 100 &&
          std::isfinite(options.closing_poses.squeeze_stiffness) &&
          options.closing_poses.squeeze_stiffness > 0,
      "synthesis: --squeeze-force must be within [0, 100] N and --squeeze-stiffness positive (got " +
          std::to_string(options.closing_poses.squeeze_force) + ", " +
          std::to_string(options.closing_poses.squeeze_stiffness) + ")");
  require_input(options.closing_poses.iterations >= 1 && options.closing_poses.damping >= 0,
                "synthesis: closing_poses needs iterations >= 1 and damping >= 0");
}

ContactCandidates synthesis_contact_candidates(const HandModel& hand, const SynthesisOptions& options) {
  if (!options.contact_file.empty()) return ContactCandidates::from_file(hand, options.contact_file);
  return ContactCandidates::from_hand(hand, options.candidates_per_finger, options.seed,
                                      options.contact_links_per_finger);
}

namespace {

void check_options(const HandModel& hand, const SynthesisObject& object, const SynthesisOptions& options) {
  require_input(options.num_grasps > 0, "synthesis: the number of grasps must be positive (got " +
                                            std::to_string(options.num_grasps) + ")");
  require_input(object.surface.points.rows() > 0, "synthesis: the object has no surface samples");
  require_input(!hand.finger_tips().empty(), "synthesis: hand '" + hand.name() + "' has no fingertips");
  // An object smaller than a fingertip cannot be held between fingertips.
  const Eigen::Vector3d extent =
      object.surface.points.colwise().maxCoeff() - object.surface.points.colwise().minCoeff();
  double fingertip_size = 0.0;
  for (const FingerTip& tip : hand.finger_tips()) {
    for (const LinkGeometry& piece : hand.link(tip.finger_link).collisions) {
      const TriangleMesh mesh = piece.shape.tessellate(8);
      fingertip_size = std::max(fingertip_size, (mesh.max_corner() - mesh.min_corner()).minCoeff());
    }
  }
  require_input(extent.maxCoeff() >= 0.5 * fingertip_size,
                "synthesis: the object is " + std::to_string(1000 * extent.maxCoeff()) +
                    " mm across, less than half the fingertip thickness of hand '" + hand.name() + "' (" +
                    std::to_string(1000 * fingertip_size) + " mm): too small to grasp between fingers");
  check_synthesis_options(options);
  for (size_t i = 0; i < options.initial_q_full.size(); ++i) {
    const Eigen::VectorXd& q = options.initial_q_full[i];
    require_input(q.size() == hand.num_full(), "synthesis: initial q " + std::to_string(i) + " has " +
                                                   std::to_string(q.size()) + " values, the hand needs " +
                                                   std::to_string(hand.num_full()));
    require_input(q.allFinite(),
                  "synthesis: initial q " + std::to_string(i) + " has a NaN or infinite value");
  }
}

}  // namespace

void measure_contact_gap_and_penetration(const HandModel& hand, const ObjectField& field,
                                         const std::vector<LinkPoint>& contacts, HandData& data,
                                         SynthesizedGrasp& grasp) {
  forward_kinematics(hand, data, grasp.q_full);
  grasp.max_contact_distance = 0.0;
  for (const LinkPoint& contact : contacts)
    grasp.max_contact_distance =
        std::max(grasp.max_contact_distance,
                 std::abs(field.signed_distance(data.X_WL[contact.link] * contact.p_L, nullptr, nullptr)));
  grasp.max_penetration = 0.0;
  const Points3 cloud = posed_point_cloud(hand, data);
  for (int k = 0; k < cloud.rows(); ++k)
    grasp.max_penetration =
        std::max(grasp.max_penetration, -field.signed_distance(cloud.row(k).transpose(), nullptr, nullptr));
}

void add_closing_poses(const HandModel& hand, const ObjectField& field,
                       const std::vector<LinkPoint>& contacts, const ClosingPoseOptions& options,
                       SynthesizedGrasp& grasp) {
  grasp.q_pregrasp.resize(0);
  grasp.q_squeeze.resize(0);
  if (options.pregrasp_distance <= 0 || !grasp.q_full.allFinite()) return;
  const ClosingPoses poses = closing_poses(hand, field, grasp.q_full, contacts, options);
  grasp.q_pregrasp = poses.q_pregrasp;
  grasp.q_squeeze = poses.q_squeeze;
}

Eigen::VectorXd with_base_pose(const HandModel& hand, const Eigen::Isometry3d& X_WB, Eigen::VectorXd q) {
  // X_WB = Trans(x, y, z) Rx(roll) Ry(pitch) Rz(yaw): Eigen's XYZ Euler angles are exactly these.
  const Eigen::Vector3d angles = X_WB.linear().eulerAngles(0, 1, 2);
  q.head<3>() = X_WB.translation();
  q.segment<3>(3) = angles;
  (void)hand;
  return q;
}

Eigen::VectorXd initial_configuration(const HandModel& hand, const PalmFrame& palm,
                                      const SynthesisObject& object, const SynthesisOptions& options,
                                      Random& random) {
  const InitializerOptions& init = options.initializer;
  Eigen::VectorXd q = hand.independent_from_full(hand.canonical_full_configuration());
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  for (int i = HandModel::kNumVirtual; i < q.size(); ++i)
    if (std::isfinite(lower[i]) && std::isfinite(upper[i]))
      q[i] = truncated_normal(q[i], init.joint_sigma * (upper[i] - lower[i]), lower[i], upper[i], random);

  // Palm link pose in the base frame at these joints (virtual joints zero: base = world).
  HandData data(hand);
  Eigen::VectorXd q_base = q;
  q_base.head<6>().setZero();
  forward_kinematics(hand, data, hand.full_from_independent(q_base));
  const Eigen::Isometry3d X_BP = data.X_WL[palm.link];

  const Points3& points = object.surface.points;
  const Points3& normals = object.surface.normals;
  const Eigen::Vector3d com = object.field.centre_of_mass();
  const double cone = init.jitter_degrees * kDegree;
  Eigen::Vector3d p = points.row(0), n = normals.row(0), approach = -n;
  bool found = false;
  for (int attempt = 0; attempt < 200 && !found; ++attempt) {
    const int k = static_cast<int>(random.index(points.rows()));
    p = points.row(k);
    n = normals.row(k);
    // Outward normals facing away from the centre: skips the insides of pockets, as the hull would.
    if (n.dot(p - com) <= 0.0) continue;
    approach = jitter_direction(-n, cone, random);
    if (options.palm &&
        approach.dot(options.palm->direction_W.normalized()) < std::cos(options.palm->cone_degrees * kDegree))
      continue;
    found = true;
  }
  if (!found && options.palm) {
    // Approach from the side the palm must face: the surface point farthest against that direction.
    const Eigen::Vector3d d = options.palm->direction_W.normalized();
    Eigen::Index best;
    (points * (-d)).maxCoeff(&best);
    p = points.row(best);
    n = -d;
    approach = jitter_direction(d, options.palm->cone_degrees * kDegree, random);
  }
  const double roll = 2 * M_PI * random.uniform();
  const Eigen::Matrix3d R_WP =
      Eigen::AngleAxisd(roll, approach).toRotationMatrix() *
      Eigen::Quaterniond::FromTwoVectors(palm.approach_P, approach).toRotationMatrix();
  const double back_off = random.uniform(init.back_off_min, init.back_off_max);
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.linear() = R_WP;
  X_WP.translation() = p - approach * back_off - R_WP * palm.centre_P;
  return with_base_pose(hand, X_WP * X_BP.inverse(), q);
}

SynthesisResult synthesize(const HandModel& hand, const SynthesisObject& object,
                           const SynthesisOptions& options, const ProgressCallback& progress) {
  check_options(hand, object, options);
  const auto begin = std::chrono::steady_clock::now();
  const PalmFrame palm = estimate_palm_frame(hand);
  const std::optional<LinkPenetration> link_penetration =
      options.link_penetration ? std::optional(LinkPenetration::of(hand, object)) : std::nullopt;
  const GraspEnergy energy =
      build_synthesis_energy(hand, object, palm, options, link_penetration ? &*link_penetration : nullptr);
  // The checks of the retries where the simulator's own depths are not given, on 48 points spread over every
  // link's collision surface: crossed fingers against the self-penetration term's hulls (the 512-point cloud
  // the energy uses puts too few points on a fingertip to see two sunk side by side into each other), and the
  // hand sunk into the simulator's convex pieces (which fill a mug's cavity where the mesh the energy sees is
  // open).
  const bool retrying = options.retry.max_attempts > 1;
  const bool probing = retrying && !object.simulated_depths;
  std::vector<LinkPoint> probes;
  if (probing) {
    Random probe_random(0);
    for (int link = 0; link < hand.num_links(); ++link)
      if (!hand.link(link).collisions.empty())
        for (const LinkPoint& point : link_surface_points(hand, link, 48, probe_random))
          probes.push_back(point);
  }
  std::optional<SelfPenetrationTerm> crossing_check;
  if (probing && link_penetration) crossing_check.emplace(*link_penetration->collision, probes);
  std::vector<LinkHull> piece_hulls;  // in the object's frame, the world of synthesis
  if (probing && object.simulated_pieces)
    for (const TriangleMesh& piece : *object.simulated_pieces)
      if (LinkHull hull = half_spaces_of(piece); hull.offsets.size() > 0)
        piece_hulls.push_back(std::move(hull));
  // How far the hand at q breaks the retry limits: the larger of (deepest crossing / its limit) and, with
  // `pieces`, (deepest point inside a piece / its limit); above 1 the attempt is made again.
  const auto violation = [&](const Eigen::VectorXd& q, HandData& data, bool pieces) {
    if (object.simulated_depths) {  // what the strict test itself measures
      const SimulatedDepths depths = object.simulated_depths(hand.full_from_independent(q));
      return std::max(depths.self / options.retry.max_self_penetration,
                      pieces ? depths.object / options.retry.max_piece_penetration : 0.0);
    }
    forward_kinematics(hand, data, hand.full_from_independent(q));
    double crossing = 0.0, sunk = 0.0;
    if (crossing_check) {
      Eigen::VectorXd r(crossing_check->num_residuals(hand, 0));
      crossing_check->evaluate(TermInput{hand, data, q, object.field, {}}, r, nullptr);
      if (r.size() > 0) crossing = r.maxCoeff();
    }
    if (pieces)
      for (const LinkPoint& probe : probes) {
        const Eigen::Vector3d p_W = data.X_WL[probe.link] * probe.p_L;
        for (const LinkHull& hull : piece_hulls)
          if ((p_W - hull.centre_L).squaredNorm() <= hull.radius * hull.radius)
            sunk = std::max(sunk, hull.depth_above(p_W, sunk, nullptr));
      }
    return std::max(crossing / options.retry.max_self_penetration,
                    sunk / options.retry.max_piece_penetration);
  };
  const ContactCandidates candidates = synthesis_contact_candidates(hand, options);
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  SynthesisResult result;
  result.term_names = energy.term_names();
  int wrench_index = -1;
  for (size_t t = 0; t < result.term_names.size(); ++t)
    if (result.term_names[t] == "wrench_resistance") wrench_index = static_cast<int>(t);
  result.grasps.resize(options.num_grasps);
  std::mutex progress_mutex;
  int finished = 0;

  // One attempt at grasp `index` from the seed `attempt_seed`; returns its score at the grasp and the
  // pre-grasp (zero without retries).
  const auto attempt_grasp = [&](int index, int attempt, std::uint64_t attempt_seed,
                                 SynthesizedGrasp& grasp) {
    Random random(attempt_seed);
    HandData data(hand);
    // A retry of a given start begins at the initialiser: from the same start the optimiser mostly makes
    // the same crossing again (docs/LEARNING.md, "--init dro").
    Eigen::VectorXd q =
        options.initial_q_full.empty() || attempt > 0
            ? initial_configuration(hand, palm, object, options, random)
            : hand.independent_from_full(options.initial_q_full[index % options.initial_q_full.size()]);
    q = q.cwiseMax(lower).cwiseMin(upper);
    std::vector<int> choice;
    for (const auto& finger : candidates.per_finger)
      choice.push_back(static_cast<int>(random.index(finger.size())));

    // Exploration: RMS-normalised gradient steps, contact switches, Metropolis acceptance.
    const ExplorerOptions& explore = options.explorer;
    GraspEnergy::Evaluation current, proposal;
    energy.evaluate(q, candidates.select(choice), data, current, true);
    Eigen::VectorXd mean_square = current.gradient.cwiseAbs2();
    for (int step = 0; step < explore.steps; ++step) {
      const double step_size =
          explore.step_size * std::pow(explore.step_decay, step / std::max(1, explore.step_decay_interval));
      const double temperature =
          explore.temperature *
          std::pow(explore.temperature_decay, step / std::max(1, explore.temperature_decay_interval));
      mean_square = 0.9 * mean_square + 0.1 * current.gradient.cwiseAbs2();
      Eigen::VectorXd candidate_q =
          q - step_size * current.gradient.cwiseQuotient((mean_square.cwiseSqrt().array() + 1e-12).matrix());
      if (explore.noise > 0)
        for (int i = 0; i < candidate_q.size(); ++i)
          candidate_q[i] += explore.noise * step_size * random.normal();
      candidate_q = candidate_q.cwiseMax(lower).cwiseMin(upper);
      std::vector<int> candidate_choice = choice;
      if (random.uniform() < explore.switch_probability) {
        const int finger = static_cast<int>(random.index(candidate_choice.size()));
        candidate_choice[finger] = static_cast<int>(random.index(candidates.per_finger[finger].size()));
      }
      energy.evaluate(candidate_q, candidates.select(candidate_choice), data, proposal, true);
      const bool accept =
          std::isfinite(proposal.value) &&
          (proposal.value <= current.value ||
           random.uniform() < std::exp((current.value - proposal.value) / std::max(temperature, 1e-300)));
      if (accept) {
        q = candidate_q;
        choice = candidate_choice;
        std::swap(current, proposal);
      }
    }
    grasp.explore_energy = current.value;
    grasp.contacts = choice;
    const std::vector<LinkPoint> contacts = candidates.select(choice);

    if (options.solver != RefinementSolver::kExploreOnly) {
      const GraspProblem problem(energy, contacts);
      grasp.summary = options.solver == RefinementSolver::kIpopt
                          ? solve_with_ipopt(problem, q, options.ipopt).summary
                          : solve_with_nlopt(problem, q, options.nlopt);
      if (!grasp.summary.q.allFinite()) {
        // A NaN or infinity in the solve (a broken distance query, an overflow) is a failure of this grasp,
        // reported as such; its q is never taken (it was written out as a NaN grasp before).
        grasp.summary.converged = false;
        grasp.summary.status = "non_finite_q (" + grasp.summary.status + "); the explored grasp is kept";
      } else if (grasp.summary.final_energy <= current.value || !std::isfinite(current.value)) {
        q = grasp.summary.q;
      }
    }
    energy.evaluate(q, contacts, data, current, false);
    if (!std::isfinite(current.value) && grasp.summary.status.rfind("non_finite", 0) != 0) {
      grasp.summary.converged = false;
      grasp.summary.status =
          "non_finite_energy" +
          (grasp.summary.status.empty() ? std::string() : " (" + grasp.summary.status + ")");
    }
    grasp.q_full = hand.full_from_independent(q);
    grasp.energy = current.value;
    grasp.terms = current.term_values;
    measure_contact_gap_and_penetration(hand, object.field, contacts, data, grasp);
    add_closing_poses(hand, object.field, contacts, options.closing_poses, grasp);
    if (!retrying) return RetryScore{};
    // The strict test checks crossed fingers at the pre-grasp and the grasp, and the hand sunk into the
    // pieces where it starts, at the pre-grasp (at the grasp the contacts press into them).
    double worst = violation(q, data, false);
    if (grasp.q_pregrasp.size() > 0) {
      double at_pregrasp = violation(hand.independent_from_full(grasp.q_pregrasp), data, true);
      // A pre-grasp beyond the limits opens further (RetryOptions::max_pregrasp_distance); the nearest that
      // is within them, or else the least beyond, is kept.
      ClosingPoseOptions wider = options.closing_poses;
      const double step = options.closing_poses.pregrasp_distance;
      for (int k = 2; at_pregrasp > 1.0 && k * step <= options.retry.max_pregrasp_distance + 1e-12; ++k) {
        wider.pregrasp_distance = k * step;
        const Eigen::VectorXd q_pregrasp =
            closing_poses(hand, object.field, grasp.q_full, contacts, wider).q_pregrasp;
        const double at_wider = violation(hand.independent_from_full(q_pregrasp), data, true);
        if (at_wider < at_pregrasp) {
          grasp.q_pregrasp = q_pregrasp;
          at_pregrasp = at_wider;
        }
      }
      worst = std::max(worst, at_pregrasp);
    }
    // What the strict test fails at once comes first: an attempt beyond those limits ranks behind every
    // attempt within them, so a weak but clear grasp is kept before a firm crossed or sunk one.
    if (!(worst <= 1.0)) return RetryScore{true, worst};
    // Most strict verdicts are decided while the hand closes: a grasp that pushes or turns the object as its
    // fingers arrive rarely holds it against the push that follows.
    if (object.simulated_closing && options.retry.checks_closing() && grasp.q_pregrasp.size() > 0) {
      const SimulatedClosing closing =
          object.simulated_closing(grasp.q_full, grasp.q_pregrasp, grasp.q_squeeze);
      worst = std::max(worst, closing.failed
                                  ? std::numeric_limits<double>::infinity()
                                  : std::max(closing.displacement / options.retry.max_closing_displacement,
                                             closing.rotation / options.retry.max_closing_rotation));
    }
    // Contacts that resist pushes and twists only with large forces slide under the strict test's push.
    if (options.retry.max_wrench_resistance > 0 && wrench_index >= 0 && options.weights.wrench_resistance > 0)
      worst = std::max(worst, grasp.terms[wrench_index] / options.weights.wrench_resistance /
                                  options.retry.max_wrench_resistance);
    return RetryScore{false, worst};
  };

  auto make_grasp = [&](int index) {
    SynthesizedGrasp& grasp = result.grasps[index];
    const std::uint64_t seed =
        split_seed(options.seed, options.first_index + static_cast<std::uint64_t>(index));
    // Attempt 0 draws from the grasp's seed, attempt a > 0 from split_seed(seed, a); the first within the
    // retry limits is kept, else the attempt that breaks them least.
    RetryScore kept_score;
    for (int attempt = 0; attempt < options.retry.max_attempts; ++attempt) {
      SynthesizedGrasp candidate;
      RetryScore score = attempt_grasp(
          index, attempt, attempt == 0 ? seed : split_seed(seed, static_cast<std::uint64_t>(attempt)),
          candidate);
      if (!std::isfinite(score.ratio)) score.ratio = std::numeric_limits<double>::infinity();
      if (attempt == 0 || score < kept_score) {
        grasp = std::move(candidate);
        grasp.attempt = attempt;
        kept_score = score;
      }
      grasp.attempts = attempt + 1;
      if (score.within()) break;
    }
    grasp.seed = seed;
    if (progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(++finished, options.num_grasps);
    }
  };

  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] { parallel_for_each_index(0, options.num_grasps, make_grasp); });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return result;
}

}  // namespace dexsynth
