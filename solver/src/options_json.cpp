#include "dexsynth/solver/options_json.h"

#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"

namespace dexsynth {

using nlohmann::json;

// Each to_json/from_json pair binds every field of its struct by structured binding, so a field added to
// the struct stops this file from compiling until it is serialised as well.

namespace {

// Enumerations by name; an unknown name is an error, not the first value.
constexpr std::pair<HessianApproximation, const char*> kHessianNames[] = {
    {HessianApproximation::kGaussNewton, "gauss-newton"},
    {HessianApproximation::kLimitedMemory, "limited-memory"}};
constexpr std::pair<IpoptLinearSolver, const char*> kLinearSolverNames[] = {
    {IpoptLinearSolver::kDenseLdl, "dense-ldl"}, {IpoptLinearSolver::kMumps, "mumps"}};
constexpr std::pair<RefinementSolver, const char*> kSolverNames[] = {
    {RefinementSolver::kIpopt, "ipopt"},
    {RefinementSolver::kNlopt, "nlopt"},
    {RefinementSolver::kExploreOnly, "explore-only"}};

template <typename Enum, size_t N>
std::string enum_name(Enum value, const std::pair<Enum, const char*> (&names)[N]) {
  for (const auto& [candidate, name] : names)
    if (candidate == value) return name;
  throw std::logic_error("options_json: an enumerator without a name");
}

template <typename Enum, size_t N>
Enum enum_value(const std::string& text, const std::pair<Enum, const char*> (&names)[N],
                const std::string& field) {
  std::string known;
  for (const auto& [value, name] : names) {
    if (text == name) return value;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError("synthesis options: field '" + field + "': unknown value '" + text + "' (expected " +
                   known + ")");
}

}  // namespace

namespace {

// Reads j[key] into value, naming the field path when it is missing or of another type.
template <typename T>
void read(const json& j, const char* key, T& value, const std::string& where) {
  const std::string field = where + "." + key;
  require_input(j.is_object() && j.contains(key), "synthesis options: no field '" + field + "'");
  try {
    value = j.at(key).get<T>();
  } catch (const json::exception& error) {
    throw InputError("synthesis options: field '" + field + "': " + error.what());
  }
}

json vector_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Vector3d read_vector(const json& j, const char* key, const std::string& where) {
  std::vector<double> values;
  read(j, key, values, where);
  require_input(values.size() == 3, "synthesis options: field '" + where + "." + key + "' needs 3 numbers");
  return {values[0], values[1], values[2]};
}

json weights_json(const EnergyWeights& o) {
  const auto& [force_closure, force_closure_rank, wrench_resistance, contact_distance, hand_penetration,
               joint_limits, palm_orientation, table, self_penetration, object_in_hand] = o;
  return {{"force_closure", force_closure},         {"force_closure_rank", force_closure_rank},
          {"wrench_resistance", wrench_resistance}, {"contact_distance", contact_distance},
          {"hand_penetration", hand_penetration},   {"joint_limits", joint_limits},
          {"palm_orientation", palm_orientation},   {"table", table},
          {"self_penetration", self_penetration},   {"object_in_hand", object_in_hand}};
}

void read_weights(const json& j, EnergyWeights& o, const std::string& w) {
  auto& [force_closure, force_closure_rank, wrench_resistance, contact_distance, hand_penetration,
         joint_limits, palm_orientation, table, self_penetration, object_in_hand] = o;
  read(j, "force_closure", force_closure, w);
  read(j, "force_closure_rank", force_closure_rank, w);
  read(j, "wrench_resistance", wrench_resistance, w);
  read(j, "contact_distance", contact_distance, w);
  read(j, "hand_penetration", hand_penetration, w);
  read(j, "joint_limits", joint_limits, w);
  read(j, "palm_orientation", palm_orientation, w);
  read(j, "table", table, w);
  read(j, "self_penetration", self_penetration, w);
  read(j, "object_in_hand", object_in_hand, w);
}

json initializer_json(const InitializerOptions& o) {
  const auto& [back_off_min, back_off_max, jitter_degrees, joint_sigma] = o;
  return {{"back_off_min", back_off_min},
          {"back_off_max", back_off_max},
          {"jitter_degrees", jitter_degrees},
          {"joint_sigma", joint_sigma}};
}

void read_initializer(const json& j, InitializerOptions& o, const std::string& w) {
  auto& [back_off_min, back_off_max, jitter_degrees, joint_sigma] = o;
  read(j, "back_off_min", back_off_min, w);
  read(j, "back_off_max", back_off_max, w);
  read(j, "jitter_degrees", jitter_degrees, w);
  read(j, "joint_sigma", joint_sigma, w);
}

json explorer_json(const ExplorerOptions& o) {
  const auto& [steps, step_size, step_decay, step_decay_interval, temperature, temperature_decay,
               temperature_decay_interval, switch_probability, noise] = o;
  return {{"steps", steps},
          {"step_size", step_size},
          {"step_decay", step_decay},
          {"step_decay_interval", step_decay_interval},
          {"temperature", temperature},
          {"temperature_decay", temperature_decay},
          {"temperature_decay_interval", temperature_decay_interval},
          {"switch_probability", switch_probability},
          {"noise", noise}};
}

void read_explorer(const json& j, ExplorerOptions& o, const std::string& w) {
  auto& [steps, step_size, step_decay, step_decay_interval, temperature, temperature_decay,
         temperature_decay_interval, switch_probability, noise] = o;
  read(j, "steps", steps, w);
  read(j, "step_size", step_size, w);
  read(j, "step_decay", step_decay, w);
  read(j, "step_decay_interval", step_decay_interval, w);
  read(j, "temperature", temperature, w);
  read(j, "temperature_decay", temperature_decay, w);
  read(j, "temperature_decay_interval", temperature_decay_interval, w);
  read(j, "switch_probability", switch_probability, w);
  read(j, "noise", noise, w);
}

json closing_poses_json(const ClosingPoseOptions& o) {
  const auto& [pregrasp_distance, squeeze_distance, iterations, damping, squeeze_force, squeeze_stiffness] =
      o;
  return {{"pregrasp_distance", pregrasp_distance},
          {"squeeze_distance", squeeze_distance},
          {"iterations", iterations},
          {"damping", damping},
          {"squeeze_force", squeeze_force},
          {"squeeze_stiffness", squeeze_stiffness}};
}

void read_closing_poses(const json& j, ClosingPoseOptions& o, const std::string& w) {
  auto& [pregrasp_distance, squeeze_distance, iterations, damping, squeeze_force, squeeze_stiffness] = o;
  read(j, "pregrasp_distance", pregrasp_distance, w);
  read(j, "squeeze_distance", squeeze_distance, w);
  read(j, "iterations", iterations, w);
  read(j, "damping", damping, w);
  read(j, "squeeze_force", squeeze_force, w);
  read(j, "squeeze_stiffness", squeeze_stiffness, w);
}

json retry_json(const RetryOptions& o) {
  const auto& [max_attempts, max_self_penetration, max_piece_penetration, max_wrench_resistance,
               max_pregrasp_distance, simulator_depths, max_closing_displacement, max_closing_rotation] = o;
  return {{"max_attempts", max_attempts},
          {"max_self_penetration", max_self_penetration},
          {"max_piece_penetration", max_piece_penetration},
          {"max_wrench_resistance", max_wrench_resistance},
          {"max_pregrasp_distance", max_pregrasp_distance},
          {"simulator_depths", simulator_depths},
          {"max_closing_displacement", max_closing_displacement},
          {"max_closing_rotation", max_closing_rotation}};
}

void read_retry(const json& j, RetryOptions& o, const std::string& w) {
  auto& [max_attempts, max_self_penetration, max_piece_penetration, max_wrench_resistance,
         max_pregrasp_distance, simulator_depths, max_closing_displacement, max_closing_rotation] = o;
  read(j, "max_attempts", max_attempts, w);
  read(j, "max_self_penetration", max_self_penetration, w);
  read(j, "max_piece_penetration", max_piece_penetration, w);
  read(j, "max_wrench_resistance", max_wrench_resistance, w);
  read(j, "max_pregrasp_distance", max_pregrasp_distance, w);
  read(j, "simulator_depths", simulator_depths, w);
  read(j, "max_closing_displacement", max_closing_displacement, w);
  read(j, "max_closing_rotation", max_closing_rotation, w);
}

json ipopt_json(const IpoptOptions& o) {
  const auto& [max_iterations, tolerance, stagnation_tolerance, stagnation_iterations, initial_barrier,
               max_seconds, hessian, gauss_newton_damping, linear_solver, print_level, derivative_test,
               string_options, numeric_options, integer_options] = o;
  return {{"max_iterations", max_iterations},
          {"tolerance", tolerance},
          {"stagnation_tolerance", stagnation_tolerance},
          {"stagnation_iterations", stagnation_iterations},
          {"initial_barrier", initial_barrier},
          {"max_seconds", max_seconds},
          {"hessian", enum_name(hessian, kHessianNames)},
          {"gauss_newton_damping", gauss_newton_damping},
          {"linear_solver", enum_name(linear_solver, kLinearSolverNames)},
          {"print_level", print_level},
          {"derivative_test", derivative_test},
          {"string_options", string_options},
          {"numeric_options", numeric_options},
          {"integer_options", integer_options}};
}

void read_ipopt(const json& j, IpoptOptions& o, const std::string& w) {
  auto& [max_iterations, tolerance, stagnation_tolerance, stagnation_iterations, initial_barrier, max_seconds,
         hessian, gauss_newton_damping, linear_solver, print_level, derivative_test, string_options,
         numeric_options, integer_options] = o;
  read(j, "max_iterations", max_iterations, w);
  read(j, "tolerance", tolerance, w);
  read(j, "stagnation_tolerance", stagnation_tolerance, w);
  read(j, "stagnation_iterations", stagnation_iterations, w);
  read(j, "initial_barrier", initial_barrier, w);
  read(j, "max_seconds", max_seconds, w);
  std::string hessian_name;
  read(j, "hessian", hessian_name, w);
  hessian = enum_value(hessian_name, kHessianNames, w + ".hessian");
  read(j, "gauss_newton_damping", gauss_newton_damping, w);
  std::string linear_solver_name;
  read(j, "linear_solver", linear_solver_name, w);
  linear_solver = enum_value(linear_solver_name, kLinearSolverNames, w + ".linear_solver");
  read(j, "print_level", print_level, w);
  read(j, "derivative_test", derivative_test, w);
  read(j, "string_options", string_options, w);
  read(j, "numeric_options", numeric_options, w);
  read(j, "integer_options", integer_options, w);
}

json nlopt_json(const NloptOptions& o) {
  const auto& [algorithm, max_evaluations, relative_x_tolerance, relative_f_tolerance, max_seconds] = o;
  return {{"algorithm", algorithm},
          {"max_evaluations", max_evaluations},
          {"relative_x_tolerance", relative_x_tolerance},
          {"relative_f_tolerance", relative_f_tolerance},
          {"max_seconds", max_seconds}};
}

void read_nlopt(const json& j, NloptOptions& o, const std::string& w) {
  auto& [algorithm, max_evaluations, relative_x_tolerance, relative_f_tolerance, max_seconds] = o;
  read(j, "algorithm", algorithm, w);
  read(j, "max_evaluations", max_evaluations, w);
  read(j, "relative_x_tolerance", relative_x_tolerance, w);
  read(j, "relative_f_tolerance", relative_f_tolerance, w);
  read(j, "max_seconds", max_seconds, w);
}

json palm_json(const std::optional<PalmConstraint>& palm) {
  if (!palm) return nullptr;
  const auto& [direction_W, cone_degrees] = *palm;
  return {{"direction", vector_json(direction_W)}, {"cone_degrees", cone_degrees}};
}

json table_json(const std::optional<TableConstraint>& table) {
  if (!table) return nullptr;
  const auto& [normal_W, offset] = *table;
  return {{"normal", vector_json(normal_W)}, {"offset", offset}};
}

const json& member(const json& j, const char* key, const std::string& where) {
  require_input(j.is_object() && j.contains(key), "synthesis options: no field '" + where + "." + key + "'");
  return j.at(key);
}

}  // namespace

std::string synthesis_options_json(const SynthesisOptions& options) {
  const auto& [num_grasps, seed, first_index, solver, weights, candidates_per_finger,
               contact_links_per_finger, contact_file, initializer, explorer, ipopt, nlopt, palm, table,
               link_penetration, closing_poses, retry, initial_q_full, threads] = options;
  (void)num_grasps, (void)seed, (void)first_index, (void)threads;  // per run, chunk or process: not here
  json starts = json::array();
  for (const Eigen::VectorXd& q : initial_q_full)
    starts.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  const json j = {{"solver", enum_name(solver, kSolverNames)},
                  {"weights", weights_json(weights)},
                  {"candidates_per_finger", candidates_per_finger},
                  {"contact_links_per_finger", contact_links_per_finger},
                  {"contact_file", contact_file.string()},
                  {"initializer", initializer_json(initializer)},
                  {"explorer", explorer_json(explorer)},
                  {"ipopt", ipopt_json(ipopt)},
                  {"nlopt", nlopt_json(nlopt)},
                  {"palm", palm_json(palm)},
                  {"table", table_json(table)},
                  {"link_penetration", link_penetration},
                  {"closing_poses", closing_poses_json(closing_poses)},
                  {"retry", retry_json(retry)},
                  {"initial_q_full", starts}};
  return j.dump();
}

SynthesisOptions synthesis_options_from_json(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& error) {
    throw InputError(std::string("synthesis options: not JSON: ") + error.what());
  }
  SynthesisOptions options;
  auto& [num_grasps, seed, first_index, solver, weights, candidates_per_finger, contact_links_per_finger,
         contact_file, initializer, explorer, ipopt, nlopt, palm, table, link_penetration, closing_poses,
         retry, initial_q_full, threads] = options;
  (void)num_grasps, (void)seed, (void)first_index, (void)threads;
  const std::string w = "synthesis";
  std::string solver_name;
  read(j, "solver", solver_name, w);
  solver = enum_value(solver_name, kSolverNames, w + ".solver");
  read_weights(member(j, "weights", w), weights, w + ".weights");
  read(j, "candidates_per_finger", candidates_per_finger, w);
  read(j, "contact_links_per_finger", contact_links_per_finger, w);
  std::string contact_path;
  read(j, "contact_file", contact_path, w);
  contact_file = contact_path;
  read_initializer(member(j, "initializer", w), initializer, w + ".initializer");
  read_explorer(member(j, "explorer", w), explorer, w + ".explorer");
  read_ipopt(member(j, "ipopt", w), ipopt, w + ".ipopt");
  read_nlopt(member(j, "nlopt", w), nlopt, w + ".nlopt");
  if (const json& p = member(j, "palm", w); !p.is_null()) {
    palm = PalmConstraint{read_vector(p, "direction", w + ".palm"), 0.0};
    read(p, "cone_degrees", palm->cone_degrees, w + ".palm");
  }
  if (const json& t = member(j, "table", w); !t.is_null()) {
    table = TableConstraint{read_vector(t, "normal", w + ".table"), 0.0};
    read(t, "offset", table->offset, w + ".table");
  }
  read(j, "link_penetration", link_penetration, w);
  read_closing_poses(member(j, "closing_poses", w), closing_poses, w + ".closing_poses");
  read_retry(member(j, "retry", w), retry, w + ".retry");
  std::vector<std::vector<double>> starts;
  read(j, "initial_q_full", starts, w);
  for (const std::vector<double>& q : starts)
    initial_q_full.push_back(
        Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())));
  return options;
}

}  // namespace dexsynth
