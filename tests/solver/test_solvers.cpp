// Ipopt and NLopt over the same GraspProblem: derivatives verified by Ipopt's own checker, energy
// decrease on real hands, bad input.

#include <cmath>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/solver/solvers.h"
#include "test_support.h"

namespace dexsynth {
namespace {

/// The hand's fingertips' centroid placed near `centre`, joints at the canonical pose.
Eigen::VectorXd start_near(const HandModel& hand, const Eigen::Vector3d& centre, double offset) {
  Eigen::VectorXd q = hand.independent_from_full(hand.canonical_full_configuration());
  HandData data(hand);
  forward_kinematics(hand, data, hand.full_from_independent(q));
  Eigen::Vector3d tips = Eigen::Vector3d::Zero();
  for (const FingerTip& tip : hand.finger_tips()) tips += data.X_WL[tip.tip_link].translation();
  tips /= hand.finger_tips().size();
  q.head<3>() = centre - tips + Eigen::Vector3d(offset, 0, 0);
  return q;
}

struct Fixture {
  HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);  // Allegro left
  SphereField sphere{Eigen::Vector3d::Zero(), 0.035};
  GraspEnergy energy = GraspEnergy::with_default_terms(hand, sphere);
  ContactCandidates candidates = ContactCandidates::from_hand(hand, 16, 0);
};

TEST(Ipopt, DerivativeCheckerFindsNoErrors) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 3, 5, 7}));
  problem.add_constraint({std::make_shared<ContactDistanceTerm>(), 0.0, 0.0});
  IpoptOptions options;
  options.derivative_test = true;
  options.max_iterations = 3;
  const IpoptReport report =
      solve_with_ipopt(problem, start_near(f.hand, Eigen::Vector3d::Zero(), 0.02), options);
  EXPECT_EQ(report.derivative_test_errors, 0);
}

// The wrench term's Jacobian gives the energy's gradient only (its rows hold the forces fixed): as a
// constraint its rows would be wrong, so the problem refuses it.
TEST(Problem, RefusesAConstraintWhoseJacobianRowsAreNotExact) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 3, 5, 7}));
  try {
    problem.add_constraint({std::make_shared<WrenchResistanceTerm>(), 0.0, 0.0});
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("'wrench_resistance'"), std::string::npos) << error.what();
  }
  EXPECT_EQ(problem.num_constraint_rows(), 0);
}

/// Contact distance with a deliberately wrong Jacobian: the checker must notice.
class WrongJacobianTerm final : public EnergyTerm {
 public:
  std::string name() const override { return "wrong"; }
  int num_residuals(const HandModel&, int num_contacts) const override { return num_contacts; }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* J) const override {
    ContactDistanceTerm().evaluate(input, r, J);
    if (J) *J *= 1.5;
  }
};

TEST(Ipopt, DerivativeCheckerCatchesAWrongGradient) {
  Fixture f;
  GraspEnergy energy(f.hand, f.sphere);
  energy.add(std::make_shared<WrongJacobianTerm>(), 1e4);
  GraspProblem problem(energy, f.candidates.select({0, 3, 5, 7}));
  IpoptOptions options;
  options.derivative_test = true;
  options.max_iterations = 1;
  const IpoptReport report =
      solve_with_ipopt(problem, start_near(f.hand, Eigen::Vector3d::Zero(), 0.02), options);
  EXPECT_GT(report.derivative_test_errors, 0);
}

TEST(Ipopt, GaussNewtonRefinementLowersTheEnergy) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 0, 0, 0}));
  const IpoptReport report = solve_with_ipopt(problem, start_near(f.hand, Eigen::Vector3d::Zero(), 0.05));
  const SolveSummary& summary = report.summary;
  std::cout << "ipopt: " << summary.status << " after " << summary.iterations << " iterations, "
            << summary.seconds << " s, energy " << summary.initial_energy << " -> " << summary.final_energy
            << "\n";
  EXPECT_LT(summary.final_energy, 0.2 * summary.initial_energy);
  EXPECT_EQ(summary.final_terms.size(), static_cast<size_t>(f.energy.num_terms()));
  for (int i = 0; i < summary.q.size(); ++i) {
    EXPECT_GE(summary.q[i], problem.lower()[i]);
    EXPECT_LE(summary.q[i], problem.upper()[i]);
  }
}

// Many solves at once on two threads with the dense solver (no mutex) give the bits of the same solves run
// one at a time; MUMPS solves called from two threads are serialised, not crashed.
TEST(Ipopt, ConcurrentSolvesMatchLoneSolvesBitForBit) {
  Fixture f;
  std::vector<GraspProblem> problems;
  std::vector<Eigen::VectorXd> starts;
  for (int i = 0; i < 12; ++i) {
    problems.emplace_back(f.energy,
                          f.candidates.select({i % 16, (3 * i) % 16, (5 * i + 1) % 16, (7 * i) % 16}));
    starts.push_back(start_near(f.hand, Eigen::Vector3d::Zero(), 0.03 + 0.005 * (i % 5)));
  }
  for (IpoptLinearSolver linear_solver : {IpoptLinearSolver::kDenseLdl, IpoptLinearSolver::kMumps}) {
    SCOPED_TRACE(linear_solver == IpoptLinearSolver::kDenseLdl ? "dense-ldl" : "mumps");
    IpoptOptions options;
    options.linear_solver = linear_solver;
    const int count = linear_solver == IpoptLinearSolver::kDenseLdl ? 12 : 4;
    std::vector<SolveSummary> alone;
    for (int i = 0; i < count; ++i)
      alone.push_back(solve_with_ipopt(problems[i], starts[i], options).summary);
    std::vector<std::vector<SolveSummary>> together(2);
    std::vector<std::thread> threads;
    for (int t = 0; t < 2; ++t)
      threads.emplace_back([&, t] {
        for (int round = 0; round < 2 * count; ++round) {
          const int i = (round + t * count / 2) % count;
          together[t].push_back(solve_with_ipopt(problems[i], starts[i], options).summary);
        }
      });
    for (std::thread& thread : threads) thread.join();
    for (int t = 0; t < 2; ++t)
      for (int round = 0; round < 2 * count; ++round) {
        const int i = (round + t * count / 2) % count;
        const SolveSummary& summary = together[t][round];
        EXPECT_TRUE(summary.converged) << summary.status;
        EXPECT_EQ(summary.q, alone[i].q) << "problem " << i;
        EXPECT_EQ(summary.iterations, alone[i].iterations) << "problem " << i;
        EXPECT_EQ(summary.final_energy, alone[i].final_energy) << "problem " << i;
      }
  }
}

