// The dense solver behind MA27's interface (dense_ma27.h) against Eigen on random symmetric indefinite
// matrices: solutions, the number of negative eigenvalues Ipopt reads for the inertia (INFO(15)), and MA27's
// error codes, driven the way Ipopt's Ma27TSolverInterface drives MA27.

#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "dexsynth/solver/dense_ma27.h"

namespace {

struct Triplets {
  std::vector<int> irn, icn;  // 1-based
  std::vector<double> values;
};

// Lower-triangle entries of `matrix`, as Ipopt hands them over; `split` cuts each off-diagonal entry in two
// duplicates, one of them in the upper triangle (MA27 sums duplicates and reads either triangle).
Triplets triplets_of(const Eigen::MatrixXd& matrix, bool split = false) {
  Triplets t;
  for (int j = 0; j < matrix.cols(); ++j)
    for (int i = j; i < matrix.rows(); ++i) {
      if (matrix(i, j) == 0.0 && i != j) continue;
      if (split && i != j) {
        t.irn.push_back(i + 1), t.icn.push_back(j + 1), t.values.push_back(0.25 * matrix(i, j));
        t.irn.push_back(j + 1), t.icn.push_back(i + 1), t.values.push_back(0.75 * matrix(i, j));
      } else {
        t.irn.push_back(i + 1), t.icn.push_back(j + 1), t.values.push_back(matrix(i, j));
      }
    }
  return t;
}

struct Factorization {
  int n = 0, nz = 0, la = 0, liw = 0, nsteps = 0, maxfrt = 0;
  int icntl[30];
  double cntl[5];
  int info[20];
  std::vector<double> a;
  std::vector<int> iw, ikeep;
};

// MA27AD, then MA27BD with the workspace sizes MA27AD recommends (times `factor`, as Ipopt's
// ma27_la_init_factor and ma27_liw_init_factor do).
Factorization factorize(const Triplets& t, int n, double factor = 1.0) {
  Factorization f;
  f.n = n, f.nz = static_cast<int>(t.values.size());
  dexsynth_ma27id(f.icntl, f.cntl);
  f.ikeep.resize(3 * n);
  std::vector<int> iw1(2 * n), iw(2 * (2 * f.nz + 3 * n + 1));
  int liw = static_cast<int>(iw.size()), iflag = 0;
  double ops = 0;
  dexsynth_ma27ad(&f.n, &f.nz, t.irn.data(), t.icn.data(), iw.data(), &liw, f.ikeep.data(), iw1.data(),
                  &f.nsteps, &iflag, f.icntl, f.cntl, f.info, &ops);
  EXPECT_EQ(f.info[0], 0);
  f.la = std::max(f.nz, static_cast<int>(factor * f.info[4]));
  f.liw = static_cast<int>(factor * f.info[5]);
  f.a.assign(f.la, 0.0);
  std::copy(t.values.begin(), t.values.end(), f.a.begin());
  f.iw.assign(f.liw, -7);  // Ipopt gives MA27BD a fresh, uninitialised IW
  dexsynth_ma27bd(&f.n, &f.nz, t.irn.data(), t.icn.data(), f.a.data(), &f.la, f.iw.data(), &f.liw,
                  f.ikeep.data(), &f.nsteps, &f.maxfrt, iw1.data(), f.icntl, f.cntl, f.info);
  return f;
}

Eigen::VectorXd solve(Factorization& f, const Eigen::VectorXd& rhs) {
  Eigen::VectorXd x = rhs;
  std::vector<double> w(f.maxfrt);
  std::vector<int> iw1(f.nsteps);
  dexsynth_ma27cd(&f.n, f.a.data(), &f.la, f.iw.data(), &f.liw, w.data(), &f.maxfrt, x.data(), iw1.data(),
                  &f.nsteps, f.icntl, f.cntl);
  return x;
}

int negative_eigenvalues(const Eigen::MatrixXd& matrix) {
  const Eigen::VectorXd eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(matrix).eigenvalues();
  return static_cast<int>((eigenvalues.array() < 0).count());
}

// A random symmetric matrix Q diag(lambda) Q^T with `negative` negative eigenvalues, all of modulus in
// [0.1, 10] (condition number at most 100).
Eigen::MatrixXd random_indefinite(int n, int negative, std::mt19937& random) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> modulus(0.1, 10.0);
  Eigen::MatrixXd g(n, n);
  for (int i = 0; i < g.size(); ++i) g.data()[i] = normal(random);
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(g).householderQ();
  Eigen::VectorXd lambda(n);
  for (int i = 0; i < n; ++i) lambda[i] = (i < negative ? -1.0 : 1.0) * modulus(random);
  return q * lambda.asDiagonal() * q.transpose();
}

