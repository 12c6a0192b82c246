// What stops Debian's Ipopt 3.11.9 (sequential MUMPS 5.5.1) from solving on two threads at once: a minimal
// reproduction, standalone (no dexsynth code but the dense MA27-interface solver). Each mode runs the same
// small solves on `threads` threads at once, compares every result with the same solve run alone before,
// and prints how many failed or differed. A crash is a finding too (the exit status says it).
//
//   ipopt_threads_repro mumps-c  [threads] [rounds]   dmumps_c alone, one DMUMPS_STRUC_C per solve
//   ipopt_threads_repro ipopt-mumps [threads] [rounds] Ipopt with linear_solver=mumps, no mutex
//   ipopt_threads_repro ipopt-dense [threads] [rounds] Ipopt with linear_solver=ma27 = dexsynth's dense LDL^T
//   ipopt_threads_repro compare                        the largest difference of the two Ipopt solutions
//
// Results: docs/SYNTHESIS.md, "Ipopt in parallel".

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <coin/HSLLoader.h>
#include <dmumps_c.h>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

#include "dexsynth/solver/dense_ma27.h"

namespace {

using Ipopt::Index;
using Ipopt::Number;

// A nonconvex least-squares problem of grasp size: 24 bounded variables, one equality and one inequality
// (so the augmented systems are indefinite and Ipopt checks their inertia). `variant` shifts the targets.
class SmallNlp final : public Ipopt::TNLP {
 public:
  explicit SmallNlp(int variant) : variant_(variant) {}
  static constexpr int kN = 24;
  double target(int i) const { return 0.5 * std::sin(1.0 + i + 0.37 * variant_); }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = kN, m = 2, nnz_jac = 2 * kN, nnz_h = kN * (kN + 1) / 2, style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) xl[i] = -1.0, xu[i] = 1.0;
    gl[0] = gu[0] = 1.0;         // sum x = 1
    gl[1] = -2e19, gu[1] = 0.5;  // x0^2 + x1^2 <= 0.5
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = 0.1 * std::cos(i + variant_);
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = 0;
    for (Index i = 0; i < n; ++i) f += std::pow(x[i] - target(i), 2);
    for (Index i = 0; i + 1 < n; ++i) f += std::pow(x[i] * x[i + 1] - 0.1, 2);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    for (Index i = 0; i < n; ++i) g[i] = 2 * (x[i] - target(i));
    for (Index i = 0; i + 1 < n; ++i) {
      const double r = x[i] * x[i + 1] - 0.1;
      g[i] += 2 * r * x[i + 1], g[i + 1] += 2 * r * x[i];
    }
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index, Number* g) override {
    g[0] = 0;
    for (Index i = 0; i < n; ++i) g[0] += x[i];
    g[1] = x[0] * x[0] + x[1] * x[1];
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* rows, Index* cols,
                  Number* values) override {
    for (Index i = 0; i < n; ++i) {
      if (!values) {
        rows[i] = 0, cols[i] = i, rows[n + i] = 1, cols[n + i] = i;
      } else {
        values[i] = 1.0;
        values[n + i] = i < 2 ? 2 * x[i] : 0.0;
      }
    }
    return true;
  }
  bool eval_h(Index n, const Number* x, bool, Number sigma, Index, const Number* lambda, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    if (!values) {
      for (Index i = 0, k = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j, ++k) rows[k] = i, cols[k] = j;
      return true;
    }
    std::vector<double> h(n * n, 0.0);
    for (Index i = 0; i < n; ++i) h[i * n + i] = 2 * sigma;
    for (Index i = 0; i + 1 < n; ++i) {
      const double r = x[i] * x[i + 1] - 0.1;
      h[i * n + i] += sigma * 2 * x[i + 1] * x[i + 1];
      h[(i + 1) * n + i + 1] += sigma * 2 * x[i] * x[i];
      h[(i + 1) * n + i] += sigma * (2 * x[i] * x[i + 1] + 2 * r);
    }
    h[0] += 2 * lambda[1], h[n + 1] += 2 * lambda[1];
    for (Index i = 0, k = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++k) values[k] = h[i * n + j];
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    solution_.assign(x, x + n);
  }
  std::vector<double> solution_;
  int status_ = -100;

 private:
  int variant_;
};