// The dense solver and MUMPS solve the same Newton systems to rounding: the same polishes end at energies
// within a fraction of each other (not the same bits: the rounding differs, and a nonconvex line search
// may then branch).
TEST(Ipopt, DenseLdlAndMumpsReachTheSameEnergies) {
  Fixture f;
  for (int i = 0; i < 6; ++i) {
    GraspProblem problem(f.energy, f.candidates.select({i, (3 * i) % 16, (5 * i + 1) % 16, (7 * i) % 16}));
    const Eigen::VectorXd start = start_near(f.hand, Eigen::Vector3d::Zero(), 0.04);
    IpoptOptions options;
    const SolveSummary dense = solve_with_ipopt(problem, start, options).summary;
    options.linear_solver = IpoptLinearSolver::kMumps;
    const SolveSummary mumps = solve_with_ipopt(problem, start, options).summary;
    EXPECT_TRUE(dense.converged && mumps.converged) << dense.status << " " << mumps.status;
    EXPECT_NEAR(dense.final_energy, mumps.final_energy, 0.05 * mumps.final_energy + 1e-6) << "problem " << i;
  }
}

TEST(Ipopt, LinearSolverCanBeNamedAsAnIpoptOption) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 0, 0, 0}));
  const Eigen::VectorXd start = start_near(f.hand, Eigen::Vector3d::Zero(), 0.05);
  IpoptOptions by_field, by_name;
  by_field.linear_solver = IpoptLinearSolver::kMumps;
  by_name.string_options["linear_solver"] = "mumps";
  EXPECT_EQ(solve_with_ipopt(problem, start, by_field).summary.q,
            solve_with_ipopt(problem, start, by_name).summary.q);
  by_name.string_options["linear_solver"] = "ma27";  // the dense solver: Ipopt knows it by MA27's name
  EXPECT_EQ(solve_with_ipopt(problem, start).summary.q, solve_with_ipopt(problem, start, by_name).summary.q);
}

TEST(Nlopt, LbfgsAndSlsqpLowerTheEnergy) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 0, 0, 0}));
  for (const std::string algorithm : {"LD_LBFGS", "LD_SLSQP"}) {
    NloptOptions options;
    options.algorithm = algorithm;
    const SolveSummary summary =
        solve_with_nlopt(problem, start_near(f.hand, Eigen::Vector3d::Zero(), 0.05), options);
    std::cout << summary.solver << ": " << summary.status << ", " << summary.evaluations << " evaluations, "
              << summary.seconds << " s, energy " << summary.initial_energy << " -> " << summary.final_energy
              << "\n";
    EXPECT_LT(summary.final_energy, 0.2 * summary.initial_energy) << algorithm;
  }
}

TEST(Solvers, BadInputIsRefusedClearly) {
  Fixture f;
  GraspProblem problem(f.energy, f.candidates.select({0, 0, 0, 0}));
  Eigen::VectorXd q = start_near(f.hand, Eigen::Vector3d::Zero(), 0.05);
  q[7] = NAN;
  EXPECT_THROW(solve_with_ipopt(problem, q), InputError);
  EXPECT_THROW(solve_with_nlopt(problem, q), InputError);
  NloptOptions unknown;
  unknown.algorithm = "LD_NOT_AN_ALGORITHM";
  EXPECT_THROW(solve_with_nlopt(problem, start_near(f.hand, Eigen::Vector3d::Zero(), 0.05), unknown),
               InputError);
  const Eigen::VectorXd start = start_near(f.hand, Eigen::Vector3d::Zero(), 0.05);
  IpoptOptions misspelt;
  misspelt.numeric_options["tolerance"] = 1e-3;  // Ipopt's name is "tol"
  EXPECT_THROW(solve_with_ipopt(problem, start, misspelt), InputError);
  IpoptOptions wrong_type;
  wrong_type.string_options["max_iter"] = "many";
  EXPECT_THROW(solve_with_ipopt(problem, start, wrong_type), InputError);
  IpoptOptions integer_for_real;  // what the CLI makes of "acceptable_obj_change_tol=0"
  integer_for_real.integer_options["acceptable_obj_change_tol"] = 0;
  integer_for_real.max_iterations = 2;
  EXPECT_NO_THROW(solve_with_ipopt(problem, start, integer_for_real));
  Eigen::VectorXd lower = problem.lower(), upper = problem.upper();
  lower[8] = upper[8] + 1;
  EXPECT_THROW(problem.set_bounds(lower, upper), InputError);
}

}  // namespace
}  // namespace dexsynth
