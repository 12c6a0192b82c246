// The option structs as Python classes: every field readwrite under its C++ name, keyword construction
// (Options(field=value, ...)) starting from the default-constructed C++ struct, so defaults are never
// retyped here. Nested structs accept a dict of their fields.

#include "common.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/validator.h"
#include "dexsynth/solver/options_json.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::python {
namespace {

/// A bound option struct: keyword constructor, copy, repr listing every field, equality by fields.
template <typename T>
py::class_<T> options_class(py::module_& m, const char* name, const char* doc) {
  py::class_<T> cls(m, name, doc);
  cls.def(py::init([name](py::kwargs kwargs) {
            T value{};
            py::object view = py::cast(&value, py::return_value_policy::reference);
            apply_kwargs(view, kwargs, name);
            return value;
          }),
          (std::string("A default-constructed C++ ") + name + " with the given fields set.").c_str());
  cls.def("__copy__", [](const T& self) { return T(self); });
  cls.def(
      "__deepcopy__", [](const T& self, py::dict) { return T(self); }, py::arg("memo"));
  cls.attr("__dexsynth_options__") = true;
  cls.def("__repr__", [name](py::object self) {
    std::string text = std::string(name) + "(";
    bool first = true;
    for (const py::handle& field : py::list(self.attr("__dexsynth_fields__"))) {
      const std::string field_name = py::str(field);
      text += (first ? "" : ", ") + field_name + "=" +
              py::repr(self.attr(field_name.c_str())).cast<std::string>();
      first = false;
    }
    return text + ")";
  });
  cls.def(
      "to_dict",
      [](py::object self) {
        py::dict out;
        for (const py::handle& field : py::list(self.attr("__dexsynth_fields__"))) {
          py::object value = self.attr(field);
          if (!value.is_none() && py::hasattr(py::type::handle_of(value), "__dexsynth_options__"))
            value = value.attr("to_dict")();
          out[field] = value;
        }
        return out;
      },
      "The fields as a dict (nested option structs as dicts).");
  return cls;
}

/// def_readwrite that also records the field's name (for repr, to_dict and the stubs).
template <typename T, typename Class, typename Member>
void field(py::class_<T>& cls, const char* name, Member Class::*member, const char* doc = "") {
  cls.def_readwrite(name, member, doc);
  py::list fields =
      py::hasattr(cls, "__dexsynth_fields__") ? py::list(cls.attr("__dexsynth_fields__")) : py::list();
  fields.append(name);
  cls.attr("__dexsynth_fields__") = fields;
}

/// Lets an enum be given by its member name ("ipopt" for RefinementSolver.ipopt), in keyword arguments too.
template <typename E>
void named_enum(py::enum_<E>& cls) {
  cls.def(py::init([](const std::string& text) {
            const py::dict members = py::type::of<E>().attr("__members__");
            if (!members.contains(text)) {
              std::string known;
              for (const auto& [key, value] : members)
                known += (known.empty() ? "" : ", ") + py::str(key).cast<std::string>();
              throw InputError("'" + text + "' is not one of " + known);
            }
            return members[py::str(text)].cast<E>();
          }),
          py::arg("name"));
  py::implicitly_convertible<py::str, E>();
}

}  // namespace