// An interior-point KKT matrix [H + Sigma, J^T; J, 0]: H positive definite, J of full row rank, so its
// inertia is (n, m, 0).
Eigen::MatrixXd random_kkt(int n, int m, std::mt19937& random) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd b(n, n), j(m, n);
  for (int i = 0; i < b.size(); ++i) b.data()[i] = normal(random);
  for (int i = 0; i < j.size(); ++i) j.data()[i] = normal(random);
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
  kkt.topLeftCorner(n, n) = b * b.transpose() + Eigen::MatrixXd::Identity(n, n);
  kkt.bottomLeftCorner(m, n) = j;
  kkt.topRightCorner(n, m) = j.transpose();
  return kkt;
}

double relative_error(const Eigen::MatrixXd& matrix, const Eigen::VectorXd& x, const Eigen::VectorXd& rhs) {
  return (matrix * x - rhs).norm() / (matrix.norm() * x.norm() + rhs.norm());
}

TEST(DenseMa27, SolvesRandomIndefiniteSystemsWithTheirInertia) {
  std::mt19937 random(7);
  std::normal_distribution<double> normal;
  int two_by_two = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + trial % 40;
    const int negative = static_cast<int>(random() % (n + 1));
    const Eigen::MatrixXd matrix = random_indefinite(n, negative, random);
    SCOPED_TRACE("n=" + std::to_string(n) + " negative=" + std::to_string(negative));
    Factorization f = factorize(triplets_of(matrix, trial % 2 == 1), n);
    ASSERT_EQ(f.info[0], 0);
    two_by_two += f.info[13];
    EXPECT_EQ(f.info[14], negative);
    EXPECT_EQ(f.info[14], negative_eigenvalues(matrix));
    Eigen::VectorXd rhs(n);
    for (int i = 0; i < n; ++i) rhs[i] = normal(random);
    const Eigen::VectorXd x = solve(f, rhs);
    EXPECT_LT(relative_error(matrix, x, rhs), 1e-13);
    EXPECT_LT((x - matrix.fullPivLu().solve(rhs)).norm(), 1e-10 * (1 + x.norm()));
    // Solving twice with the same factors gives the same bits (the factors are not changed by a solve).
    EXPECT_EQ(solve(f, rhs), x);
  }
  EXPECT_GT(two_by_two, 100);  // both kinds of pivot were exercised
}

TEST(DenseMa27, KktMatricesHaveInertiaNM) {
  std::mt19937 random(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 5 + trial % 30, m = 1 + trial % 6;
    Eigen::MatrixXd kkt = random_kkt(n, m, random);
    if (trial % 2) {
      // A weak Hessian and the zero block first: no 1x1 pivot passes Bunch-Kaufman's test, 2x2 blocks do.
      kkt.topLeftCorner(n, n) = 1e-2 * Eigen::MatrixXd::Identity(n, n);
      Eigen::VectorXi order(n + m);
      for (int i = 0; i < n + m; ++i) order[i] = (i + n) % (n + m);
      const Eigen::PermutationMatrix<Eigen::Dynamic> p(order);
      kkt = p.transpose() * kkt * p;
    }
    Factorization f = factorize(triplets_of(kkt), n + m, 5.0);
    ASSERT_EQ(f.info[0], 0);
    EXPECT_EQ(f.info[14], m);
    if (trial % 2) EXPECT_GT(f.info[13], 0) << "2x2 pivots expected";
    Eigen::VectorXd rhs(n + m);
    for (int i = 0; i < n + m; ++i) rhs[i] = normal(random);
    EXPECT_LT(relative_error(kkt, solve(f, rhs), rhs), 1e-12);
  }
}

TEST(DenseMa27, ClosedForms) {
  // [[0, 1], [1, 0]]: eigenvalues -1 and 1, inverse itself.
  Eigen::MatrixXd swap(2, 2);
  swap << 0, 1, 1, 0;
  Factorization f = factorize(triplets_of(swap), 2);
  ASSERT_EQ(f.info[0], 0);
  EXPECT_EQ(f.info[14], 1);
  EXPECT_EQ(solve(f, Eigen::Vector2d(3, 5)), Eigen::VectorXd(Eigen::Vector2d(5, 3)));
  // diag(2, -4, 8): x = b ./ d exactly.
  const Eigen::MatrixXd diagonal = Eigen::Vector3d(2, -4, 8).asDiagonal();
  f = factorize(triplets_of(diagonal), 3);
  EXPECT_EQ(f.info[14], 1);
  EXPECT_EQ(solve(f, Eigen::Vector3d(1, 1, 1)), Eigen::VectorXd(Eigen::Vector3d(0.5, -0.25, 0.125)));
}

