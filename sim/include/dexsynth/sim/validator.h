#pragma once
// The physics success test: runs a protocol on grasps in a SimScene and reports, per grasp, whether
// the object held and why not. A grasp that diverges, overflows MuJoCo's buffers or raises a MuJoCo
// error is a failed grasp with its reason recorded, never an exception (STYLE.md 5 and 8).

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/sim/grasp_controller.h"
#include "dexsynth/sim/scene.h"

struct mjData_;

namespace dexsynth {

struct ValidateOptions {
  ControllerOptions controller;
  /// Strict protocol: keep testing the remaining directions after one fails (diagnostics); off, the
  /// test stops at the first failure as DexGraspBench does, and untested directions read NaN.
  bool run_all_directions = false;
  /// Strict protocol: simulate the closing once and restore its final mjData for every direction (the
  /// same bits as closing again from a fresh reset, which MuJoCo reproduces exactly); off, close anew per
  /// direction. Results are identical either way (tested); on is faster.
  bool reuse_closing = true;
  /// End the test when the hand has closed, before any force (strict: the first direction's closing):
  /// the penetration and closing columns and contacts_after_closing are filled as by the whole test, but
  /// no verdict is made (success and filter_success false; failure set only by a penetration or a failed
  /// simulation). For synthesis's retries: what the object did while the hand closed predicts the verdict.
  bool closing_only = false;
};

struct GraspResult {
  bool success = false;  ///< the protocol's success
  bool filter_success =
      false;            ///< success and (paper) the object ends within max_filter_distance of its start
  std::string failure;  ///< empty on success; else "moved", "rotated", "penetration", "self_penetration",
                        ///< "diverged", "buffer_full", "simulator_error", "filter_distance"
  /// Per force direction (Protocol::directions order): object displacement (m) and rotation (rad) at the
  /// end of that direction's phase, from the protocol's reference pose; NaN when not run.
  std::vector<double> displacement, rotation;
  double final_distance = 0.0;       ///< object origin's distance from its start at the end, m
  double grasp_penetration = 0.0;    ///< deepest hand-object penetration at the input grasp q, m (>= 0)
  double initial_penetration = 0.0;  ///< the same at the starting configuration q_outer, m
  bool penetration_flagged = false;  ///< either exceeds Protocol::flag_penetration
  /// Deepest hand-hand penetration (pairs that collide in the scene) at q and at q_outer, m; NaN when the
  /// protocol has no hand self-collision.
  double grasp_self_penetration = std::numeric_limits<double>::quiet_NaN();
  double initial_self_penetration = std::numeric_limits<double>::quiet_NaN();
  /// How far the object moved and turned while the hand closed, before any force (from its start; strict:
  /// the first direction's closing), m and rad; NaN when closing did not finish.
  double closing_displacement = std::numeric_limits<double>::quiet_NaN();
  double closing_rotation = std::numeric_limits<double>::quiet_NaN();
  int contacts_after_closing = 0;  ///< hand-object contact points when the closing phase ends
  int links_in_contact = 0;        ///< distinct hand links among them
  bool diverged = false;
  std::vector<std::string> warnings;  ///< MuJoCo warnings raised, with counts, and simulator errors
  Eigen::VectorXd q_final;            ///< post-simulation q_full, base pose in the object's final frame
  Eigen::VectorXd q_outer, q_inner;   ///< the controller's start and target (q_full)
  ClosingDirections closing;          ///< per independent coordinate, as the controller used it
};

/// Per-thread MuJoCo state for one scene.
class SimData {
 public:
  explicit SimData(const SimScene& scene);
  ~SimData();
  SimData(const SimData&) = delete;
  SimData& operator=(const SimData&) = delete;
  mjData_* get() const { return data_; }
  /// A second mjData, made on first use: the strict protocol keeps the state after closing in it.
  mjData_* closed();

 private:
  const SimScene* scene_;
  mjData_* data_;
  mjData_* closed_ = nullptr;
};

/// Tests one grasp (q_full, size num_full, object frame = world). `data` is reset first, so the result
/// depends only on the scene and the grasp. Throws InputError only for a q of the wrong size.
/// `poses`, when given and the protocol's grasp_closing_poses is on, are the grasp's own pre-grasp
/// (q_outer) and squeeze (q_inner), full configurations whose base pose must equal the grasp's.
GraspResult validate_grasp(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full,
                           const ValidateOptions& options = {}, const ControllerTargets* poses = nullptr);

/// MuJoCo's deepest hand-object and hand-hand (link pairs that collide in the scene) penetrations with the
/// hand at q_full and the object at its start, m (>= 0): what validate_grasp checks before it closes, at the
/// grasp and its pre-grasp. `data` is reset first.
struct PenetrationDepths {
  double object = 0.0, self = 0.0;
};
PenetrationDepths penetration_depths(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full);

/// Tests every row of Q_full (n x num_full) in parallel on `threads` threads (0: TBB's default). The
/// results, bit for bit, do not depend on the thread count.
/// Q_pregrasp and Q_squeeze: empty, or each grasp's own poses (n x num_full each; see validate_grasp).
std::vector<GraspResult> validate_batch(const SimScene& scene, const Eigen::MatrixXd& Q_full,
                                        const ValidateOptions& options = {}, int threads = 0,
                                        const Eigen::MatrixXd& Q_pregrasp = {},
                                        const Eigen::MatrixXd& Q_squeeze = {});

/// Simulation state at the end of a test, for pictures: the hand configuration (q_full in world) and
/// the object pose. Runs the same test as validate_grasp.
struct FinalState {
  GraspResult result;
  Eigen::VectorXd q_world;  ///< q_full with the base pose in world
  Eigen::Vector3d p_WO = Eigen::Vector3d::Zero();
  Eigen::Vector4d quat_WO = Eigen::Vector4d(1, 0, 0, 0);  ///< w x y z
};
FinalState simulate_grasp(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full,
                          const ValidateOptions& options = {}, const ControllerTargets* poses = nullptr);

/// Intrinsic XYZ angles (roll, pitch, yaw) of R = Rx(roll) Ry(pitch) Rz(yaw), each shifted by a multiple
/// of 2 pi to lie nearest `near`.
Eigen::Vector3d xyz_angles(const Eigen::Matrix3d& R, const Eigen::Vector3d& near = Eigen::Vector3d::Zero());
/// Rx(roll) Ry(pitch) Rz(yaw).
Eigen::Matrix3d rotation_xyz(const Eigen::Vector3d& angles);

}  // namespace dexsynth
