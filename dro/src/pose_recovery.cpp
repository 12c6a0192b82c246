#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/solver/problem.h"
#include "dexsynth/solver/solvers.h"

namespace dexsynth::dro {
namespace {

std::vector<int> all_rows(const HandModel& hand, const std::vector<int>& rows) {
  if (!rows.empty()) return rows;
  std::vector<int> every(hand.point_cloud().size());
  for (size_t i = 0; i < every.size(); ++i) every[i] = static_cast<int>(i);
  return every;
}

/// Weighted Kabsch: the rotation and translation minimising sum w_k |R x_k + t - y_k|^2, det R = +1.
/// `determined` is false for fewer than 3 points or collinear ones (the rotation about their line is free).
Eigen::Isometry3d kabsch(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector3d>& y,
                         const std::vector<double>& w, bool* determined) {
  double total = 0.0;
  Eigen::Vector3d x_mean = Eigen::Vector3d::Zero(), y_mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < x.size(); ++k) {
    total += w[k];
    x_mean += w[k] * x[k];
    y_mean += w[k] * y[k];
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (total <= 0.0) {
    *determined = false;
    return X;
  }
  x_mean /= total;
  y_mean /= total;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero(), Cx = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < x.size(); ++k) {
    H.noalias() += w[k] * (x[k] - x_mean) * (y[k] - y_mean).transpose();
    Cx.noalias() += w[k] * (x[k] - x_mean) * (x[k] - x_mean).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> spread(Cx);
  const Eigen::Vector3d s = spread.singularValues();
  // Collinear (or one point): the second principal spread vanishes next to the first.
  *determined = x.size() >= 3 && s[0] > 0.0 && s[1] > 1e-8 * s[0] && s[1] > 1e-16;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  // A reflection (det -1) is the best orthogonal fit of noisy near-planar points: flip the weakest axis.
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  X.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  X.translation() = y_mean - X.linear() * x_mean;
  return X;
}

struct IkTarget {
  LinkPoint point;
  Eigen::Vector3d p_W;
};

}  // namespace

std::vector<LinkFit> fit_link_poses(const HandModel& hand, const Points3& points_W,
                                    const std::vector<int>& rows_in, bool robust) {
  const std::vector<int> rows = all_rows(hand, rows_in);
  require_input(points_W.rows() == static_cast<Eigen::Index>(rows.size()),
                "pose recovery: " + std::to_string(points_W.rows()) + " points for " +
                    std::to_string(rows.size()) + " robot rows");
  const HandPointCloud& cloud = hand.point_cloud();
  std::map<int, std::vector<int>> by_link;  // link -> positions in `rows`
  for (size_t i = 0; i < rows.size(); ++i) by_link[cloud.link[rows[i]]].push_back(static_cast<int>(i));
  std::vector<LinkFit> fits;
  for (const auto& [link, members] : by_link) {
    std::vector<Eigen::Vector3d> x, y;
    for (int i : members) {
      x.push_back(cloud.p_L.row(rows[i]).transpose());
      y.push_back(points_W.row(i).transpose());
    }
    std::vector<double> w(x.size(), 1.0);
    LinkFit fit;
    fit.link = link;
    fit.num_points = static_cast<int>(x.size());
    fit.X_WL = kabsch(x, y, w, &fit.determined);
    if (robust && fit.determined && x.size() > 3) {
      // IRLS with Cauchy weights: the scale is the residuals' robust spread (1.4826 x median), floored so
      // exact data keeps every point at weight 1.
      std::vector<double> residual(x.size());
      for (int iteration = 0; iteration < 10; ++iteration) {
        for (size_t k = 0; k < x.size(); ++k) residual[k] = (fit.X_WL * x[k] - y[k]).norm();
        std::vector<double> sorted = residual;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        const double c = 2.385 * std::max(1.4826 * sorted[sorted.size() / 2], 5e-4);
        for (size_t k = 0; k < x.size(); ++k) w[k] = 1.0 / (1.0 + (residual[k] / c) * (residual[k] / c));
        bool determined = false;
        const Eigen::Isometry3d next = kabsch(x, y, w, &determined);
        if (!determined) break;
        const double change = (next.translation() - fit.X_WL.translation()).norm() +
                              (next.linear() - fit.X_WL.linear()).norm() * 0.05;
        fit.X_WL = next;
        if (change < 1e-12) break;
      }
    }
    double sum = 0.0;
    for (size_t k = 0; k < x.size(); ++k) sum += (fit.X_WL * x[k] - y[k]).squaredNorm();
    fit.rms = std::sqrt(sum / static_cast<double>(x.size()));
    fits.push_back(fit);
  }
  return fits;
}

TargetPointTerm::TargetPointTerm(std::vector<LinkPoint> points, Points3 targets_W)
    : points_(std::move(points)), targets_W_(std::move(targets_W)) {
  require_input(static_cast<Eigen::Index>(points_.size()) == targets_W_.rows(),
                "target points: " + std::to_string(points_.size()) + " points for " +
                    std::to_string(targets_W_.rows()) + " targets");
  require_input(targets_W_.allFinite(), "target points: a target is NaN or infinite");
  scale_ = points_.empty() ? 1.0 : 1.0 / std::sqrt(static_cast<double>(points_.size()));
}

void TargetPointTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                               Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  Eigen::Matrix3Xd J;
  for (size_t k = 0; k < points_.size(); ++k) {
    const LinkPoint& point = points_[k];
    r.segment<3>(3 * k) = scale_ * (input.data.X_WL[point.link] * point.p_L - targets_W_.row(k).transpose());
    if (!jacobian) continue;
    point_jacobian(input.hand, input.data, point.link, point.p_L, J);
    jacobian->middleRows<3>(3 * k) = scale_ * J;
  }
}

