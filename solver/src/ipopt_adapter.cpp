#include <mutex>
#include <sstream>

#include <coin/HSLLoader.h>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/core/stopwatch.h"
#include "dexsynth/solver/dense_ma27.h"
#include "dexsynth/solver/solvers.h"

namespace dexsynth {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class GraspTnlp final : public Ipopt::TNLP {
 public:
  GraspTnlp(const GraspProblem& problem, const Eigen::VectorXd& q0, const IpoptOptions& options)
      : problem_(problem),
        evaluator_(problem),
        q0_(q0),
        options_(options),
        n_(problem.num_variables()),
        m_(problem.num_constraint_rows()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = n_;
    m = m_;
    nnz_jac_g = n_ * m_;
    nnz_h_lag = n_ * (n_ + 1) / 2;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = std::isfinite(problem_.lower()[i]) ? problem_.lower()[i] : -2e19;
      x_u[i] = std::isfinite(problem_.upper()[i]) ? problem_.upper()[i] : 2e19;
    }
    Index row = 0;
    for (const ResidualConstraint& c : problem_.constraints()) {
      const int rows = c.term->num_residuals(problem_.hand(), static_cast<int>(problem_.contacts().size()));
      for (int k = 0; k < rows; ++k, ++row) g_l[row] = c.lower, g_u[row] = c.upper;
    }
    return row == m;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = q0_;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& value) override {
    value = evaluator_.objective(Eigen::Map<const Eigen::VectorXd>(x, n), false).value;
    return std::isfinite(value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* gradient) override {
    const auto& evaluation = evaluator_.objective(Eigen::Map<const Eigen::VectorXd>(x, n), true);
    Eigen::Map<Eigen::VectorXd>(gradient, n) = evaluation.gradient;
    return evaluation.gradient.allFinite();
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::VectorXd values;
    evaluator_.constraints(Eigen::Map<const Eigen::VectorXd>(x, n), values, nullptr);
    Eigen::Map<Eigen::VectorXd>(g, m) = values;
    return values.allFinite();
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* rows, Index* columns,
                  Number* values) override {
    if (values == nullptr) {
      for (Index i = 0, k = 0; i < m; ++i)
        for (Index j = 0; j < n; ++j, ++k) rows[k] = i, columns[k] = j;
      return true;
    }
    Eigen::VectorXd g;
    Eigen::MatrixXd jacobian;
    evaluator_.constraints(Eigen::Map<const Eigen::VectorXd>(x, n), g, &jacobian);
    for (Index i = 0, k = 0; i < m; ++i)
      for (Index j = 0; j < n; ++j, ++k) values[k] = jacobian(i, j);
    return jacobian.allFinite();
  }

  // Gauss-Newton: the objective's curvature is 2 J^T J (+ damping); constraint curvature is dropped.
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* rows, Index* columns, Number* values) override {
    if (values == nullptr) {
      for (Index i = 0, k = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j, ++k) rows[k] = i, columns[k] = j;
      return true;
    }
    const auto& evaluation = evaluator_.objective(Eigen::Map<const Eigen::VectorXd>(x, n), true);
    Eigen::MatrixXd hessian = 2.0 * evaluation.jacobian.transpose() * evaluation.jacobian;
    const double damping = options_.gauss_newton_damping * std::max(hessian.diagonal().maxCoeff(), 1e-12);
    hessian.diagonal().array() += damping;
    for (Index i = 0, k = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++k) values[k] = obj_factor * hessian(i, j);
    return hessian.allFinite();
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

  const Eigen::VectorXd& solution() const { return solution_; }
  ProblemEvaluator& evaluator() { return evaluator_; }

 private:
  const GraspProblem& problem_;
  ProblemEvaluator evaluator_;
  Eigen::VectorXd q0_;
  const IpoptOptions& options_;
  const int n_, m_;
  Eigen::VectorXd solution_;
};

std::string status_name(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "solve_succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "solved_to_acceptable_level";
    case Ipopt::Infeasible_Problem_Detected:
      return "infeasible_problem_detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "search_direction_becomes_too_small";
    case Ipopt::Diverging_Iterates:
      return "diverging_iterates";
    case Ipopt::User_Requested_Stop:
      return "user_requested_stop";
    case Ipopt::Feasible_Point_Found:
      return "feasible_point_found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "maximum_iterations_exceeded";
    case Ipopt::Restoration_Failed:
      return "restoration_failed";
    case Ipopt::Error_In_Step_Computation:
      return "error_in_step_computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "maximum_cputime_exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "not_enough_degrees_of_freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "invalid_problem_definition";
    case Ipopt::Invalid_Option:
      return "invalid_option";
    case Ipopt::Invalid_Number_Detected:
      return "invalid_number_detected";
    default:
      return "ipopt_error_" + std::to_string(static_cast<int>(status));
  }
}

/// Counts the lines Ipopt's derivative checker flags (they start with '*' in its report).
class DerivativeTestJournal final : public Ipopt::Journal {
 public:
  DerivativeTestJournal() : Ipopt::Journal("dexsynth_derivative_test", Ipopt::J_ITERSUMMARY) {}
  int flagged = 0;
  bool seen_summary = false;

 protected:
  void PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* text) override { scan(text); }
  void PrintfImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* format, va_list args) override {
    char buffer[4096];
    vsnprintf(buffer, sizeof(buffer), format, args);
    scan(buffer);
  }
  void FlushBufferImpl() override {}

 private:
  void scan(const std::string& text) {
    if (text.find("Starting derivative checker") != std::string::npos) seen_summary = true;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);)
      if (!line.empty() && line[0] == '*' && line.find("grad_f") != std::string::npos)
        ++flagged;
      else if (!line.empty() && line[0] == '*' && line.find("jac_g") != std::string::npos)
        ++flagged;
  }
};

