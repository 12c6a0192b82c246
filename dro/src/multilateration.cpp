#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"

namespace dexsynth::dro {

const char* to_string(Multilateration method) {
  return method == Multilateration::kClosedForm ? "closed-form" : "robust";
}

namespace {

// The seed's closed form: |p - o_j|^2 = d_j^2 minus the first equation gives (o_j - o_0) . p = ... for
// j >= 1, one 3-column least squares shared by every row. Coordinates relative to o_0 keep the squares
// small (the same solution, better rounding).
Points3 closed_form(const Eigen::MatrixXd& distances, const Points3& object_W) {
  const Eigen::Index n = distances.rows(), m = object_W.rows();
  const Eigen::RowVector3d origin = object_W.row(0);
  Eigen::MatrixXd A(m - 1, 3);
  Eigen::VectorXd c(m - 1);
  for (Eigen::Index j = 1; j < m; ++j) {
    A.row(j - 1) = object_W.row(j) - origin;
    c[j - 1] = A.row(j - 1).squaredNorm();
  }
  // b_ij = (|o'_j|^2 - d_ij^2 + d_i0^2) / 2, one column per robot point.
  Eigen::MatrixXd B(m - 1, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d0 = distances(i, 0) * distances(i, 0);
    B.col(i) = 0.5 * (c - distances.row(i).tail(m - 1).transpose().cwiseAbs2()).array() + 0.5 * d0;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd P = qr.solve(B);  // 3 x n
  Points3 points = P.transpose();
  points.rowwise() += origin;
  return points;
}

}  // namespace

Points3 multilaterate(const Eigen::MatrixXd& distances, const Points3& object_W,
                      const MultilaterationOptions& options) {
  require_input(distances.cols() == object_W.rows() && object_W.rows() >= 4,
                "multilateration: distances has " + std::to_string(distances.cols()) + " columns for " +
                    std::to_string(object_W.rows()) + " object points (needs equal, >= 4)");
  Points3 points = closed_form(distances, object_W);
  if (options.method == Multilateration::kClosedForm) return points;
  require_input(options.nearest >= 4, "multilateration: nearest must be >= 4");
  require_input(options.weight_length > 0 && options.huber > 0,
                "multilateration: weight_length and huber must be > 0");

  // Robust: from the closed form (which also settles the mirror ambiguity of a near-planar patch), Gauss-
  // Newton on r_j = |p - o_j| - d_j over the k nearest object points, weights 1 / (d_j + L)^2 (near
  // distances say most about the point) times Huber's (a few wrong entries count little).
  const Eigen::Index m = object_W.rows();
  const int k = static_cast<int>(std::min<Eigen::Index>(options.nearest, m));
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> o(3 * k), d(k), base(k);
  for (Eigen::Index i = 0; i < distances.rows(); ++i) {
    if (k < m) {
      std::iota(order.begin(), order.end(), 0);
      std::nth_element(order.begin(), order.begin() + (k - 1), order.end(), [&](int a, int b) {
        return distances(i, a) < distances(i, b) || (distances(i, a) == distances(i, b) && a < b);
      });
    }
    for (int t = 0; t < k; ++t) {
      for (int c = 0; c < 3; ++c) o[3 * t + c] = object_W(order[t], c);
      d[t] = distances(i, order[t]);
      const double scale = d[t] + options.weight_length;
      base[t] = 1.0 / (scale * scale);
    }
    Eigen::Vector3d p = points.row(i).transpose();
    for (int iteration = 0; iteration < options.iterations; ++iteration) {
      // Plain loops: one pass over the object points per iteration (the hot loop of recovery).
      double h00 = 0, h01 = 0, h02 = 0, h11 = 0, h12 = 0, h22 = 0, g0 = 0, g1 = 0, g2 = 0;
      for (int t = 0; t < k; ++t) {
        const double x = p[0] - o[3 * t], y = p[1] - o[3 * t + 1], z = p[2] - o[3 * t + 2];
        const double length = std::max(std::sqrt(x * x + y * y + z * z), 1e-12);
        const double r = length - d[t];
        // Huber: weight 1 inside the threshold, threshold / |r| beyond it.
        const double w = base[t] * (std::abs(r) > options.huber ? options.huber / std::abs(r) : 1.0);
        const double inverse = 1.0 / length, ux = x * inverse, uy = y * inverse, uz = z * inverse;
        const double wx = w * ux, wy = w * uy, wz = w * uz;
        h00 += wx * ux;
        h01 += wx * uy;
        h02 += wx * uz;
        h11 += wy * uy;
        h12 += wy * uz;
        h22 += wz * uz;
        g0 += wx * r;
        g1 += wy * r;
        g2 += wz * r;
      }
      Eigen::Matrix3d H;
      H << h00, h01, h02, h01, h11, h12, h02, h12, h22;
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
      const Eigen::Vector3d step = ldlt.solve(-Eigen::Vector3d(g0, g1, g2));
      if (!step.allFinite()) break;
      p += step;
      if (step.norm() < options.tolerance) break;
    }
    points.row(i) = p.transpose();
  }
  return points;
}

}  // namespace dexsynth::dro
