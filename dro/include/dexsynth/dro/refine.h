#pragma once
// The D(R,O) initialiser and the grasp refinement API (issue 12, docs/DRO.md).
//
// A D(R,O) matrix holds the distances between the hand's canonical point cloud (HandModel::point_cloud(),
// N_R points fixed on links) posed at a grasp and N_O object points: D(i, j) = |p_W(i) - o_W(j)| (metres,
// object frame = world). This header turns such a matrix, a set of target robot points or any rough
// configuration into a refined grasp:
//   matrix --multilaterate--> robot points --fit_link_poses (Kabsch)--> link poses --recover_pose (IK)-->
//   q --refine (DFC energies with contacts from the nearest candidates)--> grasp.
// Everything here is deterministic: the same inputs and options give the same bytes whatever the thread
// count; the only random choice (the contact candidates) is seeded by SynthesisOptions::seed.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexsynth/energies/terms.h"
#include "dexsynth/geometry/triangle_mesh.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::dro {

// ---------------------------------------------------------------------------------------------------
// Matrices

/// D(i, j) = |robot_W.row(i) - object_W.row(j)|: N_R x N_O for N_R x 3 and N_O x 3 points.
Eigen::MatrixXd distance_matrix(const Points3& robot_W, const Points3& object_W);

/// The robot cloud of `hand` posed at q_full (size num_full), restricted to `rows` (indices into
/// hand.point_cloud(); empty: every point, in order): rows.size() (or N) x 3.
Points3 robot_points(const HandModel& hand, const Eigen::VectorXd& q_full, const std::vector<int>& rows = {});

/// The exact matrix of grasp q_full on an object cloud (N_O x 3): N_R x N_O, N_R = rows.size() or the
/// hand's cloud size.
Eigen::MatrixXd exact_matrix(const HandModel& hand, const Eigen::VectorXd& q_full, const Points3& object_W,
                             const std::vector<int>& rows = {});

/// Throws InputError naming `where` and the field unless `distances` (N_R x N_O) fits: N_R equals
/// rows.size() (or the hand's cloud size when rows is empty), N_O equals object_W.rows() (N_O >= 4),
/// every entry finite and >= 0, every object point finite, rows distinct and inside the hand's cloud.
void check_matrix(const HandModel& hand, const Eigen::MatrixXd& distances, const Points3& object_W,
                  const std::vector<int>& rows, const std::string& where);

// ---------------------------------------------------------------------------------------------------
// Multilateration: each robot point from its row of distances

enum class Multilateration {
  kClosedForm,  ///< the seed's code: |p - o_j|^2 = d_j^2 minus the first equation, linear least squares
  kRobust,      ///< the k smallest distances, weights falling with distance, Huber IRLS on |p - o_j| - d_j
};
const char* to_string(Multilateration method);

struct MultilaterationOptions {
  Multilateration method = Multilateration::kRobust;  ///< the default: docs/DRO.md measures both
  /// Robust: the k smallest distances of each row. All (512) by default: under independent noise on every
  /// entry fewer only lose information (docs/DRO.md: k = 48 is 4.5x worse at 5 mm than k = 512).
  int nearest = 512;
  double weight_length = 0.2;  ///< robust: weight 1 / (d_j + weight_length)^2 (m): a mild fall-off
  double huber = 0.01;         ///< robust: Huber threshold on |p - o_j| - d_j (m)
  int iterations = 2;  ///< robust: Gauss-Newton / IRLS iterations per point, at most (docs/DRO.md: a third
                       ///< changes the error < 1 um at 2 and 5 mm noise)
  double tolerance = 1e-8;  ///< robust: stop once a step moves the point less than this (m)
};

/// The robot points (N_R x 3) from distances (N_R x N_O) to object points (N_O x 3, N_O >= 4, not
/// coplanar). No checks beyond the sizes: call check_matrix first for user input.
Points3 multilaterate(const Eigen::MatrixXd& distances, const Points3& object_W,
                      const MultilaterationOptions& options = {});

// ---------------------------------------------------------------------------------------------------
// Pose recovery

/// One link's rigid fit of its canonical points (link frame) to recovered points (world).
struct LinkFit {
  int link = -1;
  int num_points = 0;       ///< cloud points on the link that took part
  bool determined = false;  ///< >= 3 points, not collinear: X_WL is a full pose
  Eigen::Isometry3d X_WL = Eigen::Isometry3d::Identity();
  double rms = 0.0;  ///< RMS distance of the fitted link points to the recovered ones (m)
};

/// Per link of the cloud: Kabsch/SVD from p_L of the cloud points in `rows` (empty: all) to points_W
/// (rows.size() x 3, same order), reflections fixed. `robust`: iteratively reweighted (Cauchy weights on
/// the point residuals, scale from their median), so wrong points (a corrupted matrix row) count little.
std::vector<LinkFit> fit_link_poses(const HandModel& hand, const Points3& points_W,
                                    const std::vector<int>& rows = {}, bool robust = true);

