#include "dexsynth/solver/problem.h"

#include "dexsynth/core/error.h"

namespace dexsynth {

GraspProblem::GraspProblem(const GraspEnergy& energy, std::vector<LinkPoint> contacts)
    : energy_(energy),
      contacts_(std::move(contacts)),
      lower_(energy.hand().independent_lower()),
      upper_(energy.hand().independent_upper()) {}

void GraspProblem::set_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  require_input(lower.size() == num_variables() && upper.size() == num_variables(),
                "problem bounds: expected " + std::to_string(num_variables()) + " values");
  for (int i = 0; i < num_variables(); ++i)
    require_input(!(lower[i] > upper[i]) && !std::isnan(lower[i]) && !std::isnan(upper[i]),
                  "problem bounds: lower > upper (or NaN) for variable " + std::to_string(i));
  lower_ = lower;
  upper_ = upper;
}

void GraspProblem::add_constraint(ResidualConstraint constraint) {
  require_input(constraint.term != nullptr, "problem constraint: null term");
  require_input(constraint.term->jacobian_rows_exact(),
                "problem constraint '" + constraint.term->name() +
                    "': its Jacobian gives the energy's gradient, not each residual's, so it cannot be a "
                    "constraint");
  require_input(constraint.lower <= constraint.upper,
                "problem constraint '" + constraint.term->name() + "': lower > upper");
  constraints_.push_back(std::move(constraint));
}

int GraspProblem::num_constraint_rows() const {
  int rows = 0;
  for (const ResidualConstraint& c : constraints_)
    rows += c.term->num_residuals(hand(), static_cast<int>(contacts_.size()));
  return rows;
}

void GraspProblem::check_start(const Eigen::VectorXd& q) const {
  require_input(q.size() == num_variables(), "initial q: expected " + std::to_string(num_variables()) +
                                                 " independent values, got " + std::to_string(q.size()));
  for (int i = 0; i < q.size(); ++i)
    require_input(std::isfinite(q[i]), "initial q: value " + std::to_string(i) + " (" +
                                           hand().independent_joint_names()[i] + ") is not finite");
}

ProblemEvaluator::ProblemEvaluator(const GraspProblem& problem) : problem_(problem), data_(problem.hand()) {}

const GraspEnergy::Evaluation& ProblemEvaluator::objective(const Eigen::VectorXd& q, bool with_jacobian) {
  const bool same_q = cache_valid_ && cached_q_.size() == q.size() && cached_q_ == q;
  if (!same_q || (with_jacobian && !cache_has_jacobian_)) {
    problem_.energy().evaluate(q, problem_.contacts(), data_, cache_, with_jacobian);
    cached_q_ = q;
    cache_valid_ = true;
    cache_has_jacobian_ = with_jacobian;
    ++num_evaluations_;
  }
  return cache_;
}

void ProblemEvaluator::constraints(const Eigen::VectorXd& q, Eigen::VectorXd& g, Eigen::MatrixXd* jacobian) {
  const HandModel& hand = problem_.hand();
  const int num_contacts = static_cast<int>(problem_.contacts().size());
  g.resize(problem_.num_constraint_rows());
  if (jacobian) jacobian->resize(g.size(), hand.num_independent());
  if (g.size() == 0) return;
  HandData data(hand);
  forward_kinematics(hand, data, hand.full_from_independent(q));
  const TermInput input{hand, data, q, problem_.energy().object(), problem_.contacts()};
  int row = 0;
  for (const ResidualConstraint& c : problem_.constraints()) {
    const int m = c.term->num_residuals(hand, num_contacts);
    if (jacobian) {
      Eigen::Ref<Eigen::MatrixXd> J = jacobian->middleRows(row, m);
      c.term->evaluate(input, g.segment(row, m), &J);
    } else {
      c.term->evaluate(input, g.segment(row, m), nullptr);
    }
    row += m;
  }
}

}  // namespace dexsynth
