#pragma once
// Grasp synthesis: initialise around the object, explore with annealed noisy gradient steps and
// contact switches (DFC / DexGraspNet style), then polish each sample with Ipopt (or NLopt) with its
// contacts fixed. Every grasp has its own seed derived from (options.seed, index), so the output does
// not depend on the thread count.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/geometry/triangle_mesh.h"
#include "dexsynth/solver/closing_poses.h"
#include "dexsynth/solver/solvers.h"

namespace dexsynth {

/// The simulator's deepest penetrations with the hand at one configuration and the object at its start, m.
struct SimulatedDepths {
  double object = 0.0;  ///< hand into the object
  double self = 0.0;    ///< hand into itself (the link pairs that collide in the simulator)
};

/// What the object did while the simulator's hand closed on it from a grasp's pre-grasp through the grasp to
/// its squeeze, before any force (the strict test's closing, which decides most of its verdicts).
struct SimulatedClosing {
  double displacement = 0.0;  ///< of the object from its start, m
  double rotation = 0.0;      ///< rad
  bool failed = false;  ///< the test failed before or during the closing (penetration, a bad simulation)
};

/// What synthesis reads of an object: its field and surface samples with outward normals (the
/// initialiser's candidate approach points).
struct SynthesisObject {
  const ObjectField& field;
  SurfaceSamples surface;
  /// The convex pieces the simulator collides with, in the field's frame (null: unknown). With them a grasp
  /// whose hand sinks into them (RetryOptions::max_piece_penetration) is made again.
  const std::vector<TriangleMesh>* simulated_pieces = nullptr;
  /// The simulator's own depths at a configuration (q_full), which the strict test fails a grasp by before
  /// it closes (null: not known). With it, the retries check these depths instead of their own probes of
  /// the pieces and of crossed links (RetryOptions). Called from several threads at once.
  std::function<SimulatedDepths(const Eigen::VectorXd& q_full)> simulated_depths = nullptr;
  /// The simulator's closing of a grasp (q_full) from its pre-grasp to its squeeze (full configurations)
  /// (null: not known). With it, a grasp whose closing moves or turns the object beyond
  /// RetryOptions::max_closing_displacement or max_closing_rotation is made again. Called from several
  /// threads at once.
  std::function<SimulatedClosing(const Eigen::VectorXd& q_full, const Eigen::VectorXd& q_pregrasp,
                                 const Eigen::VectorXd& q_squeeze)>
      simulated_closing = nullptr;
};

struct PalmConstraint {
  Eigen::Vector3d direction_W = Eigen::Vector3d(0, 0, -1);  ///< where the palm should face (top-down: -z)
  double cone_degrees = 30.0;
};

struct TableConstraint {
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();
  double offset = 0.0;  ///< the plane normal . p = offset; nothing of the hand below it
};

struct InitializerOptions {
  double back_off_min = 0.01;  ///< palm centre distance beyond the approach point along its normal (m)
  double back_off_max = 0.05;
  double jitter_degrees = 30.0;  ///< approach direction within this cone around the inward normal
  double joint_sigma = 0.1;      ///< truncated normal around the canonical pose, in units of joint range
};

struct ExplorerOptions {
  int steps = 200;
  double step_size = 0.005;  ///< per-coordinate step of the normalised gradient
  double step_decay = 0.95;  ///< every `step_decay_interval` steps
  int step_decay_interval = 50;
  double temperature = 1.0;         ///< Metropolis temperature, in energy units
  double temperature_decay = 0.95;  ///< every `temperature_decay_interval` steps
  int temperature_decay_interval = 30;
  double switch_probability = 0.5;  ///< chance per step that one finger's contact moves to another candidate
  double noise = 0.0;               ///< extra Gaussian noise on each step, in units of step_size
};

enum class RefinementSolver { kIpopt, kNlopt, kExploreOnly };

/// A grasp that the strict test would fail before any force is applied is synthesised again from a fresh
/// start, up to `max_attempts` in all: at the grasp or its pre-grasp, a point of a link's collision surface
/// (48 spread per link) deeper than `max_self_penetration` inside the hull of a link the self-penetration
/// term checks it against (crossed fingers; needs link_penetration), or deeper than `max_piece_penetration`
/// inside one of the simulator's convex pieces (SynthesisObject::simulated_pieces). Where the simulator's
/// own depths are known (SynthesisObject::simulated_depths), they replace both probes: its hand-hand depth
/// at the grasp and pre-grasp, and its hand-object depth at the pre-grasp. The optimiser rarely undoes
/// either once made. A grasp whose wrench-resistance term (unweighted) ends above
/// `max_wrench_resistance` is made again too: such contacts resist a push only with large forces, and slide.
/// Where the simulator's closing is known (SynthesisObject::simulated_closing), a grasp whose closing moves
/// the object more than `max_closing_displacement` or turns it more than `max_closing_rotation` is made
/// again: such grasps rarely hold under the strict test's force (docs/SYNTHESIS.md).
/// When no attempt is within every limit, the kept one is the least beyond the crossing and piece limits
/// (which the strict test fails at once), and among attempts within those, the least beyond the closing and
/// wrench ones.
struct RetryOptions {
  int max_attempts = 5;                 ///< 1: no retries (3 before the closing check)
  double max_self_penetration = 0.005;  ///< m
  /// m: a pre-grasp this deep in the pieces fails the strict test at once. (0.002 before the closing
  /// check, which shows whether a shallower one pushes the object away: docs/SYNTHESIS.md.)
  double max_piece_penetration = 0.01;
  double max_wrench_resistance =
      1.3;  ///< of WrenchResistanceTerm's energy; 0: not checked (docs/SYNTHESIS.md)
  /// m: a pre-grasp beyond the crossing or piece limits opens further before the grasp is made again, its
  /// contacts in steps of ClosingPoseOptions::pregrasp_distance off the surface up to this far; the grasp
  /// and squeeze stay. The simulator's hulls of links and pieces reach beyond what the energy sees, and a
  /// closing that starts inside them pushes the object away. 0 (the default: measured, it helps some hands
  /// and costs others; docs/SYNTHESIS.md): the pre-grasp stays where it was made.
  double max_pregrasp_distance = 0.0;
  /// Check the simulator's own depths instead of the probes where the caller can give them
  /// (SynthesisObject::simulated_depths; dataset's SynthesisTarget::prepare_retries reads this flag).
  bool simulator_depths = true;
  /// m and rad: the object's motion while the simulator's hand closes (SynthesisObject::simulated_closing;
  /// dataset's SynthesisTarget::prepare_retries makes it where both are > 0 and simulator_depths is on).
  /// 0: not checked.
  double max_closing_displacement = 0.01;
  double max_closing_rotation = 10.0 * std::numbers::pi / 180.0;
  bool checks_closing() const { return max_closing_displacement > 0.0 && max_closing_rotation > 0.0; }
};

/// How far one attempt breaks the retry limits: whether it is beyond a limit the strict test fails at once
/// (crossed fingers, a sunk pre-grasp), and its largest ratio of a measure to its limit. Attempts rank by
/// the first, then by the ratio; an attempt within every limit ends the retries.
struct RetryScore {
  bool beyond_hard_limits = false;
  double ratio = 0.0;
  bool within() const { return !beyond_hard_limits && ratio <= 1.0; }
  bool operator<(const RetryScore& other) const {
    return beyond_hard_limits != other.beyond_hard_limits ? !beyond_hard_limits : ratio < other.ratio;
  }
};

struct SynthesisOptions {
  int num_grasps = 16;
  std::uint64_t seed = 0;
  /// Grasp i takes its seed from (seed, first_index + i): a run split into chunks [first_index,
  /// first_index + num_grasps) gives the same grasps as one run.
  std::uint64_t first_index = 0;
  RefinementSolver solver = RefinementSolver::kNlopt;  ///< SLSQP by default: see docs/BENCHMARKS.md
  EnergyWeights weights;
  int candidates_per_finger = 24;
  /// Contacts per finger: 1 on the fingertip link; 2 or 3 also on the phalanges before it
  /// (ContactCandidates::from_hand), for grasps that wrap the object (docs/SYNTHESIS.md, "Contacts on the
  /// phalanges": Barrett holds more often with 2, the other hands less).
  int contact_links_per_finger = 1;
  /// A per-hand contact override (ContactCandidates::from_file) instead of candidates_per_finger
  /// automatic ones per fingertip; empty: automatic.
  std::filesystem::path contact_file;
  InitializerOptions initializer;
  ExplorerOptions explorer;
  IpoptOptions ipopt;
  NloptOptions nlopt;
  std::optional<PalmConstraint> palm;
  std::optional<TableConstraint> table;
  /// Also penalise self-penetration between non-adjacent links and object points inside the hand (convex
  /// hulls of the links' collision geometry). On by default: grasps whose fingers cross fail the strict
  /// test (docs/SYNTHESIS.md, "Link penetration by default").
  bool link_penetration = true;
  /// Each grasp's pre-grasp and squeeze poses (solver/closing_poses.h), which the strict test closes
  /// along; a pregrasp_distance of 0 makes none.
  ClosingPoseOptions closing_poses;
  RetryOptions retry;
  /// Instead of the initialiser: start grasp i from initial_q_full[i % size] (full vectors). Its retries
  /// (RetryOptions) start from the initialiser; max_attempts = 1 keeps every grasp on its given start.
  std::vector<Eigen::VectorXd> initial_q_full;
  int threads = 0;  ///< 0: TBB's default
};

struct SynthesizedGrasp {
  std::uint64_t seed = 0;       ///< from (options.seed, index); attempt a > 0 drew from split_seed(seed, a)
  int attempt = 0;              ///< the attempt kept (RetryOptions), 0 the first
  int attempts = 1;             ///< attempts made
  Eigen::VectorXd q_full;       ///< the grasp (full joint vector, base pose included)
  double energy = 0.0;          ///< weighted total at the grasp
  std::vector<double> terms;    ///< weighted energy per term (SynthesisResult::term_names)
  std::vector<int> contacts;    ///< candidate index per finger
  double explore_energy = 0.0;  ///< energy after exploration, before refinement
  double max_contact_distance = 0.0;  ///< max |phi| over the contacts (m)
  double max_penetration = 0.0;       ///< deepest hand point-cloud point inside the object (m, >= 0)
  /// Pre-grasp and squeeze (full vectors; empty when closing_poses.pregrasp_distance is 0).
  Eigen::VectorXd q_pregrasp, q_squeeze;
  SolveSummary summary;  ///< of the refinement (empty solver name for explore-only)
};

struct SynthesisResult {
  std::vector<SynthesizedGrasp> grasps;
  std::vector<std::string> term_names;
  double seconds = 0.0;
};

/// Called after each finished grasp with (finished, total); from worker threads, serialised.
using ProgressCallback = std::function<void(int, int)>;

/// Throws InputError when options contradict themselves or are out of range, whatever the hand and
/// object: the palm constraint (a non-zero direction, a cone within [0, 180] degrees), a palm cone that
/// only allows palms facing up from under the table, an unknown NLopt algorithm. `synthesize` calls it;
/// a command line calls it first to report these as usage errors.
void check_synthesis_options(const SynthesisOptions& options);

/// The contact candidates a synthesis with `options` places its contacts on: options.contact_file's, else
/// ContactCandidates::from_hand with candidates_per_finger, seed and contact_links_per_finger.
ContactCandidates synthesis_contact_candidates(const HandModel& hand, const SynthesisOptions& options);

/// Synthesises options.num_grasps grasps. Throws InputError for bad options (N < 0, an object that is
/// tiny next to the fingers, a NaN initial q, contradictory constraints) naming the option.
SynthesisResult synthesize(const HandModel& hand, const SynthesisObject& object,
                           const SynthesisOptions& options, const ProgressCallback& progress = {});

/// What the link-penetration terms of one hand and object need: the hand's shared collision hulls and the
/// object's 256 farthest-point surface samples. Made once per batch; every energy of the batch reads it.
struct LinkPenetration {
  std::shared_ptr<const HandCollisionModel> collision;
  Points3 object_points;
  static LinkPenetration of(const HandModel& hand, const SynthesisObject& object);
};

/// The energy `synthesize` minimises, in its order: the default terms, the link-penetration terms (when
/// `link_penetration` is given: self-penetration of the hand's cloud, the object samples inside the hand),
/// then the palm and table constraints of `options`.
GraspEnergy build_synthesis_energy(const HandModel& hand, const SynthesisObject& object,
                                   const PalmFrame& palm, const SynthesisOptions& options,
                                   const LinkPenetration* link_penetration);

/// The initialiser alone (exposed for tests and the D(R,O) hook): an independent q.
Eigen::VectorXd initial_configuration(const HandModel& hand, const PalmFrame& palm,
                                      const SynthesisObject& object, const SynthesisOptions& options,
                                      Random& random);

/// Sets grasp.max_contact_distance (max |phi| over `contacts`) and grasp.max_penetration (deepest point of
/// the hand's point cloud inside the object, >= 0) at grasp.q_full; `data` receives its forward kinematics.
void measure_contact_gap_and_penetration(const HandModel& hand, const ObjectField& field,
                                         const std::vector<LinkPoint>& contacts, HandData& data,
                                         SynthesizedGrasp& grasp);

/// Sets grasp.q_pregrasp and grasp.q_squeeze (closing_poses at grasp.q_full) when
/// options.pregrasp_distance > 0 and the grasp is finite; leaves them empty otherwise.
void add_closing_poses(const HandModel& hand, const ObjectField& field,
                       const std::vector<LinkPoint>& contacts, const ClosingPoseOptions& options,
                       SynthesizedGrasp& grasp);

/// Independent q whose base pose is X_WB with the given finger joints (q's virtual part replaced).
Eigen::VectorXd with_base_pose(const HandModel& hand, const Eigen::Isometry3d& X_WB, Eigen::VectorXd q);

}  // namespace dexsynth
