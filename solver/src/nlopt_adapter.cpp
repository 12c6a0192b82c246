
#include <nlopt.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/core/stopwatch.h"
#include "dexsynth/solver/solvers.h"

namespace dexsynth {
namespace {

struct NloptContext {
  ProblemEvaluator* evaluator;
  const GraspProblem* problem;
};

double objective(unsigned n, const double* x, double* gradient, void* data) {
  auto& context = *static_cast<NloptContext*>(data);
  const auto& evaluation =
      context.evaluator->objective(Eigen::Map<const Eigen::VectorXd>(x, n), gradient != nullptr);
  if (gradient) Eigen::Map<Eigen::VectorXd>(gradient, n) = evaluation.gradient;
  return evaluation.value;
}

/// NLopt's vector constraint c(x) <= 0: rows g - upper and lower - g.
void inequality(unsigned m, double* result, unsigned n, const double* x, double* gradient, void* data) {
  auto& context = *static_cast<NloptContext*>(data);
  Eigen::VectorXd g;
  Eigen::MatrixXd jacobian;
  context.evaluator->constraints(Eigen::Map<const Eigen::VectorXd>(x, n), g, gradient ? &jacobian : nullptr);
  Eigen::VectorXd lower(g.size()), upper(g.size());
  int row = 0;
  for (const ResidualConstraint& c : context.problem->constraints()) {
    const int rows =
        c.term->num_residuals(context.problem->hand(), static_cast<int>(context.problem->contacts().size()));
    lower.segment(row, rows).setConstant(c.lower);
    upper.segment(row, rows).setConstant(c.upper);
    row += rows;
  }
  const Eigen::Index k = g.size();
  Eigen::Map<Eigen::VectorXd> out(result, m);
  out.head(k) = g - upper;
  out.tail(k) = lower - g;
  if (gradient) {
    // Row-major m x n.
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(gradient, m, n);
    J.topRows(k) = jacobian;
    J.bottomRows(k) = -jacobian;
  }
}

}  // namespace

void check_nlopt_algorithm(const std::string& algorithm) {
  require_input(
      static_cast<int>(nlopt_algorithm_from_string(algorithm.c_str())) >= 0,
      "nlopt: unknown algorithm '" + algorithm + "' (use NLopt's names, e.g. LD_LBFGS, LD_SLSQP, LN_BOBYQA)");
}

SolveSummary solve_with_nlopt(const GraspProblem& problem, const Eigen::VectorXd& q0,
                              const NloptOptions& options) {
  problem.check_start(q0);
  const nlopt_algorithm algorithm = nlopt_algorithm_from_string(options.algorithm.c_str());
  require_input(static_cast<int>(algorithm) >= 0,
                "nlopt: unknown algorithm '" + options.algorithm +
                    "' (use NLopt's names, e.g. LD_LBFGS, LD_SLSQP, LN_BOBYQA)");
  const Stopwatch stopwatch;
  const int n = problem.num_variables();
  ProblemEvaluator evaluator(problem);
  NloptContext context{&evaluator, &problem};
  nlopt::opt optimizer(static_cast<nlopt::algorithm>(algorithm), n);
  std::vector<double> lower(problem.lower().data(), problem.lower().data() + n);
  std::vector<double> upper(problem.upper().data(), problem.upper().data() + n);
  optimizer.set_lower_bounds(lower);
  optimizer.set_upper_bounds(upper);
  optimizer.set_min_objective(objective, &context);
  optimizer.set_maxeval(options.max_evaluations);
  optimizer.set_xtol_rel(options.relative_x_tolerance);
  optimizer.set_ftol_rel(options.relative_f_tolerance);
  optimizer.set_maxtime(options.max_seconds);
  const int constraint_rows = problem.num_constraint_rows();
  if (constraint_rows > 0) {
    try {
      optimizer.add_inequality_mconstraint(inequality, &context,
                                           std::vector<double>(2 * constraint_rows, 1e-8));
    } catch (const std::invalid_argument&) {
      throw InputError("nlopt: algorithm " + options.algorithm + " does not take constraints");
    }
  }
  const Eigen::VectorXd start = q0.cwiseMax(problem.lower()).cwiseMin(problem.upper());
  std::vector<double> x(start.data(), start.data() + n);
  SolveSummary summary;
  summary.solver = "nlopt:" + options.algorithm;
  summary.initial_energy = evaluator.objective(start, false).value;
  double value = 0;
  nlopt::result result;
  try {
    result = optimizer.optimize(x, value);
    summary.status = nlopt_result_to_string(static_cast<nlopt_result>(result));
    summary.converged = result > 0 && result != nlopt::MAXEVAL_REACHED && result != nlopt::MAXTIME_REACHED;
  } catch (const nlopt::roundoff_limited&) {
    summary.status = "ROUNDOFF_LIMITED";  // progress stopped by rounding: the point is still usable
    summary.converged = true;
  } catch (const std::runtime_error& error) {
    summary.status = std::string("FAILURE: ") + error.what();
  }
  summary.q = Eigen::Map<const Eigen::VectorXd>(x.data(), n);
  const auto& final_evaluation = evaluator.objective(summary.q, false);
  summary.final_energy = final_evaluation.value;
  summary.final_terms = final_evaluation.term_values;
  summary.iterations = optimizer.get_numevals();
  summary.evaluations = evaluator.num_evaluations();
  summary.seconds = stopwatch.wall_seconds();
  summary.cpu_seconds = stopwatch.cpu_seconds();
  return summary;
}

}  // namespace dexsynth
