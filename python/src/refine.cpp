// dexsynth.refine (dro/refine.h): a batch of configurations, D(R,O) matrices or target robot points in,
// refined grasps out; tabletop mode; the matrix helpers.

#include "common.h"
#include "dexsynth/dro/refine.h"

namespace dexsynth::python {
namespace {

/// One (rows x cols) matrix per leading index of a 2-D or 3-D array (2-D: one). `name` in messages.
std::vector<Eigen::MatrixXd> stacked_matrices(const py::handle& object, const std::string& name,
                                              Eigen::Index rows, Eigen::Index cols, bool* was_single) {
  DoubleArray array = DoubleArray::ensure(object);
  if (!array) throw InputError(name + ": expected an array of numbers");
  const auto dim = [](Eigen::Index n, const char* letter) {
    return n >= 0 ? std::to_string(n) : std::string(letter);
  };
  const bool two_d = array.ndim() == 2;
  if (two_d) array = array.reshape({py::ssize_t(1), array.shape(0), array.shape(1)});
  else if (array.ndim() != 3)
    throw InputError(name + ": expected shape (n, " + dim(rows, "r") + ", " + dim(cols, "c") + ") or (" +
                     dim(rows, "r") + ", " + dim(cols, "c") + "), got " + shape_text(array));
  if (was_single) *was_single = two_d;
  if ((rows >= 0 && array.shape(1) != rows) || (cols >= 0 && array.shape(2) != cols))
    throw InputError(name + ": expected shape (n, " + dim(rows, "r") + ", " + dim(cols, "c") + "), got " +
                     shape_text(array));
  const Eigen::Index r = array.shape(1), c = array.shape(2);
  require_finite(array.data(), array.shape(0) * r, c, name);
  std::vector<Eigen::MatrixXd> out;
  for (py::ssize_t i = 0; i < array.shape(0); ++i)
    out.emplace_back(Eigen::Map<const RowMatrixXd>(array.data() + i * r * c, r, c));
  return out;
}

/// RefineOptions from `options` and keyword arguments: RefineOptions fields, and for convenience any
/// SynthesisOptions field (seed, weights, solver, threads, ...), which goes to options.synthesis.
dro::RefineOptions refine_options(const py::object& options, const py::dict& kwargs, const std::string& where) {
  dro::RefineOptions result = options.is_none() ? dro::RefineOptions{} : options.cast<dro::RefineOptions>();
  py::object view = py::cast(&result, py::return_value_policy::reference);
  py::dict own, synthesis;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (!py::hasattr(view, name.c_str()) && py::hasattr(view.attr("synthesis"), name.c_str()))
      synthesis[key] = value;
    else
      own[key] = value;
  }
  apply_kwargs(view, own, where);
  py::object synthesis_view = view.attr("synthesis");
  apply_kwargs(synthesis_view, synthesis, where);
  view.attr("synthesis") = synthesis_view;
  return result;
}

/// The inputs of refine from exactly one of q, matrices (+ object_points) or points.
std::vector<dro::RefineInput> refine_inputs(const HandModel& hand, const py::object& q, const py::object& matrices,
                                            const py::object& object_points, const py::object& points,
                                            const py::object& rows_object, bool* single) {
  const int given = !q.is_none() + !matrices.is_none() + !points.is_none();
  if (given != 1) throw InputError("refine: give exactly one of q, matrices or points (got " + std::to_string(given) + ")");
  std::vector<int> rows;
  if (!rows_object.is_none()) rows = rows_object.cast<std::vector<int>>();
  std::vector<dro::RefineInput> inputs;
  if (!q.is_none()) {
    const Eigen::MatrixXd Q = full_configurations(hand, q, "q", single);
    for (Eigen::Index i = 0; i < Q.rows(); ++i)
      inputs.push_back(dro::RefineInput::configuration(Q.row(i).transpose()));
    return inputs;
  }
  const Eigen::Index num_rows = rows.empty() ? hand.point_cloud().size() : static_cast<Eigen::Index>(rows.size());
  if (!matrices.is_none()) {
    if (object_points.is_none()) throw InputError("object_points: required with matrices");
    const std::vector<Eigen::MatrixXd> distances = stacked_matrices(matrices, "matrices", num_rows, -1, single);
    bool one_cloud = false;
    const std::vector<Eigen::MatrixXd> clouds =
        stacked_matrices(object_points, "object_points", distances[0].cols(), 3, &one_cloud);
    if (!one_cloud && clouds.size() != distances.size())
      throw InputError("object_points: " + std::to_string(clouds.size()) + " clouds for " +
                       std::to_string(distances.size()) + " matrices (give one, or one per matrix)");
    for (size_t i = 0; i < distances.size(); ++i)
      inputs.push_back(dro::RefineInput::matrix(distances[i], Points3(clouds[one_cloud ? 0 : i]), rows));
    return inputs;
  }
  for (const Eigen::MatrixXd& cloud : stacked_matrices(points, "points", num_rows, 3, single))
    inputs.push_back(dro::RefineInput::points(Points3(cloud), rows));
  return inputs;
}

Eigen::MatrixXd rows_of(const std::vector<dro::RefinedGrasp>& grasps, bool start) {
  const Eigen::Index cols = grasps.empty() ? 0 : grasps[0].grasp.q_full.size();
  Eigen::MatrixXd q(static_cast<Eigen::Index>(grasps.size()), cols);
  for (size_t i = 0; i < grasps.size(); ++i)
    q.row(static_cast<Eigen::Index>(i)) = (start ? grasps[i].start_q_full : grasps[i].grasp.q_full).transpose();
  return q;
}

}  // namespace

