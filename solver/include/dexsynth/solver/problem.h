#pragma once
// A solver-independent grasp refinement problem: variables = the hand's independent coordinates q,
// bounds = joint limits, objective = a GraspEnergy with the contacts held fixed, optional constraints on
// residuals of further terms. Solver adapters (ipopt.h, nlopt.h) read it through ProblemEvaluator.

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/grasp_energy.h"

namespace dexsynth {

/// Every residual of `term` must lie in [lower, upper] (e.g. contact distance in [0, 0], penetration <= tol).
struct ResidualConstraint {
  std::shared_ptr<const EnergyTerm> term;
  double lower = 0.0;
  double upper = 0.0;
};

class GraspProblem {
 public:
  /// Bounds default to the hand's independent joint limits.
  GraspProblem(const GraspEnergy& energy, std::vector<LinkPoint> contacts);

  /// Replaces the bounds (size num_variables, lower <= upper). Throws InputError otherwise.
  void set_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  void add_constraint(ResidualConstraint constraint);

  const GraspEnergy& energy() const { return energy_; }
  const HandModel& hand() const { return energy_.hand(); }
  const std::vector<LinkPoint>& contacts() const { return contacts_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const std::vector<ResidualConstraint>& constraints() const { return constraints_; }
  int num_variables() const { return static_cast<int>(lower_.size()); }
  int num_constraint_rows() const;

  /// Throws InputError unless q has the right size, is finite and lies within the bounds (after clamping
  /// nothing: the caller decides whether to clamp).
  void check_start(const Eigen::VectorXd& q) const;

 private:
  const GraspEnergy& energy_;
  std::vector<LinkPoint> contacts_;
  Eigen::VectorXd lower_, upper_;
  std::vector<ResidualConstraint> constraints_;
};

/// Evaluates a GraspProblem, caching the last evaluation so a solver asking for the value, then the
/// gradient, then the Hessian at the same q pays for one evaluation. One per thread.
class ProblemEvaluator {
 public:
  explicit ProblemEvaluator(const GraspProblem& problem);

  /// The objective at q, with the residual Jacobian when `with_jacobian` (computed at most once per q).
  const GraspEnergy::Evaluation& objective(const Eigen::VectorXd& q, bool with_jacobian);
  /// Stacked constraint residuals g (num_constraint_rows) and, when non-null, their Jacobian.
  void constraints(const Eigen::VectorXd& q, Eigen::VectorXd& g, Eigen::MatrixXd* jacobian);
  int num_evaluations() const { return num_evaluations_; }

 private:
  const GraspProblem& problem_;
  HandData data_;
  GraspEnergy::Evaluation cache_;
  Eigen::VectorXd cached_q_;
  bool cache_valid_ = false, cache_has_jacobian_ = false;
  int num_evaluations_ = 0;
};

/// What every solver reports.
struct SolveSummary {
  std::string solver;  ///< e.g. "ipopt", "nlopt:LD_LBFGS"
  std::string status;  ///< the solver's own status word
  bool converged = false;
  int iterations = 0;
  int evaluations = 0;
  double seconds = 0.0;      ///< wall time
  double cpu_seconds = 0.0;  ///< CPU time of the solving thread (steadier on a shared machine)
  double initial_energy = 0.0;
  double final_energy = 0.0;
  std::vector<double> final_terms;  ///< weighted energy per term at the solution
  Eigen::VectorXd q;                ///< the solution (independent coordinates)
};

}  // namespace dexsynth