Recovery recover_pose(const HandModel& hand, const Points3& points_W, const std::vector<int>& rows_in,
                      const RecoveryOptions& options, const SynthesisOptions& solver_options) {
  const std::vector<int> rows = all_rows(hand, rows_in);
  require_input(points_W.allFinite(), "pose recovery: a recovered robot point is NaN or infinite");
  require_input(options.max_iterations >= 0 && options.max_step > 0,
                "pose recovery: max_iterations must be >= 0 and max_step > 0");
  const HandPointCloud& cloud = hand.point_cloud();
  Recovery recovery;
  recovery.points_W = points_W;
  recovery.links = fit_link_poses(hand, points_W, rows, options.robust_fit);
  std::map<int, const LinkFit*> fit_of;
  double link_sum = 0.0;
  int link_count = 0;
  for (const LinkFit& fit : recovery.links) {
    fit_of[fit.link] = &fit;
    link_sum += fit.rms * fit.rms * fit.num_points;
    link_count += fit.num_points;
  }
  recovery.link_rms = link_count > 0 ? std::sqrt(link_sum / link_count) : 0.0;
  auto determined = [&](int link) -> const LinkFit* {
    const auto found = fit_of.find(link);
    return found != fit_of.end() && found->second->determined ? found->second : nullptr;
  };

  // Start: the base from the base link's fit, or (no points on it) the whole canonical cloud's; then each
  // joint from the relative rotation (prismatic: offset) of its link's fit against its parent as posed.
  Eigen::VectorXd q_full = hand.canonical_full_configuration();
  const Eigen::VectorXd lower = hand.full_lower(), upper = hand.full_upper();
  HandData data(hand);
  Eigen::Isometry3d X_WB;
  if (const LinkFit* base = determined(hand.base_link())) {
    X_WB = base->X_WL;
  } else {
    forward_kinematics(hand, data, q_full);  // virtual joints 0: world = base frame
    std::vector<Eigen::Vector3d> x, y;
    for (size_t i = 0; i < rows.size(); ++i) {
      x.push_back(data.X_WL[cloud.link[rows[i]]] * cloud.p_L.row(rows[i]).transpose());
      y.push_back(points_W.row(i).transpose());
    }
    bool whole_determined = false;
    X_WB = kabsch(x, y, std::vector<double>(x.size(), 1.0), &whole_determined);
  }
  q_full.head<3>() = X_WB.translation();
  q_full.segment<3>(3) = X_WB.linear().eulerAngles(0, 1, 2);
  for (int link = 0; link < hand.num_links(); ++link) {
    const Link& child = hand.link(link);
    if (child.joint.is_virtual || !child.joint.is_movable() || child.parent < 0) continue;
    const LinkFit* fit = determined(link);
    if (!fit) continue;
    forward_kinematics(hand, data, q_full);
    const Eigen::Isometry3d X_WJ = data.X_WL[child.parent] * child.joint.X_PJ;  // joint frame at zero
    const Eigen::Vector3d& a = child.joint.axis_J;
    double value;
    if (child.joint.type == JointType::kPrismatic) {
      value = a.dot(X_WJ.inverse() * fit->X_WL.translation());
    } else {
      // R = Rot(a, theta): a . vee(R - R^T) / 2 = sin, (tr R - a^T R a) / 2 = cos; the projection of any
      // rotation onto rotations about a.
      const Eigen::Matrix3d R = X_WJ.linear().transpose() * fit->X_WL.linear();
      const Eigen::Vector3d vee(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
      value = std::atan2(0.5 * a.dot(vee), 0.5 * (R.trace() - a.dot(R * a)));
    }
    const int index = child.joint.full_index;
    q_full[index] = std::clamp(value, lower[index], upper[index]);
  }
  Eigen::VectorXd q = hand.independent_from_full(q_full);
  const Eigen::VectorXd q_lower = hand.independent_lower(), q_upper = hand.independent_upper();
  q = q.cwiseMax(q_lower).cwiseMin(q_upper);

  // Targets.
  std::vector<IkTarget> targets;
  if (options.targets == IkTargets::kPoints) {
    for (size_t i = 0; i < rows.size(); ++i)
      targets.push_back(
          {{cloud.link[rows[i]], cloud.p_L.row(rows[i]).transpose()}, points_W.row(i).transpose()});
  } else {
    for (const LinkFit& fit : recovery.links)
      if (fit.determined) targets.push_back({{fit.link, Eigen::Vector3d::Zero()}, fit.X_WL.translation()});
    for (const FingerTip& tip : hand.finger_tips())
      if (const LinkFit* fit = determined(tip.finger_link))
        targets.push_back({{tip.finger_link, tip.p_LT}, fit->X_WL * tip.p_LT});
    if (options.undetermined_link_points)
      for (size_t i = 0; i < rows.size(); ++i)
        if (!determined(cloud.link[rows[i]]))
          targets.push_back(
              {{cloud.link[rows[i]], cloud.p_L.row(rows[i]).transpose()}, points_W.row(i).transpose()});
  }
  require_input(!targets.empty(),
                "pose recovery: no link of hand '" + hand.name() + "' has recovered points");
  std::vector<LinkPoint> target_points;
  Points3 target_W(targets.size(), 3);
  for (size_t t = 0; t < targets.size(); ++t) {
    target_points.push_back(targets[t].point);
    target_W.row(t) = targets[t].p_W.transpose();
  }

  if (options.solver == IkSolver::kGaussNewton) {
    const int n = hand.num_independent();
    const int m = static_cast<int>(targets.size());
    Eigen::VectorXd e(3 * m);
    Eigen::MatrixXd J(3 * m, n);
    Eigen::Matrix3Xd J_point;
    recovery.ik_status = "max_iterations";
    int iteration = 0;
    for (; iteration < options.max_iterations; ++iteration) {
      forward_kinematics(hand, data, hand.full_from_independent(q));
      for (int t = 0; t < m; ++t) {
        const LinkPoint& point = targets[t].point;
        e.segment<3>(3 * t) = targets[t].p_W - data.X_WL[point.link] * point.p_L;
        point_jacobian(hand, data, point.link, point.p_L, J_point);
        J.middleRows<3>(3 * t) = J_point;
      }
      Eigen::MatrixXd H = J.transpose() * J;
      const double damping = options.damping * std::max(H.diagonal().maxCoeff(), 1e-300);
      H.diagonal().array() += damping;
      Eigen::VectorXd step = H.ldlt().solve(J.transpose() * e);
      if (!step.allFinite()) {
        recovery.ik_status = "singular";
        break;
      }
      // The seed's step limit; scaling the whole step (not clipping each entry) keeps its direction.
      const double largest = step.cwiseAbs().maxCoeff();
      if (largest > options.max_step) step *= options.max_step / largest;
      q = (q + step).cwiseMax(q_lower).cwiseMin(q_upper);
      if (largest < options.tolerance) {
        recovery.ik_status = "converged";
        ++iteration;
        break;
      }
    }
    recovery.ik_iterations = iteration;
  } else {
    // The same residual (TargetPointTerm: scaled by 1 / sqrt(m), the same minimiser) through the adapters.
    const SphereField unused_object(Eigen::Vector3d::Zero(), 1.0);
    GraspEnergy energy(hand, unused_object);
    energy.add(std::make_shared<TargetPointTerm>(target_points, target_W), 1.0);
    const GraspProblem problem(energy, {});
    SolveSummary summary;
    if (options.solver == IkSolver::kIpopt) {
      IpoptOptions ipopt = solver_options.ipopt;
      ipopt.max_iterations = options.max_iterations;
      ipopt.tolerance = 1e-14;
      ipopt.stagnation_tolerance = 1e-14;
      summary = solve_with_ipopt(problem, q, ipopt).summary;
    } else {
      NloptOptions nlopt = solver_options.nlopt;
      nlopt.relative_f_tolerance = 1e-14;
      nlopt.relative_x_tolerance = 1e-12;
      summary = solve_with_nlopt(problem, q, nlopt);
    }
    recovery.ik_status = summary.solver + ":" + summary.status;
    recovery.ik_iterations = summary.iterations;
    if (summary.q.size() == q.size() && summary.q.allFinite()) q = summary.q;
  }

  recovery.q_full = hand.full_from_independent(q);
  forward_kinematics(hand, data, recovery.q_full);
  double ik_sum = 0.0;
  for (const IkTarget& target : targets)
    ik_sum += (data.X_WL[target.point.link] * target.point.p_L - target.p_W).squaredNorm();
  recovery.ik_rms = std::sqrt(ik_sum / static_cast<double>(targets.size()));
  const Points3 posed = posed_point_cloud(hand, data);
  double cloud_sum = 0.0;
  for (size_t i = 0; i < rows.size(); ++i) cloud_sum += (posed.row(rows[i]) - points_W.row(i)).squaredNorm();
  recovery.cloud_rms = std::sqrt(cloud_sum / static_cast<double>(rows.size()));
  return recovery;
}

}  // namespace dexsynth::dro