void register_refine(py::module_& m) {
  py::class_<dro::LinkFit>(m, "LinkFit", "One link's rigid fit.")
      .def_readonly("link", &dro::LinkFit::link)
      .def_readonly("num_points", &dro::LinkFit::num_points)
      .def_readonly("determined", &dro::LinkFit::determined)
      .def_property_readonly("X_WL", [](const dro::LinkFit& self) { return Eigen::Matrix4d(self.X_WL.matrix()); })
      .def_readonly("rms", &dro::LinkFit::rms);
  py::class_<dro::Recovery>(m, "Recovery", "Pose recovery from robot points.")
      .def_readonly("q_full", &dro::Recovery::q_full)
      .def_readonly("points_W", &dro::Recovery::points_W)
      .def_readonly("links", &dro::Recovery::links)
      .def_readonly("link_rms", &dro::Recovery::link_rms)
      .def_readonly("ik_rms", &dro::Recovery::ik_rms)
      .def_readonly("cloud_rms", &dro::Recovery::cloud_rms)
      .def_readonly("ik_iterations", &dro::Recovery::ik_iterations)
      .def_readonly("ik_status", &dro::Recovery::ik_status);
  py::class_<dro::RefinedGrasp>(m, "RefinedGrasp", "One refined grasp.")
      .def_readonly("grasp", &dro::RefinedGrasp::grasp)
      .def_readonly("start_q_full", &dro::RefinedGrasp::start_q_full)
      .def_readonly("recovery", &dro::RefinedGrasp::recovery)
      .def_readonly("start_energy", &dro::RefinedGrasp::start_energy)
      .def_readonly("ranking_energy", &dro::RefinedGrasp::ranking_energy)
      .def_property_readonly("q_full", [](const dro::RefinedGrasp& self) { return self.grasp.q_full; });
  py::class_<dro::RefineResult>(m, "RefineResult", "What refine returns for a batch.")
      .def_readonly("grasps", &dro::RefineResult::grasps)
      .def_readonly("term_names", &dro::RefineResult::term_names)
      .def_readonly("seconds", &dro::RefineResult::seconds)
      .def_property_readonly("q", [](const dro::RefineResult& self) { return rows_of(self.grasps, false); },
                             "(n, num_full) refined grasps.")
      .def_property_readonly("start_q", [](const dro::RefineResult& self) { return rows_of(self.grasps, true); },
                             "(n, num_full) where each refinement started.")
      .def_property_readonly("energy",
                             [](const dro::RefineResult& self) {
                               Eigen::VectorXd e(self.grasps.size());
                               for (size_t i = 0; i < self.grasps.size(); ++i) e[i] = self.grasps[i].grasp.energy;
                               return e;
                             })
      .def("as_synthesis_result", &dro::RefineResult::as_synthesis_result)
      .def("__len__", [](const dro::RefineResult& self) { return self.grasps.size(); });
  py::class_<dro::TabletopResult>(m, "TabletopResult")
      .def_readonly("palm_directions_W", &dro::TabletopResult::palm_directions_W)
      .def_readonly("candidates", &dro::TabletopResult::candidates)
      .def_readonly("top", &dro::TabletopResult::top);

  m.def(
      "refine",
      [](const HandModel& hand, const PyObject& object, py::object q, py::object matrices,
         py::object object_points, py::object points, py::object rows, py::object options, py::kwargs kwargs) {
        const dro::RefineOptions parsed = refine_options(options, kwargs, "refine");
        bool single = false;
        const std::vector<dro::RefineInput> inputs =
            refine_inputs(hand, q, matrices, object_points, points, rows, &single);
        py::gil_scoped_release release;
        return dro::refine_batch(hand, object.target.view(), inputs, parsed);
      },
      py::arg("hand"), py::arg("object"), py::kw_only(), py::arg("q") = py::none(),
      py::arg("matrices") = py::none(), py::arg("object_points") = py::none(), py::arg("points") = py::none(),
      py::arg("rows") = py::none(), py::arg("options") = py::none(),
      "Refines a batch (dro::refine_batch) from exactly one of: q ((n, num_full) or (num_full,) rough "
      "grasps), matrices ((n, N_R, N_O) or (N_R, N_O) D(R,O) matrices, with object_points (N_O, 3) or "
      "(n, N_O, 3)), points ((n, N_R, 3) or (N_R, 3) target robot points). rows: cloud index of each matrix / "
      "point row (None: all, in order). Keyword arguments are RefineOptions fields (multilateration, "
      "recovery, synthesis, target_weight, contact_passes) or SynthesisOptions fields (seed, weights, "
      "solver, threads, ...: they set options.synthesis). Returns a RefineResult; the same bits as the C++ "
      "call and `dexsynth refine`. Releases the GIL.");

  m.def(
      "tabletop",
      [](const HandModel& hand, const PyObject& object, py::object q, py::object matrices,
         py::object object_points, py::object points, py::object rows, py::object options, py::kwargs kwargs) {
        const dro::TabletopOptions parsed = options_from<dro::TabletopOptions>(options, kwargs, "tabletop");
        std::vector<dro::RefineInput> inputs;
        if (!q.is_none() || !matrices.is_none() || !points.is_none())
          inputs = refine_inputs(hand, q, matrices, object_points, points, rows, nullptr);
        py::gil_scoped_release release;
        return dro::tabletop(hand, object.target.view(), inputs, parsed);
      },
      py::arg("hand"), py::arg("object"), py::kw_only(), py::arg("q") = py::none(),
      py::arg("matrices") = py::none(), py::arg("object_points") = py::none(), py::arg("points") = py::none(),
      py::arg("rows") = py::none(), py::arg("options") = py::none(),
      "The seed's tabletop mode (dro::tabletop): no input (synthesised per orientation), one, or one per "
      "orientation. Keyword arguments are TabletopOptions fields.");

  m.def(
      "distance_matrix",
      [](py::object robot, py::object object_points) {
        const Points3 r = matrix_arg(robot, "robot_W", -1, 3).matrix();
        const Points3 o = matrix_arg(object_points, "object_W", -1, 3).matrix();
        return dro::distance_matrix(r, o);
      },
      py::arg("robot_W"), py::arg("object_W"), "D(i, j) = |robot_W[i] - object_W[j]|.");
  m.def(
      "exact_matrix",
      [](const HandModel& hand, py::object q, py::object object_points, std::vector<int> rows) {
        const Eigen::VectorXd q_full = full_configuration(hand, q, "q");
        const Points3 o = matrix_arg(object_points, "object_W", -1, 3).matrix();
        return dro::exact_matrix(hand, q_full, o, rows);
      },
      py::arg("hand"), py::arg("q"), py::arg("object_W"), py::arg("rows") = std::vector<int>(),
      "The exact D(R,O) matrix of grasp q on an object cloud (N_R x N_O).");
  m.def(
      "multilaterate",
      [](py::object distances, py::object object_points, py::object options, py::kwargs kwargs) {
        const dro::MultilaterationOptions parsed =
            options_from<dro::MultilaterationOptions>(options, kwargs, "multilaterate");
        const Eigen::MatrixXd d = matrix_arg(distances, "distances", -1, -1).matrix();
        const Points3 o = matrix_arg(object_points, "object_W", d.cols(), 3).matrix();
        py::gil_scoped_release release;
        return dro::multilaterate(d, o, parsed);
      },
      py::arg("distances"), py::arg("object_W"), py::arg("options") = py::none(),
      "Robot points (N_R x 3) from distances (N_R x N_O) to object points (N_O x 3).");
}

}  // namespace dexsynth::python
