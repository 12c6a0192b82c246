// dexsynth.energies: every term of the synthesis energy at one configuration, value and gradient.
//
// The terms are those `synthesize` builds (build_synthesis_energy): the default terms, the link-penetration
// terms, palm and table; tests/python/test_energies.py checks the total against the energy that
// `synthesize` reports for its grasps.

#include "common.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::python {

void register_energies(py::module_& m) {
  m.def(
      "energies",
      [](const HandModel& hand, const PyObject& object, py::object q, py::object contacts, py::object options,
         py::kwargs kwargs) {
        const SynthesisOptions parsed = options_from<SynthesisOptions>(options, kwargs, "energies");
        bool single = false;
        const MatrixArg q_arg = matrix_arg(q, "q", -1, -1, true);
        single = q_arg.was_1d;
        const Eigen::Index n = q_arg.rows(), cols = q_arg.matrix().cols();
        if (cols != hand.num_full() && cols != hand.num_independent())
          throw InputError("q: hand '" + hand.name() + "' needs " + std::to_string(hand.num_full()) +
                           " full (or " + std::to_string(hand.num_independent()) +
                           " independent) values per row, got shape " + shape_text(q_arg.array));
        Eigen::MatrixXd Q_full(n, hand.num_full());
        for (Eigen::Index i = 0; i < n; ++i)
          Q_full.row(i) = cols == hand.num_full()
                              ? Eigen::VectorXd(q_arg.matrix().row(i).transpose()).transpose()
                              : hand.full_from_independent(q_arg.matrix().row(i).transpose()).transpose();
        const ContactCandidates candidates = synthesis_contact_candidates(hand, parsed);
        std::vector<int> given;
        if (!contacts.is_none()) {
          given = contacts.cast<std::vector<int>>();
          if (static_cast<int>(given.size()) != candidates.num_fingers())
            throw InputError("contacts: hand '" + hand.name() + "' has " +
                             std::to_string(candidates.num_fingers()) + " fingers, got " +
                             std::to_string(given.size()) + " candidate indices");
          for (size_t f = 0; f < given.size(); ++f)
            if (given[f] < 0 || given[f] >= static_cast<int>(candidates.per_finger[f].size()))
              throw InputError("contacts: finger " + std::to_string(f) + " has " +
                               std::to_string(candidates.per_finger[f].size()) + " candidates, got index " +
                               std::to_string(given[f]));
        }
        const SynthesisObject view = object.target.view();
        const int dof = hand.num_independent();
        std::vector<std::string> names;
        Eigen::MatrixXd values, gradients_total;  // n x terms, n x dof
        std::vector<Eigen::MatrixXd> gradients;   // per term: n x dof
        Eigen::MatrixXi choices(n, candidates.num_fingers());
        {
          py::gil_scoped_release release;
          const std::optional<LinkPenetration> link_penetration =
              parsed.link_penetration ? std::optional(LinkPenetration::of(hand, view)) : std::nullopt;
          const GraspEnergy energy = build_synthesis_energy(hand, view, estimate_palm_frame(hand), parsed,
                                                            link_penetration ? &*link_penetration : nullptr);
          names = energy.term_names();
          const int num_terms = energy.num_terms();
          values.resize(n, num_terms);
          gradients.assign(num_terms, Eigen::MatrixXd(n, dof));
          parallel_for_each_index(Eigen::Index(0), n, [&](Eigen::Index i) {
            HandData data(hand);
            const Eigen::VectorXd q_full = Q_full.row(i).transpose();
            const Eigen::VectorXd q_ind = hand.independent_from_full(q_full);
            forward_kinematics(hand, data, q_full);
            std::vector<int> choice = given;
            // The candidate nearest the surface on each finger (what refine starts from).
            if (choice.empty()) choice = candidates.nearest_to_surface(data, view.field);
            for (size_t f = 0; f < choice.size(); ++f) choices(i, static_cast<Eigen::Index>(f)) = choice[f];
            const std::vector<LinkPoint> points = candidates.select(choice);
            const TermInput input{hand, data, q_ind, view.field, points};
            for (int t = 0; t < num_terms; ++t) {
              const EnergyTerm& term = energy.term(t);
              const double weight = energy.weight(t);
              const int rows = term.num_residuals(hand, static_cast<int>(points.size()));
              Eigen::VectorXd r(rows);
              Eigen::MatrixXd J(rows, dof);
              Eigen::Ref<Eigen::MatrixXd> J_ref(J);
              term.evaluate(input, r, &J_ref);
              values(i, t) = weight * r.squaredNorm();
              gradients[t].row(i) = (2.0 * weight * J.transpose() * r).transpose();
            }
          });
          gradients_total = Eigen::MatrixXd::Zero(n, dof);
          for (const Eigen::MatrixXd& g : gradients) gradients_total += g;
        }
        py::dict term_values, term_gradients;
        for (size_t t = 0; t < names.size(); ++t) {
          if (single) {
            term_values[py::str(names[t])] = values(0, static_cast<Eigen::Index>(t));
            term_gradients[py::str(names[t])] = Eigen::VectorXd(gradients[t].row(0).transpose());
          } else {
            term_values[py::str(names[t])] = Eigen::VectorXd(values.col(static_cast<Eigen::Index>(t)));
            term_gradients[py::str(names[t])] = gradients[t];
          }
        }
        py::dict out;
        const Eigen::VectorXd totals = values.rowwise().sum();
        if (single) {
          out["energy"] = totals[0];
          out["gradient"] = Eigen::VectorXd(gradients_total.row(0).transpose());
          out["contacts"] = Eigen::VectorXi(choices.row(0).transpose());
        } else {
          out["energy"] = totals;
          out["gradient"] = gradients_total;
          out["contacts"] = choices;
        }
        out["terms"] = term_values;
        out["term_gradients"] = term_gradients;
        return out;
      },
      py::arg("hand"), py::arg("object"), py::arg("q"), py::arg("contacts") = py::none(),
      py::arg("options") = py::none(),
      "Every term of the energy `synthesize` minimises, at q (a q_full or independent q; or an (n, dof) "
      "batch of them, evaluated in parallel): a dict with 'energy' (weighted total), 'gradient' (dE/dq over "
      "the independent coordinates), 'terms' ({name: weighted value}, in the order of "
      "SynthesisResult.term_names), 'term_gradients' ({name: gradient}) and 'contacts' (the candidate index "
      "per finger). For a batch each entry gains a leading n axis. contacts: candidate indices per finger "
      "(SynthesizedGrasp.contacts), for every row; None: per row the candidate nearest the surface on each "
      "finger. Keyword arguments are SynthesisOptions fields (weights, palm, table, link_penetration, "
      "candidates_per_finger, seed (of the candidates), ...). Releases the GIL.");
}

}  // namespace dexsynth::python
