// dexsynth.synthesize and its result types.

#include "dexsynth/solver/synthesis.h"
#include <algorithm>
#include <limits>

#include "common.h"

namespace dexsynth::python {
namespace {

/// n x num_full of the grasps' q_full.
template <typename Grasps, typename Get>
Eigen::MatrixXd stack_q(const Grasps& grasps, Get get, int cols) {
  Eigen::MatrixXd q(static_cast<Eigen::Index>(grasps.size()), cols);
  for (size_t i = 0; i < grasps.size(); ++i) q.row(static_cast<Eigen::Index>(i)) = get(grasps[i]).transpose();
  return q;
}

// A closing pose of every grasp as rows; NaN for a grasp without one; None when none has one.
py::object stack_closing_pose(const std::vector<SynthesizedGrasp>& grasps,
                              Eigen::VectorXd SynthesizedGrasp::*pose) {
  Eigen::Index cols = 0;
  for (const SynthesizedGrasp& grasp : grasps) cols = std::max(cols, (grasp.*pose).size());
  if (cols == 0) return py::none();
  Eigen::MatrixXd rows = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(grasps.size()), cols,
                                                   std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < grasps.size(); ++i)
    if ((grasps[i].*pose).size() == cols)
      rows.row(static_cast<Eigen::Index>(i)) = (grasps[i].*pose).transpose();
  return py::cast(rows);
}

}  // namespace

void register_synthesis(py::module_& m) {
  py::class_<SolveSummary>(m, "SolveSummary", "What a solver reports.")
      .def_readonly("solver", &SolveSummary::solver)
      .def_readonly("status", &SolveSummary::status)
      .def_readonly("converged", &SolveSummary::converged)
      .def_readonly("iterations", &SolveSummary::iterations)
      .def_readonly("evaluations", &SolveSummary::evaluations)
      .def_readonly("seconds", &SolveSummary::seconds)
      .def_readonly("cpu_seconds", &SolveSummary::cpu_seconds)
      .def_readonly("initial_energy", &SolveSummary::initial_energy)
      .def_readonly("final_energy", &SolveSummary::final_energy)
      .def_readonly("final_terms", &SolveSummary::final_terms)
      .def_readonly("q", &SolveSummary::q, "The solution (independent coordinates).");

  py::class_<SynthesizedGrasp>(m, "SynthesizedGrasp", "One grasp of synthesize or refine.")
      .def_readonly("seed", &SynthesizedGrasp::seed)
      .def_readonly("attempt", &SynthesizedGrasp::attempt,
                    "The attempt kept (0 the first; attempt a > 0 drew from split_seed(seed, a)).")
      .def_readonly("attempts", &SynthesizedGrasp::attempts, "Attempts made (SynthesisOptions.retry).")
      .def_readonly("q_full", &SynthesizedGrasp::q_full)
      .def_readonly("energy", &SynthesizedGrasp::energy, "Weighted total at the grasp.")
      .def_readonly("terms", &SynthesizedGrasp::terms, "Weighted energy per term (term_names order).")
      .def_readonly("contacts", &SynthesizedGrasp::contacts, "Candidate index per finger.")
      .def_readonly("explore_energy", &SynthesizedGrasp::explore_energy)
      .def_readonly("max_contact_distance", &SynthesizedGrasp::max_contact_distance)
      .def_readonly("max_penetration", &SynthesizedGrasp::max_penetration)
      .def_readonly(
          "q_pregrasp", &SynthesizedGrasp::q_pregrasp,
          "Pre-grasp: every contact closing_poses.pregrasp_distance off the surface (empty when 0).")
      .def_readonly("q_squeeze", &SynthesizedGrasp::q_squeeze,
                    "Squeeze: every contact closing_poses.squeeze_distance inside (empty when 0).")
      .def_readonly("summary", &SynthesizedGrasp::summary);

  py::class_<SynthesisResult>(m, "SynthesisResult", "What synthesize returns.")
      .def_readonly("grasps", &SynthesisResult::grasps)
      .def_readonly("term_names", &SynthesisResult::term_names)
      .def_readonly("seconds", &SynthesisResult::seconds)
      .def_property_readonly(
          "q",
          [](const SynthesisResult& self) {
            const int cols = self.grasps.empty() ? 0 : static_cast<int>(self.grasps[0].q_full.size());
            return stack_q(
                self.grasps, [](const SynthesizedGrasp& g) { return g.q_full; }, cols);
          },
          "(n, num_full) grasps.")
      .def_property_readonly(
          "q_pregrasp",
          [](const SynthesisResult& self) {
            return stack_closing_pose(self.grasps, &SynthesizedGrasp::q_pregrasp);
          },
          "(n, num_full) pre-grasps (NaN rows for grasps without one), or None when no grasp has one.")
      .def_property_readonly(
          "q_squeeze",
          [](const SynthesisResult& self) {
            return stack_closing_pose(self.grasps, &SynthesizedGrasp::q_squeeze);
          },
          "(n, num_full) squeezes, as q_pregrasp.")
      .def_property_readonly(
          "energy",
          [](const SynthesisResult& self) {
            Eigen::VectorXd e(self.grasps.size());
            for (size_t i = 0; i < self.grasps.size(); ++i) e[i] = self.grasps[i].energy;
            return e;
          },
          "(n,) weighted totals.")
      .def("__len__", [](const SynthesisResult& self) { return self.grasps.size(); });

  m.def(
      "synthesize",
      [](const HandModel& hand, const PyObject& object, py::object options, py::kwargs kwargs) {
        const SynthesisOptions parsed = options_from<SynthesisOptions>(options, kwargs, "synthesize");
        py::gil_scoped_release release;
        SynthesisObject view = object.target.view();
        const auto check = retry_check(hand, *object.target.model, parsed);
        view.simulated_depths = depths_function(check);
        view.simulated_closing = parsed.retry.checks_closing() ? closing_function(check) : nullptr;
        return synthesize(hand, view, parsed);
      },
      py::arg("hand"), py::arg("object"), py::arg("options") = py::none(),
      "Synthesises options.num_grasps grasps (initialiser, annealed exploration, polish). Keyword "
      "arguments are SynthesisOptions fields (num_grasps, seed, solver, weights, explorer, ipopt, nlopt, "
      "palm, table, link_penetration, retry, initial_q_full, threads, ...), applied over `options`; the "
      "retries check MuJoCo's own depths of the hand and its closing as `dexsynth generate` does "
      "(retry.simulator_depths, max_closing_displacement, max_closing_rotation). "
      "Raises ValueError for bad options. Releases the GIL.");
}

}  // namespace dexsynth::python
