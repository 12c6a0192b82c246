// dexsynth.validate: the MuJoCo success test (sim/validator.h) under a protocol, optionally writing the
// results file of `dexsynth validate`.

#include <chrono>

#include "common.h"
#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/results_file.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/sim_object.h"
#include "dexsynth/sim/validator.h"

#ifndef DEXSYNTH_VERSION
#define DEXSYNTH_VERSION ""
#endif

namespace dexsynth::python {
namespace {

struct ValidationResult {
  std::vector<GraspResult> results;
  Protocol protocol;
  double seconds = 0.0;
};

}  // namespace

void register_sim(py::module_& m) {
  py::class_<GraspResult>(m, "GraspResult", "The success test's verdict on one grasp.")
      .def_readonly("success", &GraspResult::success)
      .def_readonly("filter_success", &GraspResult::filter_success)
      .def_readonly("failure", &GraspResult::failure)
      .def_readonly("displacement", &GraspResult::displacement)
      .def_readonly("rotation", &GraspResult::rotation)
      .def_readonly("final_distance", &GraspResult::final_distance)
      .def_readonly("grasp_penetration", &GraspResult::grasp_penetration)
      .def_readonly("initial_penetration", &GraspResult::initial_penetration)
      .def_readonly("penetration_flagged", &GraspResult::penetration_flagged)
      .def_readonly("grasp_self_penetration", &GraspResult::grasp_self_penetration)
      .def_readonly("initial_self_penetration", &GraspResult::initial_self_penetration)
      .def_readonly("closing_displacement", &GraspResult::closing_displacement)
      .def_readonly("closing_rotation", &GraspResult::closing_rotation)
      .def_readonly("contacts_after_closing", &GraspResult::contacts_after_closing)
      .def_readonly("links_in_contact", &GraspResult::links_in_contact)
      .def_readonly("diverged", &GraspResult::diverged)
      .def_readonly("warnings", &GraspResult::warnings)
      .def_readonly("q_final", &GraspResult::q_final)
      .def_readonly("q_outer", &GraspResult::q_outer)
      .def_readonly("q_inner", &GraspResult::q_inner)
      .def("__repr__", [](const GraspResult& self) {
        return std::string("<GraspResult ") + (self.success ? "success" : "failed: " + self.failure) + ">";
      });

  py::class_<ValidationResult>(m, "ValidationResult", "What validate returns.")
      .def_readonly("results", &ValidationResult::results)
      .def_readonly("protocol", &ValidationResult::protocol)
      .def_readonly("seconds", &ValidationResult::seconds)
      .def_property_readonly("success",
                             [](const ValidationResult& self) {
                               py::array_t<bool> out(static_cast<py::ssize_t>(self.results.size()));
                               for (size_t i = 0; i < self.results.size(); ++i)
                                 out.mutable_at(i) = self.results[i].success;
                               return out;
                             })
      .def_property_readonly("filter_success",
                             [](const ValidationResult& self) {
                               py::array_t<bool> out(static_cast<py::ssize_t>(self.results.size()));
                               for (size_t i = 0; i < self.results.size(); ++i)
                                 out.mutable_at(i) = self.results[i].filter_success;
                               return out;
                             })
      .def_property_readonly("failure",
                             [](const ValidationResult& self) {
                               std::vector<std::string> out;
                               for (const GraspResult& r : self.results) out.push_back(r.failure);
                               return out;
                             })
      .def_property_readonly("success_rate",
                             [](const ValidationResult& self) {
                               int count = 0;
                               for (const GraspResult& r : self.results) count += r.success;
                               return self.results.empty() ? 0.0 : double(count) / self.results.size();
                             })
      .def("__len__", [](const ValidationResult& self) { return self.results.size(); });

  m.def(
      "validate",
      [](const HandModel& hand, const PyObject& object, py::object q, py::object protocol, int threads,
         const std::string& out, py::object options, py::object q_pregrasp, py::object q_squeeze,
         py::kwargs kwargs) {
        ValidationResult result;
        result.protocol = py::isinstance<py::str>(protocol) ? Protocol::preset(protocol.cast<std::string>())
                                                            : protocol.cast<Protocol>();
        result.protocol.validate();
        const ValidateOptions parsed = options_from<ValidateOptions>(options, kwargs, "validate");
        bool single = false;
        const Eigen::MatrixXd Q = full_configurations(hand, q, "q", &single);
        require_input(q_pregrasp.is_none() == q_squeeze.is_none(),
                      "validate: q_pregrasp and q_squeeze come together (each grasp's closing poses)");
        Eigen::MatrixXd Q_pregrasp, Q_squeeze;
        if (!q_pregrasp.is_none()) {
          Q_pregrasp = full_configurations(hand, q_pregrasp, "q_pregrasp", nullptr);
          Q_squeeze = full_configurations(hand, q_squeeze, "q_squeeze", nullptr);
        }
        {
          py::gil_scoped_release release;
          const SimObject sim_object = load_sim_object(object.source);
          const SimScene scene = SimScene::build(hand, sim_object, result.protocol);
          const auto begin = std::chrono::steady_clock::now();
          result.results = validate_batch(scene, Q, parsed, threads, Q_pregrasp, Q_squeeze);
          result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
          if (!out.empty()) {
            GraspSet grasps;
            grasps.q = Q;
            grasps.q_pregrasp = Q_pregrasp;
            grasps.q_squeeze = Q_squeeze;
            grasps.joint_names = hand.full_joint_names();
            grasps.hand = hand.name();
            grasps.object = object.target.model->name();
            write_validation_results(out, grasps, result.results, scene, DEXSYNTH_VERSION);
          }
        }
        return result;
      },
      py::arg("hand"), py::arg("object"), py::arg("q"), py::arg("protocol") = "paper", py::arg("threads") = 0,
      py::arg("out") = "", py::arg("options") = py::none(), py::arg("q_pregrasp") = py::none(),
      py::arg("q_squeeze") = py::none(),
      "The MuJoCo success test of every row of q ((n, num_full) or (num_full,)) under `protocol` ('paper', "
      "'strict' or a Protocol), on `threads` threads (0: all; results do not depend on it). The object's "
      "convex pieces come from object.source as `dexsynth validate --object` loads them. out: also write the "
      "results file of `dexsynth validate`. q_pregrasp, q_squeeze: each grasp's own closing poses (shaped as "
      "q; "
      "SynthesizedGrasp.q_pregrasp), which protocols with grasp_closing_poses (strict) close along. Keyword "
      "arguments are ValidateOptions fields. A grasp that "
      "falls or diverges is a result, never an exception. Releases the GIL.");
}

}  // namespace dexsynth::python
