#pragma once
// Thin adapters from GraspProblem to Ipopt and NLopt: no logic of their own beyond translating the
// problem, the options and the result.

#include <map>
#include <string>

#include <Eigen/Core>

#include "dexsynth/solver/problem.h"

namespace dexsynth {

enum class HessianApproximation {
  kGaussNewton,  ///< 2 J^T J + damping I from the terms' residual Jacobians (default: see docs/SYNTHESIS.md,
                 ///< "Ipopt polish")
  kLimitedMemory,  ///< Ipopt's L-BFGS (hessian_approximation = limited-memory)
};

enum class IpoptLinearSolver {
  /// dexsynth's dense Bunch-Kaufman LDL^T behind MA27's interface (dense_ma27.h), handed to Ipopt's HSL
  /// loader (Ipopt `linear_solver ma27`): re-entrant, so solves run in parallel.
  kDenseLdl,
  /// Debian's sequential MUMPS (Ipopt `linear_solver mumps`): its Fortran module state is global, so solves
  /// are serialised by a mutex (docs/SYNTHESIS.md, "Ipopt in parallel").
  kMumps,
};

struct IpoptOptions {
  int max_iterations = 100;
  double tolerance = 1e-6;  ///< Ipopt `tol`
  /// Stop, as "solved to acceptable level", once the energy has changed by less than this fraction in each
  /// of `stagnation_iterations` iterations in a row (Ipopt `acceptable_obj_change_tol`, `acceptable_iter`).
  /// Ipopt's other acceptance tests (NLP error, complementarity) are switched off: the energy's hinges and
  /// the distance grid's kinks keep the dual infeasibility near 10 while the energy no longer moves, so
  /// without this every polish ran into max_iterations (docs/BENCHMARKS.md).
  double stagnation_tolerance = 1e-4;
  int stagnation_iterations = 3;
  /// Ipopt `mu_init`: the variables only have bounds and the start is an explored pose, so a small barrier
  /// (Ipopt's default 0.1 pushes a 22-DoF hand away from its joint limits) gives lower energies.
  double initial_barrier = 1e-3;
  double max_seconds =
      60.0;  ///< Ipopt `max_cpu_time`: a safety net only (a time limit makes results machine-dependent)
  HessianApproximation hessian = HessianApproximation::kGaussNewton;
  double gauss_newton_damping = 1e-6;  ///< relative to the largest diagonal entry of 2 J^T J
  /// An Ipopt string option "linear_solver" overrides it (and "ma27" then means kDenseLdl).
  IpoptLinearSolver linear_solver = IpoptLinearSolver::kDenseLdl;
  int print_level = 0;
  bool derivative_test = false;  ///< run Ipopt's first-order derivative checker and report its verdict
  /// Passed straight to Ipopt (they override the fields above).
  std::map<std::string, std::string> string_options;
  std::map<std::string, double> numeric_options;
  std::map<std::string, int> integer_options;
};

struct IpoptReport {
  SolveSummary summary;
  /// With derivative_test: the number of entries Ipopt's checker flagged (-1 when not run).
  int derivative_test_errors = -1;
};

/// Refines q0 (independent coordinates; clamped into the bounds) with Ipopt. Thread-safe; solves run at once
/// with IpoptLinearSolver::kDenseLdl and are serialised with kMumps (sequential MUMPS is not re-entrant).
IpoptReport solve_with_ipopt(const GraspProblem& problem, const Eigen::VectorXd& q0,
                             const IpoptOptions& options = {});

struct NloptOptions {
  std::string algorithm =
      "LD_SLSQP";  ///< any NLopt name: LD_LBFGS, LD_SLSQP, LD_MMA, LN_BOBYQA, LN_COBYLA...
  int max_evaluations = 1000;
  double relative_x_tolerance = 1e-6;
  double relative_f_tolerance = 1e-10;
  double max_seconds = 60.0;  ///< a safety net only (a time limit makes results machine-dependent)
};

/// Throws InputError unless `algorithm` is one of NLopt's algorithm names.
void check_nlopt_algorithm(const std::string& algorithm);

/// Refines q0 with NLopt. Constraints are passed as inequalities/equalities when the algorithm supports
/// them (LD_SLSQP, LD_MMA, LN_COBYLA...); otherwise InputError.
SolveSummary solve_with_nlopt(const GraspProblem& problem, const Eigen::VectorXd& q0,
                              const NloptOptions& options = {});

}  // namespace dexsynth