enum class IkSolver {
  kGaussNewton,  ///< the seed's: damped linearised least squares, step <= max_step per joint, clamped
  kNlopt,        ///< the same residual through solve_with_nlopt (SynthesisOptions::nlopt's algorithm)
  kIpopt,        ///< the same residual through solve_with_ipopt (Gauss-Newton Hessian)
};
enum class IkTargets {
  kOriginsAndTips,  ///< the seed's: origins of the links with a determined fit, and the virtual tip points
  kPoints,          ///< every recovered cloud point
};

struct RecoveryOptions {
  bool robust_fit = true;
  IkSolver solver = IkSolver::kGaussNewton;
  IkTargets targets = IkTargets::kOriginsAndTips;
  int max_iterations = 64;
  double max_step = 0.5;     ///< largest change of any coordinate per iteration (rad or m)
  double damping = 1e-9;     ///< Levenberg damping, relative to the largest diagonal of J^T J
  double tolerance = 1e-12;  ///< stop when the step's largest coordinate is below this
  /// Links whose fit is not determined (fewer than 3 points) add their points as targets, so no cloud
  /// point is left out of the joints' fit.
  bool undetermined_link_points = true;
};

struct Recovery {
  Eigen::VectorXd q_full;      ///< the recovered configuration (full vector)
  Points3 points_W;            ///< the recovered robot points (rows as given)
  std::vector<LinkFit> links;  ///< per fitted link
  double link_rms = 0.0;       ///< RMS over the links' fit residuals (m)
  double ik_rms = 0.0;         ///< RMS of the IK targets' residuals at q (m)
  double cloud_rms = 0.0;      ///< RMS of FK(q)'s cloud against points_W (m)
  int ik_iterations = 0;
  std::string ik_status;
};

/// From recovered robot points (rows.size() x 3; empty rows: all N points): link fits, a start from
/// them (base from the base link's fit, each joint from its links' relative rotation), then the IK.
Recovery recover_pose(const HandModel& hand, const Points3& points_W, const std::vector<int>& rows = {},
                      const RecoveryOptions& options = {}, const SynthesisOptions& solver_options = {});

// ---------------------------------------------------------------------------------------------------
// Refinement

