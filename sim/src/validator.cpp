#include "dexsynth/sim/validator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <mujoco/mujoco.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/parallel.h"

namespace dexsynth {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* warning_name(int i) {
  switch (i) {
    case mjWARN_INERTIA:
      return "inertia";
    case mjWARN_CONTACTFULL:
      return "contact_full";
    case mjWARN_CNSTRFULL:
      return "constraint_full";
    case mjWARN_VGEOMFULL:
      return "vgeom_full";
    case mjWARN_BADQPOS:
      return "bad_qpos";
    case mjWARN_BADQVEL:
      return "bad_qvel";
    case mjWARN_BADQACC:
      return "bad_qacc";
    case mjWARN_BADCTRL:
      return "bad_ctrl";
    default:
      return "other";
  }
}

struct ObjectPose {
  Eigen::Vector3d p_WO;
  Eigen::Quaterniond q_WO;
};

class Run {
 public:
  Run(const SimScene& scene, mjData* d) : s_(scene), m_(scene.model()), d_(d), p_(scene.protocol()) {}

  void reset() { mj_resetData(m_, d_); }

  void set_configuration(const Eigen::VectorXd& q_full) {
    for (int i = 0; i < q_full.size(); ++i) d_->qpos[s_.qpos_address(i)] = q_full[i];
    mjtNum* object = d_->qpos + s_.object_qpos();
    object[0] = object[1] = object[2] = 0.0;
    object[3] = 1.0;
    object[4] = object[5] = object[6] = 0.0;
    mju_zero(d_->qvel, m_->nv);
  }

  void set_targets(const Eigen::VectorXd& q_full) {
    for (int i = 0; i < q_full.size(); ++i)
      if (s_.actuator(i) >= 0) d_->ctrl[s_.actuator(i)] = q_full[i];
  }

  void set_base_target(const Eigen::VectorXd& q_full) { s_.set_hold_targets(d_, q_full); }

  void set_force(const std::array<double, 3>& direction, double magnitude) {
    mjtNum* f = d_->xfrc_applied + 6 * s_.object_body();
    mju_zero(f, 6);
    for (int k = 0; k < 3; ++k) f[k] = magnitude * direction[k];
  }

  // Deepest hand-object and hand-hand penetrations at the current configuration, m (>= 0).
  PenetrationDepths penetration() {
    mj_kinematics(m_, d_);
    mj_collision(m_, d_);
    PenetrationDepths depth;
    for (int k = 0; k < d_->ncon; ++k) {
      const mjContact& c = d_->contact[k];
      if (is_hand_object(c))
        depth.object = std::max(depth.object, -c.dist);
      else if (s_.is_hand_geom(c.geom1) && s_.is_hand_geom(c.geom2))
        depth.self = std::max(depth.self, -c.dist);
    }
    return depth;
  }

  PenetrationDepths penetration_at(const Eigen::VectorXd& q_full) {
    reset();
    set_configuration(q_full);
    return penetration();
  }

  bool is_hand_object(const mjContact& c) const {
    return (s_.is_hand_geom(c.geom1) && s_.is_object_geom(c.geom2)) ||
           (s_.is_object_geom(c.geom1) && s_.is_hand_geom(c.geom2));
  }

  // Hand-object contacts found at the last step, and the distinct hand bodies among them.
  std::pair<int, int> contacts() const {
    int points = 0;
    std::vector<int> bodies;
    for (int k = 0; k < d_->ncon; ++k) {
      const mjContact& c = d_->contact[k];
      if (!is_hand_object(c)) continue;
      ++points;
      const int hand_geom = s_.is_hand_geom(c.geom1) ? c.geom1 : c.geom2;
      const int body = m_->geom_bodyid[hand_geom];
      if (std::find(bodies.begin(), bodies.end(), body) == bodies.end()) bodies.push_back(body);
    }
    return {points, static_cast<int>(bodies.size())};
  }