void register_options(py::module_& m) {
  // Enumerations.
  auto enum_RefinementSolver =
      py::enum_<RefinementSolver>(m, "RefinementSolver", "The solver of the polish after exploration.")
          .value("ipopt", RefinementSolver::kIpopt)
          .value("nlopt", RefinementSolver::kNlopt)
          .value("explore_only", RefinementSolver::kExploreOnly);
  auto enum_HessianApproximation = py::enum_<HessianApproximation>(m, "HessianApproximation")
                                       .value("gauss_newton", HessianApproximation::kGaussNewton)
                                       .value("limited_memory", HessianApproximation::kLimitedMemory);
  auto enum_IpoptLinearSolver = py::enum_<IpoptLinearSolver>(m, "IpoptLinearSolver")
                                    .value("dense_ldl", IpoptLinearSolver::kDenseLdl)
                                    .value("mumps", IpoptLinearSolver::kMumps);
  auto enum_Multilateration = py::enum_<dro::Multilateration>(m, "Multilateration")
                                  .value("closed_form", dro::Multilateration::kClosedForm)
                                  .value("robust", dro::Multilateration::kRobust);
  auto enum_IkSolver = py::enum_<dro::IkSolver>(m, "IkSolver")
                           .value("gauss_newton", dro::IkSolver::kGaussNewton)
                           .value("nlopt", dro::IkSolver::kNlopt)
                           .value("ipopt", dro::IkSolver::kIpopt);
  auto enum_IkTargets = py::enum_<dro::IkTargets>(m, "IkTargets")
                            .value("origins_and_tips", dro::IkTargets::kOriginsAndTips)
                            .value("points", dro::IkTargets::kPoints);
  auto enum_BaseHold = py::enum_<BaseHold>(m, "BaseHold")
                           .value("position_control", BaseHold::kPositionControl)
                           .value("weld", BaseHold::kWeld);
  auto enum_ForceSchedule = py::enum_<ForceSchedule>(m, "ForceSchedule")
                                .value("sequential", ForceSchedule::kSequential)
                                .value("fresh_reset", ForceSchedule::kFreshReset);

  named_enum(enum_RefinementSolver);
  named_enum(enum_HessianApproximation);
  named_enum(enum_IpoptLinearSolver);
  named_enum(enum_Multilateration);
  named_enum(enum_IkSolver);
  named_enum(enum_IkTargets);
  named_enum(enum_BaseHold);
  named_enum(enum_ForceSchedule);

  // kinematics
  auto hand_options = options_class<HandModelOptions>(m, "HandModelOptions", "How a HandModel is built.");
  field(hand_options, "samples_per_link", &HandModelOptions::samples_per_link);
  field(hand_options, "point_cloud_size", &HandModelOptions::point_cloud_size);
  field(hand_options, "seed", &HandModelOptions::seed);
  field(hand_options, "virtual_translation_limit", &HandModelOptions::virtual_translation_limit);
  field(hand_options, "virtual_rotation_limit", &HandModelOptions::virtual_rotation_limit);
  field(hand_options, "package_paths", &HandModelOptions::package_paths);

  // energies
  auto weights = options_class<EnergyWeights>(m, "EnergyWeights", "Weights of the energy terms.");
  field(weights, "force_closure", &EnergyWeights::force_closure);
  field(weights, "force_closure_rank", &EnergyWeights::force_closure_rank);
  field(weights, "wrench_resistance", &EnergyWeights::wrench_resistance);
  field(weights, "contact_distance", &EnergyWeights::contact_distance);
  field(weights, "hand_penetration", &EnergyWeights::hand_penetration);
  field(weights, "joint_limits", &EnergyWeights::joint_limits);
  field(weights, "palm_orientation", &EnergyWeights::palm_orientation);
  field(weights, "table", &EnergyWeights::table);
  field(weights, "self_penetration", &EnergyWeights::self_penetration);
  field(weights, "object_in_hand", &EnergyWeights::object_in_hand);

  // solver
  auto initializer = options_class<InitializerOptions>(m, "InitializerOptions", "The initialiser's options.");
  field(initializer, "back_off_min", &InitializerOptions::back_off_min);
  field(initializer, "back_off_max", &InitializerOptions::back_off_max);
  field(initializer, "jitter_degrees", &InitializerOptions::jitter_degrees);
  field(initializer, "joint_sigma", &InitializerOptions::joint_sigma);

  auto closing = options_class<ClosingPoseOptions>(
      m, "ClosingPoseOptions", "Each grasp's pre-grasp and squeeze (solver/closing_poses.h).");
  field(closing, "pregrasp_distance", &ClosingPoseOptions::pregrasp_distance);
  field(closing, "squeeze_distance", &ClosingPoseOptions::squeeze_distance);
  field(closing, "iterations", &ClosingPoseOptions::iterations);
  field(closing, "damping", &ClosingPoseOptions::damping);
  field(closing, "squeeze_force", &ClosingPoseOptions::squeeze_force);
  field(closing, "squeeze_stiffness", &ClosingPoseOptions::squeeze_stiffness);
  auto retry = options_class<RetryOptions>(
      m, "RetryOptions",
      "Grasps with crossed fingers or sunk into the simulator's pieces are made again (solver/synthesis.h).");
  field(retry, "max_attempts", &RetryOptions::max_attempts);
  field(retry, "max_self_penetration", &RetryOptions::max_self_penetration);
  field(retry, "max_piece_penetration", &RetryOptions::max_piece_penetration);
  field(retry, "max_wrench_resistance", &RetryOptions::max_wrench_resistance);
  field(retry, "max_pregrasp_distance", &RetryOptions::max_pregrasp_distance);
  field(retry, "simulator_depths", &RetryOptions::simulator_depths);
  field(retry, "max_closing_displacement", &RetryOptions::max_closing_displacement);
  field(retry, "max_closing_rotation", &RetryOptions::max_closing_rotation);
  auto explorer = options_class<ExplorerOptions>(m, "ExplorerOptions", "The annealing explorer's options.");
  field(explorer, "steps", &ExplorerOptions::steps);
  field(explorer, "step_size", &ExplorerOptions::step_size);
  field(explorer, "step_decay", &ExplorerOptions::step_decay);
  field(explorer, "step_decay_interval", &ExplorerOptions::step_decay_interval);
  field(explorer, "temperature", &ExplorerOptions::temperature);
  field(explorer, "temperature_decay", &ExplorerOptions::temperature_decay);
  field(explorer, "temperature_decay_interval", &ExplorerOptions::temperature_decay_interval);
  field(explorer, "switch_probability", &ExplorerOptions::switch_probability);
  field(explorer, "noise", &ExplorerOptions::noise);

  auto ipopt = options_class<IpoptOptions>(m, "IpoptOptions", "The Ipopt polish's options.");
  field(ipopt, "max_iterations", &IpoptOptions::max_iterations);
  field(ipopt, "tolerance", &IpoptOptions::tolerance);
  field(ipopt, "stagnation_tolerance", &IpoptOptions::stagnation_tolerance);
  field(ipopt, "stagnation_iterations", &IpoptOptions::stagnation_iterations);
  field(ipopt, "initial_barrier", &IpoptOptions::initial_barrier);
  field(ipopt, "max_seconds", &IpoptOptions::max_seconds);
  field(ipopt, "hessian", &IpoptOptions::hessian);
  field(ipopt, "gauss_newton_damping", &IpoptOptions::gauss_newton_damping);
  field(ipopt, "linear_solver", &IpoptOptions::linear_solver);
  field(ipopt, "print_level", &IpoptOptions::print_level);
  field(ipopt, "derivative_test", &IpoptOptions::derivative_test);
  field(ipopt, "string_options", &IpoptOptions::string_options);
  field(ipopt, "numeric_options", &IpoptOptions::numeric_options);
  field(ipopt, "integer_options", &IpoptOptions::integer_options);

  auto nlopt = options_class<NloptOptions>(m, "NloptOptions", "The NLopt polish's options.");
  field(nlopt, "algorithm", &NloptOptions::algorithm);
  field(nlopt, "max_evaluations", &NloptOptions::max_evaluations);
  field(nlopt, "relative_x_tolerance", &NloptOptions::relative_x_tolerance);
  field(nlopt, "relative_f_tolerance", &NloptOptions::relative_f_tolerance);
  field(nlopt, "max_seconds", &NloptOptions::max_seconds);

  auto palm = options_class<PalmConstraint>(m, "PalmConstraint", "Keep the palm facing direction_W.");
  field(palm, "direction_W", &PalmConstraint::direction_W);
  field(palm, "cone_degrees", &PalmConstraint::cone_degrees);
  auto table = options_class<TableConstraint>(m, "TableConstraint", "No part of the hand below the plane.");
  field(table, "normal_W", &TableConstraint::normal_W);
  field(table, "offset", &TableConstraint::offset);

  auto synthesis = options_class<SynthesisOptions>(
      m, "SynthesisOptions",
      "Options of synthesize (and the energy and solver of refine). palm and table are optional (None: "
      "off); as they are held by value, assign a whole PalmConstraint / TableConstraint (or a dict) rather "
      "than editing options.palm in place.");
  field(synthesis, "num_grasps", &SynthesisOptions::num_grasps);
  field(synthesis, "seed", &SynthesisOptions::seed);
  field(synthesis, "first_index", &SynthesisOptions::first_index);
  field(synthesis, "solver", &SynthesisOptions::solver);
  field(synthesis, "weights", &SynthesisOptions::weights);
  field(synthesis, "candidates_per_finger", &SynthesisOptions::candidates_per_finger);
  field(synthesis, "contact_links_per_finger", &SynthesisOptions::contact_links_per_finger);
  // A path property by hand: an empty C++ path (automatic candidates) is None in Python, since pathlib turns
  // an empty path into '.', which would read back as a file name.
  synthesis.def_property(
      "contact_file",
      [](const SynthesisOptions& self) -> py::object {
        if (self.contact_file.empty()) return py::none();
        return py::str(self.contact_file.string());
      },
      [](SynthesisOptions& self, py::object value) {
        self.contact_file = value.is_none() ? std::filesystem::path()
                                            : std::filesystem::path(py::str(value).cast<std::string>());
      },
      "Per-hand contact candidates file (ContactCandidates::from_file); None: automatic ones.");
  synthesis.attr("__dexsynth_fields__") = [&] {
    py::list fields(synthesis.attr("__dexsynth_fields__"));
    fields.append("contact_file");
    return fields;
  }();
  field(synthesis, "initializer", &SynthesisOptions::initializer);
  field(synthesis, "explorer", &SynthesisOptions::explorer);
  field(synthesis, "ipopt", &SynthesisOptions::ipopt);
  field(synthesis, "nlopt", &SynthesisOptions::nlopt);
  field(synthesis, "palm", &SynthesisOptions::palm);
  field(synthesis, "table", &SynthesisOptions::table);
  field(synthesis, "link_penetration", &SynthesisOptions::link_penetration);
  field(synthesis, "closing_poses", &SynthesisOptions::closing_poses);
  field(synthesis, "retry", &SynthesisOptions::retry);
  field(synthesis, "initial_q_full", &SynthesisOptions::initial_q_full);
  field(synthesis, "threads", &SynthesisOptions::threads);
  synthesis.def(
      "to_json", [](const SynthesisOptions& self) { return synthesis_options_json(self); },
      "The JSON that grasp files record (synthesis_options_json).");
  synthesis.def_static("from_json", &synthesis_options_from_json, py::arg("text"),
                       "The inverse of to_json (num_grasps, seed, first_index, threads at their defaults).");

  // dro
  auto multilateration = options_class<dro::MultilaterationOptions>(m, "MultilaterationOptions",
                                                                    "Robot points from matrix rows.");
  field(multilateration, "method", &dro::MultilaterationOptions::method);
  field(multilateration, "nearest", &dro::MultilaterationOptions::nearest);
  field(multilateration, "weight_length", &dro::MultilaterationOptions::weight_length);
  field(multilateration, "huber", &dro::MultilaterationOptions::huber);
  field(multilateration, "iterations", &dro::MultilaterationOptions::iterations);
  field(multilateration, "tolerance", &dro::MultilaterationOptions::tolerance);

  auto recovery = options_class<dro::RecoveryOptions>(m, "RecoveryOptions", "Pose recovery (Kabsch + IK).");
  field(recovery, "robust_fit", &dro::RecoveryOptions::robust_fit);
  field(recovery, "solver", &dro::RecoveryOptions::solver);
  field(recovery, "targets", &dro::RecoveryOptions::targets);
  field(recovery, "max_iterations", &dro::RecoveryOptions::max_iterations);
  field(recovery, "max_step", &dro::RecoveryOptions::max_step);
  field(recovery, "damping", &dro::RecoveryOptions::damping);
  field(recovery, "tolerance", &dro::RecoveryOptions::tolerance);
  field(recovery, "undetermined_link_points", &dro::RecoveryOptions::undetermined_link_points);

  auto refine = options_class<dro::RefineOptions>(m, "RefineOptions", "Options of refine (dro/refine.h).");
  field(refine, "multilateration", &dro::RefineOptions::multilateration);
  field(refine, "recovery", &dro::RefineOptions::recovery);
  field(refine, "synthesis", &dro::RefineOptions::synthesis);
  field(refine, "target_weight", &dro::RefineOptions::target_weight);
  field(refine, "contact_passes", &dro::RefineOptions::contact_passes);

  auto tabletop = options_class<dro::TabletopOptions>(m, "TabletopOptions", "The seed's tabletop mode.");
  field(tabletop, "orientations", &dro::TabletopOptions::orientations);
  field(tabletop, "top", &dro::TabletopOptions::top);
  field(tabletop, "top_down_W", &dro::TabletopOptions::top_down_W);
  field(tabletop, "side_W", &dro::TabletopOptions::side_W);
  field(tabletop, "palm_cone_degrees", &dro::TabletopOptions::palm_cone_degrees);
  field(tabletop, "table_height", &dro::TabletopOptions::table_height);
  field(tabletop, "refine", &dro::TabletopOptions::refine);

  // sim
  auto controller = options_class<ControllerOptions>(m, "ControllerOptions", "The grasp controller's rule.");
  field(controller, "min_score", &ControllerOptions::min_score);
  field(controller, "max_tips_moved", &ControllerOptions::max_tips_moved);
  field(controller, "overrides", &ControllerOptions::overrides);
  auto validate = options_class<ValidateOptions>(m, "ValidateOptions", "Options of validate.");
  field(validate, "controller", &ValidateOptions::controller);
  field(validate, "run_all_directions", &ValidateOptions::run_all_directions);
  field(validate, "reuse_closing", &ValidateOptions::reuse_closing);

  auto protocol = options_class<Protocol>(
      m, "Protocol",
      "Every constant of a success test. Protocol() is the C++ default-constructed struct; use "
      "Protocol.paper() or Protocol.strict() (or Protocol.preset(name)) for the named tests.");
  field(protocol, "name", &Protocol::name);
  field(protocol, "timestep", &Protocol::timestep);
  field(protocol, "substeps", &Protocol::substeps);
  field(protocol, "gravity", &Protocol::gravity);
  field(protocol, "integrator", &Protocol::integrator);
  field(protocol, "cone", &Protocol::cone);
  field(protocol, "condim", &Protocol::condim);
  field(protocol, "friction", &Protocol::friction);
  field(protocol, "torsional_friction", &Protocol::torsional_friction);
  field(protocol, "rolling_friction", &Protocol::rolling_friction);
  field(protocol, "impratio", &Protocol::impratio);
  field(protocol, "noslip_iterations", &Protocol::noslip_iterations);
  field(protocol, "solver_iterations", &Protocol::solver_iterations);
  field(protocol, "tolerance", &Protocol::tolerance);
  field(protocol, "hand_solref", &Protocol::hand_solref);
  field(protocol, "hand_solimp", &Protocol::hand_solimp);
  field(protocol, "object_solref", &Protocol::object_solref);
  field(protocol, "object_solimp", &Protocol::object_solimp);
  field(protocol, "hand_self_collision", &Protocol::hand_self_collision);
  field(protocol, "finger_stiffness", &Protocol::finger_stiffness);
  field(protocol, "finger_damping", &Protocol::finger_damping);
  field(protocol, "armature", &Protocol::armature);
  field(protocol, "base_hold", &Protocol::base_hold);
  field(protocol, "base_stiffness", &Protocol::base_stiffness);
  field(protocol, "base_damping", &Protocol::base_damping);
  field(protocol, "rigid_wrist", &Protocol::rigid_wrist);
  field(protocol, "density", &Protocol::density);
  field(protocol, "object_mass", &Protocol::object_mass);
  field(protocol, "outer_fraction", &Protocol::outer_fraction);
  field(protocol, "inner_fraction", &Protocol::inner_fraction);
  field(protocol, "grasp_closing_poses", &Protocol::grasp_closing_poses);
  field(protocol, "schedule", &Protocol::schedule);
  field(protocol, "closing_time", &Protocol::closing_time);
  field(protocol, "pregrasp_to_grasp_time", &Protocol::pregrasp_to_grasp_time);
  field(protocol, "grasp_to_squeeze_time", &Protocol::grasp_to_squeeze_time);
  field(protocol, "interpolation_points", &Protocol::interpolation_points);
  field(protocol, "force_acceleration", &Protocol::force_acceleration);
  field(protocol, "force_time", &Protocol::force_time);
  field(protocol, "check_interval", &Protocol::check_interval);
  field(protocol, "directions", &Protocol::directions);
  field(protocol, "max_displacement", &Protocol::max_displacement);
  field(protocol, "max_rotation", &Protocol::max_rotation);
  field(protocol, "max_filter_distance", &Protocol::max_filter_distance);
  field(protocol, "displacement_from_start", &Protocol::displacement_from_start);
  field(protocol, "max_initial_penetration", &Protocol::max_initial_penetration);
  field(protocol, "flag_penetration", &Protocol::flag_penetration);
  field(protocol, "max_self_penetration", &Protocol::max_self_penetration);
  protocol.def_static("paper", &Protocol::paper, "The D(R,O) paper's test.")
      .def_static("strict", &Protocol::strict, "The BODex / Dexonomy style test.")
      .def_static("preset", &Protocol::preset, py::arg("name"), "paper or strict; ValueError otherwise.")
      .def_static("preset_names", &Protocol::preset_names)
      .def("to_json", &Protocol::to_json)
      .def("describe", &Protocol::describe)
      .def("validate", &Protocol::validate,
           "Raises ValueError naming the first constant that breaks its rule.");
}

}  // namespace dexsynth::python