/// Keeps posed link points near targets: r_k = (p_W(k) - t_k) / sqrt(K) (3K residuals), so its energy is
/// the mean squared distance (m^2).
class TargetPointTerm final : public EnergyTerm {
 public:
  TargetPointTerm(std::vector<LinkPoint> points, Points3 targets_W);
  std::string name() const override { return "target_points"; }
  int num_residuals(const HandModel&, int) const override { return 3 * static_cast<int>(points_.size()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  std::vector<LinkPoint> points_;
  Points3 targets_W_;
  double scale_;
};

/// What to refine: a matrix with its object cloud, target robot points, or a configuration.
struct RefineInput {
  enum class Kind { kMatrix, kPoints, kConfiguration };
  Kind kind = Kind::kConfiguration;
  Eigen::MatrixXd distances;  ///< kMatrix: N_R x N_O
  Points3 object_W;           ///< kMatrix: N_O x 3
  Points3 points_W;           ///< kPoints: N_R x 3 target robot points
  std::vector<int> rows;      ///< kMatrix, kPoints: cloud index of each row (empty: all, in order)
  Eigen::VectorXd q_full;     ///< kConfiguration: num_full

  static RefineInput matrix(Eigen::MatrixXd distances, Points3 object_W, std::vector<int> rows = {});
  static RefineInput points(Points3 points_W, std::vector<int> rows = {});
  static RefineInput configuration(Eigen::VectorXd q_full);
};

/// The synthesis options a refinement starts from: those of `synthesize`, but NLopt stops at a relative
/// step of 1e-4, not 1e-6. A refinement starts near a grasp; the looser tolerance halves its solver
/// evaluations and holds as often under both protocols (docs/DRO.md, "Solver tolerance").
SynthesisOptions refinement_synthesis_defaults();

struct RefineOptions {
  MultilaterationOptions multilateration;
  RecoveryOptions recovery;
  /// The refinement's energy and solver as in `synthesize`: weights, solver (kExploreOnly: recovery only),
  /// nlopt/ipopt, palm, table, link_penetration, candidates_per_finger or contact_file, seed (of the
  /// candidates), threads. num_grasps, first_index, initializer, explorer and initial_q_full are unused.
  SynthesisOptions synthesis = refinement_synthesis_defaults();
  /// Weight of TargetPointTerm (mean squared distance of the cloud to the recovered points, or to the
  /// start's cloud for a configuration input); 0 leaves the term out. 1e3: 1 cm RMS costs 0.1.
  double target_weight = 0.0;
  /// Contacts are the candidates nearest the surface at the start; after each solve they are chosen
  /// again and, if any changed, solved again, up to this many solves.
  int contact_passes = 2;
};

struct RefinedGrasp {
  SynthesizedGrasp grasp;        ///< q_full, energy, terms, contacts, summary, contact gap, penetration
  Eigen::VectorXd start_q_full;  ///< where the refinement started (the recovered q for matrices/points)
  Recovery recovery;             ///< empty (q_full size 0) for a configuration input
  double start_energy = 0.0;     ///< the energy at start_q_full, start contacts
  double ranking_energy = 0.0;   ///< the energy without target_points: what rank_by_energy sorts
};

struct RefineResult {
  std::vector<RefinedGrasp> grasps;
  std::vector<std::string> term_names;
  double seconds = 0.0;
  /// As a SynthesisResult (what `generate` writes): grasps in order.
  SynthesisResult as_synthesis_result() const;
};

/// Refines one input. Throws InputError for a bad input (check_matrix; wrong sizes; NaN) or options.
RefinedGrasp refine(const HandModel& hand, const SynthesisObject& object, const RefineInput& input,
                    const RefineOptions& options = {});

/// Every input over TBB threads (options.synthesis.threads); the same result for any thread count. Inputs
/// are checked before any work starts.
RefineResult refine_batch(const HandModel& hand, const SynthesisObject& object,
                          const std::vector<RefineInput>& inputs, const RefineOptions& options = {});

// ---------------------------------------------------------------------------------------------------
// The seed's tabletop mode (appendix A.2)

struct TabletopOptions {
  int orientations = 32;
  int top = 5;
  Eigen::Vector3d top_down_W = Eigen::Vector3d(0, 0, -1);  ///< palm direction of the first orientation
  Eigen::Vector3d side_W = Eigen::Vector3d(-1, 0, 0);      ///< of the last (hand on the +x side)
  double palm_cone_degrees = 15.0;
  /// The table plane z = table_height; NaN: the lowest surface sample of the object (it rests on it).
  double table_height = NAN;
  RefineOptions refine;  ///< palm and table are set per orientation; explorer of synthesis for no input
};

struct TabletopResult {
  std::vector<Eigen::Vector3d> palm_directions_W;  ///< per orientation, slerped top-down to side
  RefineResult candidates;                         ///< one grasp per orientation
  std::vector<int> top;  ///< indices into candidates.grasps, lowest ranking energy first
};

/// One grasp per palm orientation with the palm and table constraints, ranked. `inputs`: empty (each
/// grasp synthesised with the palm cone: initialiser, exploration and polish of `synthesize`), one (its
/// recovered or given pose turned about the object's centre of mass so the palm faces each direction,
/// then refined) or one per orientation (each refined under its own direction).
TabletopResult tabletop(const HandModel& hand, const SynthesisObject& object,
                        const std::vector<RefineInput>& inputs, const TabletopOptions& options = {});

// ---------------------------------------------------------------------------------------------------
// Files (docs/FORMAT.md, "D(R,O) matrices")

/// A batch of matrices with their object clouds.
struct MatrixSet {
  std::vector<Eigen::MatrixXd> distances;  ///< n matrices, N_R x N_O
  std::vector<Points3> object_W;           ///< n clouds N_O x 3 (or one shared by all)
  std::vector<int> rows;                   ///< cloud index of each matrix row; empty: all, in order
  Eigen::MatrixXd q;                       ///< n x num_full grasps they came from; 0 x 0 when unknown
  std::vector<std::string> joint_names;    ///< with q
  std::string hand, object;                ///< attributes ("" when absent)
  bool float32 = false;                    ///< element type when written (read: as found)
  const Points3& object_at(size_t i) const { return object_W.size() == 1 ? object_W[0] : object_W[i]; }
};

/// Reads HDF5 (`distances`, `object_points`, ...) or .npy (`distances` alone: `object_cloud` names the
/// .npy of the object points, required). float32 or float64, one matrix (2-D) or a batch (3-D). Throws
/// InputError naming the file and dataset for a missing dataset, another element type or rank, or sizes
/// that disagree. Entries are not checked here (check_matrix).
MatrixSet read_matrices(const std::filesystem::path& path, const std::filesystem::path& object_cloud = {});

/// Writes .h5 (every field) or .npy (the distances; the object clouds to `<path stem>.object_points.npy`
/// beside it), atomically (a temporary renamed into place). Throws InputError for an unwritable folder.
void write_matrices(const std::filesystem::path& path, const MatrixSet& matrices);

/// The object clouds' path that write_matrices uses beside a .npy matrix file.
std::filesystem::path npy_object_cloud_path(const std::filesystem::path& matrices_npy);

/// Whether `path` is an HDF5 file holding a `distances` dataset (else e.g. a grasp file with `q`).
bool is_matrix_file(const std::filesystem::path& path);

/// Target robot points: HDF5 dataset `points` (N_R x 3 or n x N_R x 3), with optional `robot_indices`.
/// Returns per sample N_R x 3; fills `rows`. Empty when the file has no `points`.
std::vector<Points3> read_target_points(const std::filesystem::path& path, std::vector<int>& rows);

}  // namespace dexsynth::dro