// As in MA27 (CNTL(3) = 0), a pivot is zero when it is exactly zero: here rows and columns that are zero, and
// a repeated row whose elimination is exact; the rank is the order less those.
TEST(DenseMa27, ReportsSingularMatricesWithTheirRank) {
  std::mt19937 random(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 6 + trial, zeros = 1 + trial % 3;
    const Eigen::MatrixXd regular = random_indefinite(n - zeros, (n - zeros) / 2, random);
    Eigen::MatrixXd singular = Eigen::MatrixXd::Zero(n, n);
    std::vector<int> kept;
    for (int i = 0; i < n; ++i)
      if (i % 2 == 0 || i > 2 * zeros - 1) kept.push_back(i);  // rows 1, 3, .. 2 zeros - 1 are zero
    for (size_t i = 0; i < kept.size(); ++i)
      for (size_t j = 0; j < kept.size(); ++j) singular(kept[i], kept[j]) = regular(i, j);
    const int rank = static_cast<int>(kept.size());
    const Factorization f = factorize(triplets_of(singular), n);
    EXPECT_EQ(f.info[0], 3) << "n=" << n;  // MA27's warning: rank deficient (Ipopt: SYMSOLVER_SINGULAR)
    EXPECT_EQ(f.info[1], rank) << "n=" << n;
    EXPECT_EQ(f.info[14], negative_eigenvalues(regular)) << "n=" << n;
  }
  Eigen::Matrix3d repeated;  // rows 1 and 2 equal: rank 2
  repeated << 4, 2, 2, 2, 3, 3, 2, 3, 3;
  const Factorization twice = factorize(triplets_of(repeated), 3);
  EXPECT_EQ(twice.info[0], 3);
  EXPECT_EQ(twice.info[1], 2);
  // The zero matrix, given as explicit zeros on the diagonal.
  const Factorization zero = factorize(triplets_of(Eigen::MatrixXd::Zero(4, 4)), 4);
  EXPECT_EQ(zero.info[0], 3);
  EXPECT_EQ(zero.info[1], 0);
}

TEST(DenseMa27, WorkspaceTooSmallAndBadSizesAreMa27Errors) {
  std::mt19937 random(5);
  const Triplets t = triplets_of(random_indefinite(10, 3, random));
  Factorization f = factorize(t, 10);
  ASSERT_EQ(f.info[0], 0);
  const int la_needed = f.la, liw_needed = f.liw;
  int n = 10, nz = static_cast<int>(t.values.size()), nsteps = 0, maxfrt = 0, info[20];
  std::vector<int> iw1(20);
  std::vector<double> a(la_needed - 1);
  std::copy(t.values.begin(), t.values.end(), a.begin());
  std::vector<int> iw(liw_needed);
  int la = la_needed - 1, liw = liw_needed;
  dexsynth_ma27bd(&n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, f.ikeep.data(),
                  &nsteps, &maxfrt, iw1.data(), f.icntl, f.cntl, info);
  EXPECT_EQ(info[0], -4);
  EXPECT_EQ(info[1], la_needed);
  a.resize(la_needed), la = la_needed, liw = liw_needed - 1;
  dexsynth_ma27bd(&n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, f.ikeep.data(),
                  &nsteps, &maxfrt, iw1.data(), f.icntl, f.cntl, info);
  EXPECT_EQ(info[0], -3);
  EXPECT_EQ(info[1], liw_needed);
  // N < 1 and NZ < 0 in the analysis; an entry outside 1..N is a warning (and is ignored).
  int bad_n = 0, iflag = 0;
  double ops;
  dexsynth_ma27ad(&bad_n, &nz, t.irn.data(), t.icn.data(), iw.data(), &liw, f.ikeep.data(), iw1.data(),
                  &nsteps, &iflag, f.icntl, f.cntl, info, &ops);
  EXPECT_EQ(info[0], -1);
  int bad_nz = -1;
  dexsynth_ma27ad(&n, &bad_nz, t.irn.data(), t.icn.data(), iw.data(), &liw, f.ikeep.data(), iw1.data(),
                  &nsteps, &iflag, f.icntl, f.cntl, info, &ops);
  EXPECT_EQ(info[0], -2);
  Triplets outside = t;
  outside.irn.push_back(11), outside.icn.push_back(1), outside.values.push_back(1.0);
  int nz_outside = nz + 1;
  dexsynth_ma27ad(&n, &nz_outside, outside.irn.data(), outside.icn.data(), iw.data(), &liw, f.ikeep.data(),
                  iw1.data(), &nsteps, &iflag, f.icntl, f.cntl, info, &ops);
  EXPECT_EQ(info[0], 1);
  EXPECT_EQ(info[1], 1);
}

TEST(DenseMa27, ConcurrentFactorizationsGiveTheSameBits) {
  std::mt19937 random(13);
  std::vector<Eigen::MatrixXd> matrices;
  std::vector<Eigen::VectorXd> expected;
  for (int i = 0; i < 16; ++i) {
    matrices.push_back(random_kkt(25, 3, random));
    Factorization f = factorize(triplets_of(matrices.back()), 28);
    expected.push_back(solve(f, Eigen::VectorXd::Ones(28)));
  }
  std::vector<int> mismatches(2, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      for (int round = 0; round < 200; ++round) {
        const int i = (round + 7 * t) % 16;
        Factorization f = factorize(triplets_of(matrices[i]), 28);
        if (solve(f, Eigen::VectorXd::Ones(28)) != expected[i]) ++mismatches[t];
      }
    });
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches[0] + mismatches[1], 0);
}

}  // namespace