  // Steps `count` times; false (with the reason in `result`) when the simulation went bad.
  bool advance(int count, GraspResult& result) {
    for (int i = 0; i < count; ++i) {
      mj_step(m_, d_);
      if (d_->warning[mjWARN_BADQACC].number || d_->warning[mjWARN_BADQPOS].number ||
          d_->warning[mjWARN_BADQVEL].number || d_->warning[mjWARN_BADCTRL].number) {
        result.diverged = true;
        result.failure = "diverged";
        return false;
      }
      if (d_->warning[mjWARN_CONTACTFULL].number || d_->warning[mjWARN_CNSTRFULL].number) {
        result.failure = "buffer_full";
        return false;
      }
      const ObjectPose pose = object_pose();
      if (!pose.p_WO.allFinite() || pose.p_WO.norm() > 1e3) {
        result.diverged = true;
        result.failure = "diverged";
        return false;
      }
    }
    return true;
  }

  ObjectPose object_pose() const {
    const mjtNum* q = d_->qpos + s_.object_qpos();
    return {Eigen::Vector3d(q[0], q[1], q[2]), Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized()};
  }

  // The hand's q_full now, base pose in world.
  Eigen::VectorXd q_world(int num_full) const {
    Eigen::VectorXd q(num_full);
    for (int i = 0; i < num_full; ++i) q[i] = d_->qpos[s_.qpos_address(i)];
    return q;
  }

  void collect_warnings(GraspResult& result) const {
    for (int i = 0; i < mjNWARNING; ++i)
      if (d_->warning[i].number > 0)
        result.warnings.push_back(std::string(warning_name(i)) + " x" +
                                  std::to_string(d_->warning[i].number));
  }

  int steps(double seconds) const { return static_cast<int>(std::lround(seconds / p_.timestep)); }

 private:
  const SimScene& s_;
  const mjModel* m_;
  mjData* d_;
  const Protocol& p_;
};

double rotation_angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.inverse() * b).angle();
}

}  // namespace

