#pragma once
// The success-test protocols: every constant of a test in one struct, with the named presets `paper`
// (the D(R,O) paper's Isaac Gym test, seed D.1) and `strict` (modelled on the MuJoCo benchmark of
// BODex and Dexonomy). Everything a result depends on is here and is written into the output file.

#include <array>
#include <string>
#include <vector>

namespace dexsynth {

/// How the hand root (the six virtual joints) is held.
enum class BaseHold {
  kPositionControl,  ///< the virtual joints are position-controlled like the fingers (paper)
  kWeld,             ///< a weld constraint to a fixed target at the grasp's base pose (strict)
};

/// How the disturbance phase runs.
enum class ForceSchedule {
  kSequential,  ///< one closing, then the six forces one after the other (paper)
  kFreshReset,  ///< for each direction: reset, close, then that force alone (strict)
};

struct Protocol {
  std::string name;
  // Simulation.
  double timestep = 0.005;  ///< MuJoCo step, s
  int substeps = 2;         ///< MuJoCo steps per control step
  std::array<double, 3> gravity = {0.0, 0.0, 0.0};
  /// MuJoCo 2.2.2: Euler (semi-implicit: joint damping, the only velocity-dependent force here, is
  /// integrated implicitly), RK4 or implicit (the same for this model, and 3x slower in 2.2.2).
  std::string integrator = "Euler";
  std::string cone = "pyramidal";     ///< friction cone: pyramidal or elliptic
  int condim = 3;                     ///< contact dimensionality on every geom
  double friction = 3.0;              ///< sliding friction on hand and object geoms
  double torsional_friction = 0.005;  ///< used when condim >= 4
  double rolling_friction = 0.0001;   ///< used when condim 6
  double impratio = 1.0;
  int noslip_iterations = 0;
  int solver_iterations = 100;
  double tolerance = 1e-8;
  std::array<double, 2> hand_solref = {0.02, 1.0};         ///< contact solref of hand geoms
  std::array<double, 3> hand_solimp = {0.9, 0.95, 0.001};  ///< contact solimp of hand geoms
  std::array<double, 2> object_solref = {0.02, 1.0};
  std::array<double, 3> object_solimp = {0.9, 0.95, 0.001};
  bool hand_self_collision = true;  ///< non-adjacent hand links collide (pairs touching at rest excluded)
  // Hand control.
  double finger_stiffness = 1000.0;  ///< position-actuator gain kp of every URDF joint (N m/rad or N/m)
  double finger_damping = 200.0;     ///< joint damping of every URDF joint
  double armature = 0.0;             ///< joint armature of every joint (kg m^2 or kg)
  BaseHold base_hold = BaseHold::kPositionControl;
  double base_stiffness = 1000.0;  ///< kp of the virtual joints (position control)
  double base_damping = 200.0;     ///< damping of the virtual joints
  /// Under kWeld: joints between the URDF root and the palm (the deepest link holding every finger
  /// tip; ShadowHand's WRJ2, WRJ1) are part of the hand root, held rigid by a second weld of the palm
  /// at its pose in the grasp (DexGraspBench's ShadowHand has no wrist joints: its palm is the root).
  bool rigid_wrist = true;
  // Object.
  double density = 500.0;    ///< kg/m^3 when no mass is set
  double object_mass = 0.0;  ///< kg; > 0 overrides the density (inertia scaled)
  // Grasp controller (seed D): outer = q + outer_fraction (open limit - q), inner = q + inner_fraction
  // (closing limit - q).
  double outer_fraction = 0.25;
  double inner_fraction = 0.15;
  /// A grasp's own pre-grasp and squeeze poses (BODex, Dexonomy: stored with the grasp by synthesis),
  /// where given, replace q_outer and q_inner; grasps without them use the fractions above.
  bool grasp_closing_poses = false;
  // Schedule.
  ForceSchedule schedule = ForceSchedule::kSequential;
  double closing_time = 1.0;            ///< paper: q_outer -> q_inner target held for this long, s
  double pregrasp_to_grasp_time = 0.0;  ///< strict: targets interpolated q_outer -> q, s
  double grasp_to_squeeze_time = 0.0;   ///< strict: targets interpolated q -> q_inner, s
  int interpolation_points = 10;        ///< strict: target updates per interpolation phase
  double force_acceleration = 0.5;      ///< the force is this x object mass, N (m/s^2)
  double force_time = 1.0;              ///< per direction, s
  double check_interval = 0.0;          ///< strict: success checked (and stopped early) every this, s
  std::vector<std::array<double, 3>> directions;  ///< unit force directions, in order
  // Success.
  double max_displacement = 0.02;     ///< m (paper: at most; strict: under)
  double max_rotation = -1.0;         ///< rad; negative: rotation not tested
  double max_filter_distance = 0.05;  ///< m, final distance from the start for dataset filtering; <0 off
  bool displacement_from_start =
      false;  ///< strict: measured from the initial pose; paper: from after closing
  double max_initial_penetration = -1.0;  ///< m; a start deeper than this fails at once; < 0 off
  double flag_penetration = 0.01;         ///< m; deeper initial penetration is flagged in the output
  /// m; a hand penetrating itself deeper than this at the pre-grasp (q_outer) or the grasp fails at once
  /// ("self_penetration"), as DexGraspBench's does; < 0 off. Needs hand_self_collision.
  double max_self_penetration = -1.0;

  static Protocol paper();
  static Protocol strict();
  /// The preset called `name` ("paper" or "strict"); throws InputError otherwise.
  static Protocol preset(const std::string& name);
  static std::vector<std::string> preset_names() { return {"paper", "strict"}; }

  /// Every constant as one JSON object (the `protocol` attribute of result files).
  std::string to_json() const;
  /// A few lines listing every constant, for --help and logs.
  std::string describe() const;
  /// Throws InputError naming the first constant that breaks its rule.
  void validate() const;
};

const char* to_string(BaseHold hold);
const char* to_string(ForceSchedule schedule);

}  // namespace dexsynth
