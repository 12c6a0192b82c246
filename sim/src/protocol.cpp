#include "dexsynth/sim/protocol.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"

namespace dexsynth {

const char* to_string(BaseHold hold) { return hold == BaseHold::kWeld ? "weld" : "position_control"; }
const char* to_string(ForceSchedule schedule) {
  return schedule == ForceSchedule::kFreshReset ? "fresh_reset" : "sequential";
}

Protocol Protocol::paper() {
  Protocol p;
  p.name = "paper";
  // Seed D.1 / the paper's Isaac Gym code: 100 steps/s with 2 substeps, kp 1000, kd 200, friction 3.0,
  // density 500, 1 s closing, then 0.5 m/s^2 x mass along +x, +y, +z, -x, -y, -z for 1 s each.
  p.directions = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  // MuJoCo integrates joint damping implicitly but its contact solver sees only the mass matrix: a light
  // finger link pushed by kp 1000 against damping 200 then looks like a huge explicit acceleration and
  // kicks the object at first contact. Armature = timestep x damping gives the solver the effective
  // inertia the implicit damping has (as PhysX's implicit drives do); the closing dynamics barely change
  // (dominant time constant damping / stiffness = 0.2 s either way).
  p.armature = p.timestep * p.finger_damping;
  // MuJoCo's soft friction creeps under the large squeezing forces kp 1000 produces (a held sphere
  // slides out of a closed Allegro hand within a second); PhysX's friction does not. Two noslip
  // iterations remove the creep, as DexGraspBench does.
  p.noslip_iterations = 2;
  // The paper's Isaac Gym actors were created without a collision filter argument, which leaves the
  // hand's self-collisions off; it is also 3x cheaper here. The strict protocol keeps them.
  p.hand_self_collision = false;
  return p;
}

Protocol Protocol::strict() {
  Protocol p;
  p.name = "strict";
  // Modelled on DexGraspBench (BODex, Dexonomy): MuJoCo, step 0.004 s, elliptic cones, condim 4, noslip,
  // impratio 10, friction 0.6 / torsional 0.02, hand solref (0.005, 1) solimp (0.5, 0.99, 0.0001), object
  // 0.1 kg, hand root welded, fingers kp 5; per direction from a fresh reset: pre-grasp -> grasp 0.4 s,
  // grasp -> squeeze 0.4 s, 10 x mass for 2 s checked every 0.2 s; < 5 cm and < 15 degrees.
  p.timestep = 0.004;
  p.substeps = 1;
  p.cone = "elliptic";
  p.condim = 4;
  p.friction = 0.6;
  p.torsional_friction = 0.02;
  p.impratio = 10.0;
  p.noslip_iterations = 2;
  p.hand_solref = {0.005, 1.0};
  p.hand_solimp = {0.5, 0.99, 0.0001};
  p.finger_stiffness = 5.0;
  p.finger_damping = 0.1;
  p.armature = 0.001;
  p.base_hold = BaseHold::kWeld;
  p.base_stiffness = 0.0;
  p.base_damping = 0.1;
  p.object_mass = 0.1;
  p.schedule = ForceSchedule::kFreshReset;
  p.closing_time = 0.0;
  p.pregrasp_to_grasp_time = 0.4;
  p.grasp_to_squeeze_time = 0.4;
  p.interpolation_points = 10;
  p.force_acceleration = 10.0;
  p.force_time = 2.0;
  p.check_interval = 0.2;
  p.directions = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  p.max_displacement = 0.05;
  p.max_rotation = 15.0 * std::numbers::pi / 180.0;
  p.max_filter_distance = -1.0;
  p.displacement_from_start = true;
  p.max_initial_penetration = 0.01;
  p.flag_penetration = 0.01;
  p.max_self_penetration = 0.01;
  p.grasp_closing_poses = true;
  return p;
}

Protocol Protocol::preset(const std::string& name) {
  if (name == "paper") return paper();
  if (name == "strict") return strict();
  throw InputError("--protocol: unknown protocol '" + name + "' (expected paper or strict)");
}

std::string Protocol::to_json() const {
  // Every field bound by name: one added to Protocol stops this from compiling until it is written below
  // (the JSON is what result files record and a resumed filter compares).
  [[maybe_unused]] const auto& [name_, timestep_, substeps_, gravity_, integrator_, cone_, condim_, friction_,
                                torsional_friction_, rolling_friction_, impratio_, noslip_iterations_,
                                solver_iterations_, tolerance_, hand_solref_, hand_solimp_, object_solref_,
                                object_solimp_, hand_self_collision_, finger_stiffness_, finger_damping_,
                                armature_, base_hold_, base_stiffness_, base_damping_, rigid_wrist_, density_,
                                object_mass_, outer_fraction_, inner_fraction_, grasp_closing_poses_, schedule_, closing_time_,
                                pregrasp_to_grasp_time_, grasp_to_squeeze_time_, interpolation_points_,
                                force_acceleration_, force_time_, check_interval_, directions_,
                                max_displacement_, max_rotation_, max_filter_distance_,
                                displacement_from_start_, max_initial_penetration_, flag_penetration_,
                                max_self_penetration_] = *this;
  nlohmann::ordered_json j;
  j["name"] = name;
  j["simulator"] = "MuJoCo 2.2.2";
  j["timestep"] = timestep;
  j["substeps"] = substeps;
  j["control_step"] = timestep * substeps;
  j["gravity"] = gravity;
  j["integrator"] = integrator;
  j["cone"] = cone;
  j["condim"] = condim;
  j["friction"] = friction;
  j["torsional_friction"] = torsional_friction;
  j["rolling_friction"] = rolling_friction;
  j["impratio"] = impratio;
  j["noslip_iterations"] = noslip_iterations;
  j["solver_iterations"] = solver_iterations;
  j["tolerance"] = tolerance;
  j["hand_solref"] = hand_solref;
  j["hand_solimp"] = hand_solimp;
  j["object_solref"] = object_solref;
  j["object_solimp"] = object_solimp;
  j["hand_self_collision"] = hand_self_collision;
  j["finger_stiffness"] = finger_stiffness;
  j["finger_damping"] = finger_damping;
  j["armature"] = armature;
  j["base_hold"] = to_string(base_hold);
  j["base_stiffness"] = base_stiffness;
  j["base_damping"] = base_damping;
  j["rigid_wrist"] = rigid_wrist;
  j["density"] = density;
  j["object_mass"] = object_mass;
  j["outer_fraction"] = outer_fraction;
  j["inner_fraction"] = inner_fraction;
  j["grasp_closing_poses"] = grasp_closing_poses;
  j["schedule"] = to_string(schedule);
  j["closing_time"] = closing_time;
  j["pregrasp_to_grasp_time"] = pregrasp_to_grasp_time;
  j["grasp_to_squeeze_time"] = grasp_to_squeeze_time;
  j["interpolation_points"] = interpolation_points;
  j["force_acceleration"] = force_acceleration;
  j["force_time"] = force_time;
  j["check_interval"] = check_interval;
  j["directions"] = directions;
  j["max_displacement"] = max_displacement;
  j["max_rotation"] = max_rotation;
  j["max_filter_distance"] = max_filter_distance;
  j["displacement_from_start"] = displacement_from_start;
  j["max_initial_penetration"] = max_initial_penetration;
  j["flag_penetration"] = flag_penetration;
  j["max_self_penetration"] = max_self_penetration;
  return j.dump();
}

std::string Protocol::describe() const {
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(to_json());
  std::ostringstream out;
  out << name << ":";
  int column = static_cast<int>(name.size()) + 1;
  for (const auto& [key, value] : j.items()) {
    if (key == "name") continue;
    const std::string item = " " + key + "=" + value.dump();
    if (column + static_cast<int>(item.size()) > 100) {
      out << "\n   ";
      column = 3;
    }
    out << item;
    column += static_cast<int>(item.size());
  }
  return out.str();
}

void Protocol::validate() const {
  const std::string at = "protocol '" + name + "': ";
  auto value_text = [](double value) {
    std::ostringstream out;
    out << value;
    return out.str();
  };
  auto positive = [&](double value, const char* field) {
    require_input(std::isfinite(value) && value > 0.0,
                  at + field + " must be positive, got " + value_text(value));
  };
  auto not_negative = [&](double value, const char* field) {
    require_input(std::isfinite(value) && value >= 0.0,
                  at + field + " must not be negative, got " + value_text(value));
  };
  auto fraction = [&](double value, const char* field) {
    require_input(value >= 0.0 && value <= 1.0, at + field + " must lie in [0, 1], got " + value_text(value));
  };
  positive(timestep, "timestep");
  require_input(substeps >= 1, at + "substeps must be at least 1, got " + std::to_string(substeps));
  require_input(integrator == "Euler" || integrator == "RK4" || integrator == "implicit",
                at + "integrator must be Euler, RK4 or implicit (MuJoCo 2.2.2), got '" + integrator + "'");
  require_input(cone == "pyramidal" || cone == "elliptic",
                at + "cone must be pyramidal or elliptic, got '" + cone + "'");
  require_input(condim == 1 || condim == 3 || condim == 4 || condim == 6,
                at + "condim must be 1, 3, 4 or 6, got " + std::to_string(condim));
  positive(friction, "friction");
  not_negative(finger_stiffness, "finger_stiffness");
  not_negative(finger_damping, "finger_damping");
  not_negative(armature, "armature");
  require_input(object_mass > 0.0 || density > 0.0,
                at + "needs a positive density or object_mass, got density " + value_text(density) +
                    " and object_mass " + value_text(object_mass));
  fraction(outer_fraction, "outer_fraction");
  fraction(inner_fraction, "inner_fraction");
  require_input(!directions.empty(), at + "no force directions");
  not_negative(force_time, "force_time");
  not_negative(closing_time, "closing_time");
  not_negative(pregrasp_to_grasp_time, "pregrasp_to_grasp_time");
  not_negative(grasp_to_squeeze_time, "grasp_to_squeeze_time");
  not_negative(check_interval, "check_interval");
  require_input(interpolation_points >= 1,
                at + "interpolation_points must be at least 1, got " + std::to_string(interpolation_points));
  positive(max_displacement, "max_displacement");
  require_input(max_self_penetration < 0.0 || hand_self_collision,
                at + "max_self_penetration " + value_text(max_self_penetration) +
                    " needs hand_self_collision (hand-hand contacts are not computed without it)");
}

}  // namespace dexsynth