/// Sequential MUMPS keeps its state in Fortran module variables (DMUMPS_LOAD's arrays among 300 others), one
/// copy per process: two solves at once crash it ("PB allocation in DMUMPS_LOAD_INIT"; bench/solver/
/// ipopt_threads_repro.cpp reproduces it). MUMPS solves are serialised.
std::mutex mumps_mutex;

/// Debian's Ipopt has the HSL loader: with the four MA27 entry points set, `linear_solver ma27` calls them
/// and never looks for libhsl.so. Set once, before the first solve that needs them.
void install_dense_ma27() {
  static std::once_flag once;
  std::call_once(once,
                 [] { LSL_setMA27(dexsynth_ma27ad, dexsynth_ma27bd, dexsynth_ma27cd, dexsynth_ma27id); });
}

}  // namespace

IpoptReport solve_with_ipopt(const GraspProblem& problem, const Eigen::VectorXd& q0,
                             const IpoptOptions& options) {
  problem.check_start(q0);
  const Eigen::VectorXd start = q0.cwiseMax(problem.lower()).cwiseMin(problem.upper());
  const auto named = options.string_options.find("linear_solver");
  const bool dense_ldl = named != options.string_options.end()
                             ? named->second == "ma27"
                             : options.linear_solver == IpoptLinearSolver::kDenseLdl;
  // The whole life of the application: its MUMPS interface also counts instances in a plain static to set
  // up and tear down MUMPS' (fake) MPI.
  std::unique_lock<std::mutex> lock(mumps_mutex, std::defer_lock);
  if (dense_ldl)
    install_dense_ma27();
  else
    lock.lock();
  const Stopwatch stopwatch;
  Ipopt::SmartPtr<GraspTnlp> nlp = new GraspTnlp(problem, start, options);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(true);
  Ipopt::OptionsList& ipopt = *app->Options();
  ipopt.SetStringValue("sb", "yes");  // no banner
  ipopt.SetIntegerValue("print_level", options.print_level);
  ipopt.SetIntegerValue("max_iter", options.max_iterations);
  ipopt.SetNumericValue("tol", options.tolerance);
  ipopt.SetNumericValue("acceptable_obj_change_tol", options.stagnation_tolerance);
  ipopt.SetIntegerValue("acceptable_iter", options.stagnation_iterations);
  ipopt.SetNumericValue("acceptable_tol", 1e10);
  ipopt.SetNumericValue("acceptable_compl_inf_tol", 1e10);
  ipopt.SetNumericValue("mu_init", options.initial_barrier);
  // The watchdog's trial steps raised the energy tenfold and were then undone: iterations for nothing.
  ipopt.SetIntegerValue("watchdog_shortened_iter_trigger", 0);
  ipopt.SetNumericValue("max_cpu_time", options.max_seconds);
  ipopt.SetStringValue("linear_solver", dense_ldl ? "ma27" : "mumps");
  // With ma27 Ipopt would scale the systems with HSL's MC19, which it would look for in libhsl.so; MUMPS
  // runs unscaled by default, and so do the dense ones.
  ipopt.SetStringValue("linear_system_scaling", "none");
  ipopt.SetStringValue("hessian_approximation",
                       options.hessian == HessianApproximation::kGaussNewton ? "exact" : "limited-memory");
  DerivativeTestJournal* journal = nullptr;
  if (options.derivative_test) {
    ipopt.SetStringValue("derivative_test", "first-order");
    ipopt.SetNumericValue("derivative_test_tol", 1e-4);
  }
  // Ipopt refuses an unknown name or a value of the wrong type by returning false (and printing why);
  // a refused option must not pass silently. Integers also fill real options ("tol=0" reads as one).
  const auto refused = [](const std::string& key, const std::string& value) {
    return InputError(
        "ipopt option " + key + "=" + value +
        ": not an Ipopt option, or a value of the wrong type or out of range (Ipopt printed why)");
  };
  for (const auto& [key, value] : options.string_options)
    if (!ipopt.SetStringValue(key, value)) throw refused(key, value);
  for (const auto& [key, value] : options.numeric_options)
    if (!ipopt.SetNumericValue(key, value)) throw refused(key, std::to_string(value));
  for (const auto& [key, value] : options.integer_options)
    if (!ipopt.SetIntegerValue(key, value) && !ipopt.SetNumericValue(key, value))
      throw refused(key, std::to_string(value));
  if (app->Initialize("") != Ipopt::Solve_Succeeded) throw InputError("ipopt: invalid options");
  if (options.derivative_test) {
    Ipopt::SmartPtr<Ipopt::Journal> attached = journal = new DerivativeTestJournal();
    app->Jnlst()->AddJournal(attached);
  }

  IpoptReport report;
  SolveSummary& summary = report.summary;
  summary.solver = "ipopt";
  summary.initial_energy = nlp->evaluator().objective(start, false).value;
  const Ipopt::ApplicationReturnStatus status =
      app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  summary.status = status_name(status);
  summary.converged = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  if (Ipopt::IsValid(app->Statistics())) summary.iterations = app->Statistics()->IterationCount();
  summary.q = nlp->solution().size() == start.size() ? nlp->solution() : start;
  const auto& final_evaluation = nlp->evaluator().objective(summary.q, false);
  summary.final_energy = final_evaluation.value;
  summary.final_terms = final_evaluation.term_values;
  summary.evaluations = nlp->evaluator().num_evaluations();
  summary.seconds = stopwatch.wall_seconds();
  summary.cpu_seconds = stopwatch.cpu_seconds();
  if (journal) report.derivative_test_errors = journal->seen_summary ? journal->flagged : -1;
  return report;
}

}  // namespace dexsynth
