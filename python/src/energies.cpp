// dexsynth.energies: every term of the synthesis energy at one configuration, value and gradient.
//
// The terms are those `synthesize` builds (solver/src/synthesis.cpp, build_energy, which is private to that
// file): the default terms, the link-penetration terms, palm and table. They are assembled here in the
// same order with the same weights; tests/python/test_energies.py checks the total against the energy that
// `synthesize` reports for its grasps.

#include <cmath>

#include <tbb/parallel_for.h>

#include "common.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::python {
namespace {

struct WeightedTerm {
  std::shared_ptr<const EnergyTerm> term;
  double weight;
};

/// The terms of SynthesisOptions, in build_energy's order.
std::vector<WeightedTerm> synthesis_terms(const HandModel& hand, const SynthesisObject& object,
                                          const SynthesisOptions& options, const HandCollisionModel* collision) {
  const EnergyWeights& w = options.weights;
  std::vector<WeightedTerm> terms;
  // GraspEnergy::with_default_terms: force closure (and DFC's rank term when weighted), contact distance,
  // hand penetration (point cloud), joint limits. Read back from the GraspEnergy it builds, so the default
  // set stays its own.
  const GraspEnergy defaults = GraspEnergy::with_default_terms(hand, object.field, w);
  const std::vector<std::string> names = defaults.term_names();
  for (const std::string& name : names) {
    double weight = 0.0;
    std::shared_ptr<const EnergyTerm> term;
    if (name == "force_closure") {
      term = std::make_shared<ForceClosureTerm>();
      weight = w.force_closure;
    } else if (name == "force_closure_rank") {
      term = std::make_shared<ForceClosureRankTerm>();
      weight = w.force_closure_rank;
    } else if (name == "contact_distance") {
      term = std::make_shared<ContactDistanceTerm>();
      weight = w.contact_distance;
    } else if (name == "hand_penetration") {
      term = HandPenetrationTerm::from_point_cloud(hand);
      weight = w.hand_penetration;
    } else if (name == "joint_limits") {
      term = std::make_shared<JointLimitTerm>();
      weight = w.joint_limits;
    } else {
      throw std::logic_error("dexsynth.energies: default term '" + name + "' is not known to the bindings");
    }
    terms.push_back({term, weight});
  }
  std::vector<LinkPoint> cloud;
  for (int k = 0; k < hand.point_cloud().size(); ++k)
    cloud.push_back({hand.point_cloud().link[k], hand.point_cloud().p_L.row(k).transpose()});
  if (collision) {
    terms.push_back({std::make_shared<SelfPenetrationTerm>(*collision, cloud), w.self_penetration});
    Points3 object_points(0, 3);
    for (int index : farthest_point_sampling(object.surface.points, 256, 0)) {
      object_points.conservativeResize(object_points.rows() + 1, 3);
      object_points.row(object_points.rows() - 1) = object.surface.points.row(index);
    }
    terms.push_back({std::make_shared<ObjectInHandTerm>(*collision, object_points), w.object_in_hand});
  }
  if (options.palm)
    terms.push_back({std::make_shared<PalmOrientationTerm>(estimate_palm_frame(hand), options.palm->direction_W,
                                                           options.palm->cone_degrees * M_PI / 180.0),
                     w.palm_orientation});
  if (options.table)
    terms.push_back(
        {std::make_shared<TablePlaneTerm>(cloud, options.table->normal_W, options.table->offset), w.table});
  return terms;
}

}  // namespace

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
        const ContactCandidates candidates =
            parsed.contact_file.empty()
                ? ContactCandidates::from_hand(hand, parsed.candidates_per_finger, parsed.seed)
                : ContactCandidates::from_file(hand, parsed.contact_file);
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
        Eigen::MatrixXd values, gradients_total;   // n x terms, n x dof
        std::vector<Eigen::MatrixXd> gradients;    // per term: n x dof
        Eigen::MatrixXi choices(n, candidates.num_fingers());
        {
          py::gil_scoped_release release;
          const std::unique_ptr<HandCollisionModel> collision =
              parsed.link_penetration ? std::make_unique<HandCollisionModel>(hand) : nullptr;
          const std::vector<WeightedTerm> terms = synthesis_terms(hand, view, parsed, collision.get());
          for (const WeightedTerm& t : terms) names.push_back(t.term->name());
          const int num_terms = static_cast<int>(terms.size());
          values.resize(n, num_terms);
          gradients.assign(num_terms, Eigen::MatrixXd(n, dof));
          tbb::parallel_for(Eigen::Index(0), n, [&](Eigen::Index i) {
            HandData data(hand);
            const Eigen::VectorXd q_full = Q_full.row(i).transpose();
            const Eigen::VectorXd q_ind = hand.independent_from_full(q_full);
            forward_kinematics(hand, data, q_full);
            std::vector<int> choice = given;
            if (choice.empty()) {
              // The candidate nearest the surface on each finger (what refine starts from).
              for (const auto& finger : candidates.per_finger) {
                int best = 0;
                double best_distance = INFINITY;
                for (size_t c = 0; c < finger.size(); ++c) {
                  const double d = std::abs(
                      view.field.signed_distance(data.X_WL[finger[c].link] * finger[c].p_L, nullptr, nullptr));
                  if (d < best_distance) {
                    best_distance = d;
                    best = static_cast<int>(c);
                  }
                }
                choice.push_back(best);
              }
            }
            for (size_t f = 0; f < choice.size(); ++f) choices(i, static_cast<Eigen::Index>(f)) = choice[f];
            const std::vector<LinkPoint> points = candidates.select(choice);
            const TermInput input{hand, data, q_ind, view.field, points};
            for (int t = 0; t < num_terms; ++t) {
              const int rows = terms[t].term->num_residuals(hand, static_cast<int>(points.size()));
              Eigen::VectorXd r(rows);
              Eigen::MatrixXd J(rows, dof);
              Eigen::Ref<Eigen::MatrixXd> J_ref(J);
              terms[t].term->evaluate(input, r, &J_ref);
              values(i, t) = terms[t].weight * r.squaredNorm();
              gradients[t].row(i) = (2.0 * terms[t].weight * J.transpose() * r).transpose();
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