Eigen::Matrix3d rotation_xyz(const Eigen::Vector3d& angles) {
  return (Eigen::AngleAxisd(angles.x(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(angles.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(angles.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Vector3d xyz_angles(const Eigen::Matrix3d& R, const Eigen::Vector3d& near) {
  // R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b, R22 = cos a cos b, R01 = -cos b sin c, R00 = cos
  // b cos c.
  Eigen::Vector3d angles;
  angles.y() = std::asin(std::clamp(R(0, 2), -1.0, 1.0));
  if (std::abs(R(0, 2)) < 1.0 - 1e-12) {
    angles.x() = std::atan2(-R(1, 2), R(2, 2));
    angles.z() = std::atan2(-R(0, 1), R(0, 0));
  } else {  // gimbal lock: put everything in roll
    angles.x() = std::atan2(R(2, 1), R(1, 1));
    angles.z() = 0.0;
  }
  for (int k = 0; k < 3; ++k)
    angles[k] += 2.0 * std::numbers::pi * std::round((near[k] - angles[k]) / (2.0 * std::numbers::pi));
  return angles;
}

SimData::SimData(const SimScene& scene) : scene_(&scene), data_(mj_makeData(scene.model())) {
  if (!data_) throw std::runtime_error("MuJoCo: mj_makeData failed");
}
SimData::~SimData() {
  mj_deleteData(data_);
  if (closed_) mj_deleteData(closed_);
}
mjData_* SimData::closed() {
  if (!closed_) closed_ = mj_makeData(scene_->model());
  if (!closed_) throw std::runtime_error("MuJoCo: mj_makeData failed");
  return closed_;
}

namespace {

// Penetration of the grasp and of the opened pose, with the object and (where the hand collides with
// itself) within the hand; false when either fails the protocol at once.
bool check_initial_penetration(Run& run, const Protocol& p, const Eigen::VectorXd& q_full, GraspResult& r) {
  const PenetrationDepths at_grasp = run.penetration_at(q_full);
  const PenetrationDepths at_start = run.penetration_at(r.q_outer);
  r.grasp_penetration = at_grasp.object;
  r.initial_penetration = at_start.object;
  if (p.hand_self_collision) {
    r.grasp_self_penetration = at_grasp.self;
    r.initial_self_penetration = at_start.self;
  }
  r.penetration_flagged = std::max(r.grasp_penetration, r.initial_penetration) > p.flag_penetration;
  if (p.max_initial_penetration >= 0.0 && r.initial_penetration > p.max_initial_penetration) {
    r.failure = "penetration";
    return false;
  }
  if (p.max_self_penetration >= 0.0 && std::max(at_grasp.self, at_start.self) > p.max_self_penetration) {
    r.failure = "self_penetration";
    return false;
  }
  return true;
}

// The object's pose change since its start (the origin, unrotated), as the closing columns record it.
void record_closing(const ObjectPose& closed, GraspResult& r) {
  r.closing_displacement = closed.p_WO.norm();
  r.closing_rotation = rotation_angle(Eigen::Quaterniond::Identity(), closed.q_WO);
}

// The paper's schedule: close once, then each force in turn; the displacement is measured from the end of
// closing (or the start). False when the simulation failed.
bool run_sequential(Run& run, const Protocol& p, const ValidateOptions& options,
                    const Eigen::VectorXd& q_full, double force, GraspResult& r) {
  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  run.reset();
  run.set_configuration(r.q_outer);
  run.set_base_target(q_full);
  run.set_targets(r.q_inner);
  if (!run.advance(run.steps(p.closing_time), r)) return false;
  std::tie(r.contacts_after_closing, r.links_in_contact) = run.contacts();
  const ObjectPose closed = run.object_pose();
  record_closing(closed, r);
  if (options.closing_only) return true;
  const ObjectPose reference =
      p.displacement_from_start ? ObjectPose{Eigen::Vector3d::Zero(), identity} : closed;
  bool ok = true;
  for (size_t k = 0; k < p.directions.size() && ok; ++k) {
    run.set_force(p.directions[k], force);
    ok = run.advance(run.steps(p.force_time), r);
    const ObjectPose now = run.object_pose();
    r.displacement[k] = (now.p_WO - reference.p_WO).norm();
    r.rotation[k] = rotation_angle(reference.q_WO, now.q_WO);
  }
  run.set_force({0, 0, 0}, 0.0);
  if (ok) {
    const double moved = r.displacement.back(), turned = r.rotation.back();
    if (moved > p.max_displacement)
      r.failure = "moved";
    else if (p.max_rotation >= 0.0 && turned > p.max_rotation)
      r.failure = "rotated";
  }
  return ok;
}

// Pre-grasp to grasp to squeeze in interpolated steps, from a fresh reset (or, after the first direction,
// its restored copy).
bool close_per_direction(Run& run, const Protocol& p, const Eigen::VectorXd& q_full, GraspResult& r) {
  const int per_point_1 = run.steps(p.pregrasp_to_grasp_time / p.interpolation_points);
  const int per_point_2 = run.steps(p.grasp_to_squeeze_time / p.interpolation_points);
  run.reset();
  run.set_configuration(r.q_outer);
  run.set_base_target(q_full);
  run.set_force({0, 0, 0}, 0.0);
  bool ok = true;
  for (int j = 1; j <= p.interpolation_points && ok; ++j) {
    const double t = static_cast<double>(j) / p.interpolation_points;
    run.set_targets(r.q_outer + t * (q_full - r.q_outer));
    ok = run.advance(per_point_1, r);
  }
  for (int j = 1; j <= p.interpolation_points && ok; ++j) {
    const double t = static_cast<double>(j) / p.interpolation_points;
    run.set_targets(q_full + t * (r.q_inner - q_full));
    ok = run.advance(per_point_2, r);
  }
  return ok;
}

// The benchmark's schedule: per direction, close from a fresh reset, then the force, checked every
// check_interval; the displacement is measured from the start. False when the simulation failed.
bool run_per_direction(Run& run, const SimScene& scene, SimData& data, const ValidateOptions& options,
                       const Eigen::VectorXd& q_full, double force, GraspResult& r) {
  const Protocol& p = scene.protocol();
  const Eigen::Quaterniond identity = Eigen::Quaterniond::Identity();
  const size_t directions = p.directions.size();
  const int per_check = std::max(1, run.steps(p.check_interval > 0.0 ? p.check_interval : p.force_time));
  const int checks =
      std::max(1, static_cast<int>(std::lround(p.force_time * 1.0 / (per_check * p.timestep))));
  bool ok = true;
  for (size_t k = 0; k < directions && ok; ++k) {
    // Every direction starts from a fresh reset and the same closing, which MuJoCo (deterministic)
    // reproduces bit for bit: simulate it once and restore the whole mjData (state, warm start,
    // warning counters) for the other directions.
    if (k > 0 && options.reuse_closing) {
      mj_copyData(data.get(), scene.model(), data.closed());
    } else {
      if (!close_per_direction(run, p, q_full, r)) return false;
      if (k == 0) {
        std::tie(r.contacts_after_closing, r.links_in_contact) = run.contacts();
        record_closing(run.object_pose(), r);
        if (options.closing_only) return true;
      }
      if (k == 0 && directions > 1 && options.reuse_closing)
        mj_copyData(data.closed(), scene.model(), data.get());
    }
    run.set_force(p.directions[k], force);
    bool held = true;
    for (int c = 0; c < checks && ok; ++c) {
      ok = run.advance(per_check, r);
      const ObjectPose now = run.object_pose();
      r.displacement[k] = now.p_WO.norm();
      r.rotation[k] = rotation_angle(identity, now.q_WO);
      held =
          r.displacement[k] < p.max_displacement && (p.max_rotation < 0.0 || r.rotation[k] < p.max_rotation);
      if (!held) break;
    }
    if (ok && !held && r.failure.empty())
      r.failure = r.displacement[k] >= p.max_displacement ? "moved" : "rotated";
    if (!held && !options.run_all_directions) break;
  }
  return ok;
}

// The verdicts and the post-simulation state: q with the base pose in the object's final frame.
void record_final_state(const Run& run, const HandModel& hand, const Protocol& p,
                        const ValidateOptions& options, const Eigen::VectorXd& q_full, FinalState& state) {
  GraspResult& r = state.result;
  const ObjectPose end = run.object_pose();
  r.final_distance = end.p_WO.norm();
  r.success = r.failure.empty() && !options.closing_only;
  r.filter_success = r.success && (p.max_filter_distance < 0.0 || r.final_distance <= p.max_filter_distance);
  const Eigen::VectorXd q_world = run.q_world(hand.num_full());
  state.q_world = q_world;
  state.p_WO = end.p_WO;
  state.quat_WO = Eigen::Vector4d(end.q_WO.w(), end.q_WO.x(), end.q_WO.y(), end.q_WO.z());
  if (q_world.allFinite() && end.p_WO.allFinite()) {
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = q_world.head<3>();
    X_WB.linear() = rotation_xyz(q_world.segment<3>(3));
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.translation() = end.p_WO;
    X_WO.linear() = end.q_WO.toRotationMatrix();
    const Eigen::Isometry3d X_OB = X_WO.inverse() * X_WB;
    r.q_final = q_world;
    r.q_final.head<3>() = X_OB.translation();
    r.q_final.segment<3>(3) = xyz_angles(X_OB.linear(), q_full.segment<3>(3));
  } else {
    r.q_final = Eigen::VectorXd::Constant(hand.num_full(), kNaN);
  }
}

}  // namespace

FinalState simulate_grasp(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full,
                          const ValidateOptions& options, const ControllerTargets* poses) {
  const HandModel& hand = scene.hand();
  const Protocol& p = scene.protocol();
  require_input(q_full.size() == hand.num_full(), "grasp: q has " + std::to_string(q_full.size()) +
                                                      " values, hand '" + hand.name() + "' needs " +
                                                      std::to_string(hand.num_full()));
  FinalState state;
  GraspResult& r = state.result;
  r.displacement.assign(p.directions.size(), kNaN);
  r.rotation.assign(p.directions.size(), kNaN);
  r.q_final = q_full;
  r.q_outer = r.q_inner = q_full;
  state.q_world = q_full;
  if (!q_full.allFinite()) {
    r.failure = "simulator_error";
    r.warnings.push_back("q has non-finite values");
    return state;
  }

  // Controller: closing directions from the kinematics, towards the object's centre of mass.
  const ClosingAnalysis closing =
      derive_closing_directions(hand, q_full, scene.object_mass().p_OCm, options.controller);
  r.closing = closing.direction;
  const ControllerTargets targets =
      controller_targets(hand, q_full, closing.direction, p.outer_fraction, p.inner_fraction);
  r.q_outer = targets.q_outer;
  r.q_inner = targets.q_inner;
  if (poses && p.grasp_closing_poses) {
    for (const Eigen::VectorXd* pose : {&poses->q_outer, &poses->q_inner})
      require_input(pose->size() == q_full.size() &&
                        pose->head<HandModel::kNumVirtual>() == q_full.head<HandModel::kNumVirtual>(),
                    "grasp: its pre-grasp and squeeze need " + std::to_string(q_full.size()) +
                        " values and the grasp's base pose");
    if (poses->q_outer.allFinite() && poses->q_inner.allFinite()) {
      r.q_outer = poses->q_outer;
      r.q_inner = poses->q_inner;
    }
  }

  Run run(scene, data.get());
  const double force = p.force_acceleration * scene.object_mass().mass;
  try {
    if (check_initial_penetration(run, p, q_full, r)) {
      if (p.schedule == ForceSchedule::kSequential)
        run_sequential(run, p, options, q_full, force, r);
      else
        run_per_direction(run, scene, data, options, q_full, force, r);
    }
  } catch (const std::exception& error) {
    r.failure = "simulator_error";
    r.warnings.push_back(error.what());
  }
  run.collect_warnings(r);
  record_final_state(run, hand, p, options, q_full, state);
  return state;
}

PenetrationDepths penetration_depths(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full) {
  require_input(q_full.size() == scene.hand().num_full(),
                "configuration: " + std::to_string(q_full.size()) + " values, hand '" + scene.hand().name() +
                    "' needs " + std::to_string(scene.hand().num_full()));
  return Run(scene, data.get()).penetration_at(q_full);
}

GraspResult validate_grasp(const SimScene& scene, SimData& data, const Eigen::VectorXd& q_full,
                           const ValidateOptions& options, const ControllerTargets* poses) {
  return simulate_grasp(scene, data, q_full, options, poses).result;
}

std::vector<GraspResult> validate_batch(const SimScene& scene, const Eigen::MatrixXd& Q_full,
                                        const ValidateOptions& options, int threads,
                                        const Eigen::MatrixXd& Q_pregrasp, const Eigen::MatrixXd& Q_squeeze) {
  require_input(Q_full.cols() == scene.hand().num_full(),
                "grasps: " + std::to_string(Q_full.cols()) + " columns, hand '" + scene.hand().name() +
                    "' needs " + std::to_string(scene.hand().num_full()));
  const bool with_poses = Q_pregrasp.size() > 0 || Q_squeeze.size() > 0;
  for (const auto& [poses, name] : {std::pair{&Q_pregrasp, "q_pregrasp"}, std::pair{&Q_squeeze, "q_squeeze"}})
    require_input(!with_poses || (poses->rows() == Q_full.rows() && poses->cols() == Q_full.cols()),
                  std::string("grasps: ") + name + " is " + std::to_string(poses->rows()) + " x " +
                      std::to_string(poses->cols()) + ", q is " + std::to_string(Q_full.rows()) + " x " +
                      std::to_string(Q_full.cols()));
  std::vector<GraspResult> results(Q_full.rows());
  tbb::enumerable_thread_specific<std::unique_ptr<SimData>> workspaces;
  auto body = [&] {
    parallel_for_chunks(Eigen::Index(0), Eigen::Index(Q_full.rows()), [&](const auto& range) {
      std::unique_ptr<SimData>& data = workspaces.local();
      if (!data) data = std::make_unique<SimData>(scene);
      for (Eigen::Index i = range.begin(); i != range.end(); ++i)
        if (with_poses) {
          const ControllerTargets poses{Q_pregrasp.row(i).transpose(), Q_squeeze.row(i).transpose()};
          results[i] = validate_grasp(scene, *data, Q_full.row(i).transpose(), options, &poses);
        } else {
          results[i] = validate_grasp(scene, *data, Q_full.row(i).transpose(), options);
        }
    });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(body);
  } else {
    body();
  }
  return results;
}

}  // namespace dexsynth