std::vector<double> solve_ipopt(const std::string& linear_solver, int variant, int* status) {
  Ipopt::SmartPtr<SmallNlp> nlp = new SmallNlp(variant);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("linear_solver", linear_solver);
  app->Options()->SetStringValue("linear_system_scaling", "none");
  if (app->Initialize("") != Ipopt::Solve_Succeeded) return {};
  *status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  return nlp->solution_;
}

// A symmetric indefinite system of order 30 (lower triangle, 1-based), solved by dmumps_c from scratch.
std::vector<double> solve_mumps(int variant, int* status) {
  const int n = 30;
  std::vector<int> irn, jcn;
  std::vector<double> a, rhs(n);
  for (int i = 1; i <= n; ++i) {
    irn.push_back(i), jcn.push_back(i), a.push_back(i % 3 == 0 ? -2.0 - 0.01 * variant : 4.0 + 0.1 * i);
    if (i > 1) irn.push_back(i), jcn.push_back(i - 1), a.push_back(1.0);
    if (i > 5) irn.push_back(i), jcn.push_back(i - 5), a.push_back(0.5 * std::sin(i + variant));
    rhs[i - 1] = std::cos(i * 0.3 + variant);
  }
  DMUMPS_STRUC_C id;
  std::memset(&id, 0, sizeof(id));
  id.comm_fortran = -987654;  // USE_COMM_WORLD, as Ipopt passes it
  id.par = 1, id.sym = 2, id.job = -1;
  dmumps_c(&id);
  id.icntl[0] = id.icntl[1] = id.icntl[2] = id.icntl[3] = -1;  // silent
  id.n = n, id.nnz = static_cast<MUMPS_INT8>(a.size());
  id.irn = irn.data(), id.jcn = jcn.data(), id.a = a.data(), id.rhs = rhs.data();
  id.job = 6;  // analyse, factorise, solve
  dmumps_c(&id);
  *status = id.info[0];
  id.job = -2;
  dmumps_c(&id);
  return rhs;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "ipopt-dense";
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const int rounds = argc > 3 ? std::atoi(argv[3]) : 200;
  if (mode != "mumps-c" && mode != "ipopt-mumps" && mode != "ipopt-dense" && mode != "compare") {
    std::fprintf(stderr, "mode: mumps-c, ipopt-mumps, ipopt-dense or compare\n");
    return 2;
  }
  LSL_setMA27(dexsynth_ma27ad, dexsynth_ma27bd, dexsynth_ma27cd, dexsynth_ma27id);
  if (mode == "compare") {
    double largest = 0.0;
    for (int v = 0; v < 8; ++v) {
      int dense_status = -100, mumps_status = -100;
      const std::vector<double> dense = solve_ipopt("ma27", v, &dense_status);
      const std::vector<double> mumps = solve_ipopt("mumps", v, &mumps_status);
      if (dense_status != 0 || mumps_status != 0 || dense.size() != mumps.size()) return 1;
      for (size_t i = 0; i < dense.size(); ++i) largest = std::max(largest, std::abs(dense[i] - mumps[i]));
    }
    std::printf("compare: 8 problems solved by both; largest |x_dense - x_mumps| = %.3g\n", largest);
    return 0;
  }
  const auto solve = [&](int variant, int* status) {
    return mode == "mumps-c" ? solve_mumps(variant, status)
                             : solve_ipopt(mode == "ipopt-mumps" ? "mumps" : "ma27", variant, status);
  };
  const int variants = 8;
  std::vector<std::vector<double>> reference(variants);
  std::vector<int> reference_status(variants);
  for (int v = 0; v < variants; ++v) reference[v] = solve(v, &reference_status[v]);
  std::atomic<int> failed{0}, differed{0}, done{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int r = 0; r < rounds; ++r) {
        const int v = (r + t) % variants;
        int status = -100;
        const std::vector<double> x = solve(v, &status);
        if (status != reference_status[v]) ++failed;
        if (x != reference[v]) ++differed;
        ++done;
      }
    });
  for (std::thread& thread : pool) thread.join();
  std::printf(
      "%s: %d threads, %d solves: %d with another status, %d not bit-identical to the lone solve "
      "(reference statuses %d..)\n",
      mode.c_str(), threads, done.load(), failed.load(), differed.load(), reference_status[0]);
  return failed || differed ? 1 : 0;
}
