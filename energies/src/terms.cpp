#include "dexsynth/energies/terms.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/energies/friction_cone.h"
#include "dexsynth/energies/nonnegative_least_squares.h"

namespace dexsynth {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

void ForceClosureTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  const Eigen::Vector3d com = input.object.centre_of_mass();
  const double inverse_scale = 1.0 / input.object.length_scale();
  r.setZero();
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WC;
  for (const LinkPoint& contact : input.contacts) {
    const Eigen::Vector3d x = input.data.X_WL[contact.link] * contact.p_L;
    Eigen::Vector3d gradient;
    Eigen::Matrix3d hessian;
    input.object.signed_distance(x, &gradient, jacobian ? &hessian : nullptr);
    const double gradient_norm = std::max(gradient.norm(), 1e-12);
    const Eigen::Vector3d c = -gradient / gradient_norm;  // inward unit normal
    const Eigen::Vector3d arm = (x - com) * inverse_scale;
    r.head<3>() += c;
    r.tail<3>() += arm.cross(c);
    if (!jacobian) continue;
    point_jacobian(input.hand, input.data, contact.link, contact.p_L, J_WC);
    // dc/dx = -(I - n n^T) H / |grad|, with n the outward unit normal (= -c).
    const Eigen::Matrix3d dc_dx =
        -(Eigen::Matrix3d::Identity() - c * c.transpose()) * hessian / gradient_norm;
    const Eigen::Matrix3Xd dc_dq = dc_dx * J_WC;
    jacobian->topRows<3>() += dc_dq;
    // d(arm x c) = darm x c + arm x dc = -[c]x darm + [arm]x dc.
    jacobian->bottomRows<3>() += -skew(c) * J_WC * inverse_scale + skew(arm) * dc_dq;
  }
}

ForceClosureRankTerm::ForceClosureRankTerm(double threshold) : threshold_(threshold) {
  require_input(
      std::isfinite(threshold) && threshold > 0.0,
      "force closure rank: the eigenvalue threshold must be positive, got " + std::to_string(threshold));
}

void ForceClosureRankTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                    Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  const Eigen::Vector3d com = input.object.centre_of_mass();
  const double inverse_scale = 1.0 / input.object.length_scale();
  std::vector<Eigen::Vector3d> arms;
  Eigen::Matrix<double, 6, 6> GGt = Eigen::Matrix<double, 6, 6>::Zero();
  for (const LinkPoint& contact : input.contacts) {
    const Eigen::Vector3d arm = (input.data.X_WL[contact.link] * contact.p_L - com) * inverse_scale;
    Eigen::Matrix<double, 6, 3> G_i;
    G_i << Eigen::Matrix3d::Identity(), skew(arm);
    GGt += G_i * G_i.transpose();
    arms.push_back(arm);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(GGt);
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WC;
  for (int k = 0; k < 6; ++k) {
    r[k] = std::max(threshold_ - eigen.eigenvalues()[k], 0.0);
    if (!jacobian || r[k] == 0.0) continue;
    // Hellmann-Feynman: d eig = v^T d(G G^T) v, and v^T G_i G_i^T v = |w_i|^2 with w_i = v_f + v_t x a_i,
    // so d eig / d a_i = 2 w_i^T [v_t]x; r_k = threshold - eig_k decreases by that.
    const Eigen::Vector3d v_force = eigen.eigenvectors().col(k).head<3>();
    const Eigen::Vector3d v_torque = eigen.eigenvectors().col(k).tail<3>();
    for (size_t i = 0; i < input.contacts.size(); ++i) {
      const Eigen::Vector3d w = v_force + v_torque.cross(arms[i]);
      point_jacobian(input.hand, input.data, input.contacts[i].link, input.contacts[i].p_L, J_WC);
      jacobian->row(k) -= 2.0 * inverse_scale * (w.transpose() * skew(v_torque)) * J_WC;
    }
  }
}

WrenchResistanceTerm::WrenchResistanceTerm(const Options& options) : options_(options) {
  require_input(std::isfinite(options.friction) && options.friction > 0.0 && options.friction <= 2.0,
                "wrench resistance: friction must be in (0, 2], got " + std::to_string(options.friction));
  require_input(std::isfinite(options.force_cost) && options.force_cost > 0.0,
                "wrench resistance: force_cost must be positive, got " + std::to_string(options.force_cost));
  require_input(std::isfinite(options.torque) && options.torque >= 0.0,
                "wrench resistance: torque must be >= 0, got " + std::to_string(options.torque));
}

void WrenchResistanceTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                    Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  constexpr int kEdges = kFrictionConeEdges;
  const Eigen::Vector3d com = input.object.centre_of_mass();
  const double inverse_scale = 1.0 / input.object.length_scale();
  const double mu = options_.friction;
  const double cost = options_.force_cost;
  const int n = static_cast<int>(input.contacts.size());
  const int m = kEdges * n;
  const int columns = input.hand.num_independent();
  WrenchMatrix G(6, m);
  // Per contact: the inward normal, the arm and, with the Jacobian, their derivatives (3 x columns each).
  std::vector<Eigen::Vector3d> normals(n), arms(n);
  std::vector<Eigen::Matrix3Xd> dc_dq(jacobian ? n : 0), darm_dq(jacobian ? n : 0);
  Eigen::Matrix3Xd J_WC;
  for (int i = 0; i < n; ++i) {
    const LinkPoint& contact = input.contacts[i];
    const Eigen::Vector3d x = input.data.X_WL[contact.link] * contact.p_L;
    Eigen::Vector3d gradient;
    Eigen::Matrix3d hessian;
    input.object.signed_distance(x, &gradient, jacobian ? &hessian : nullptr);
    const double gradient_norm = std::max(gradient.norm(), 1e-12);
    const Eigen::Vector3d c = -gradient / gradient_norm;
    normals[i] = c;
    arms[i] = (x - com) * inverse_scale;
    if (jacobian) {
      point_jacobian(input.hand, input.data, contact.link, contact.p_L, J_WC);
      dc_dq[i] = -(Eigen::Matrix3d::Identity() - c * c.transpose()) * hessian / gradient_norm * J_WC;
      darm_dq[i] = J_WC * inverse_scale;
    }
    set_friction_cone_wrenches(G, i, c, arms[i], mu);
  }
  // dW_j (6 x columns, stacked) of the columns some target's forces use, made when first needed.
  Eigen::MatrixXd dW(jacobian ? 6 * m : 0, columns);
  std::vector<bool> have_dW(jacobian ? m : 0, false);
  const auto column_jacobian = [&](int j) {
    if (!have_dW[j]) {
      const int i = j / kEdges, e = j % kEdges;
      const Eigen::Vector3d d = friction_cone_direction(e);
      const Eigen::Vector3d& c = normals[i];
      const Eigen::Vector3d edge = G.col(j).head<3>();
      const Eigen::Matrix3d dedge_dc =
          Eigen::Matrix3d::Identity() - mu * (c.dot(d) * Eigen::Matrix3d::Identity() + c * d.transpose());
      const Eigen::Matrix3Xd dedge_dq = dedge_dc * dc_dq[i];
      dW.middleRows<3>(6 * j) = dedge_dq;
      dW.middleRows<3>(6 * j + 3) = -skew(edge) * darm_dq[i] + skew(arms[i]) * dedge_dq;
      have_dW[j] = true;
    }
    return dW.middleRows<6>(6 * j);
  };
  const double sqrt_cost = std::sqrt(cost);
  if (jacobian) jacobian->setZero();
  for (int k = 0; k < num_targets(); ++k) {
    Wrench target = Wrench::Zero();
    target[k % 6 / 2 + (k >= 6 ? 3 : 0)] = (k % 2 == 0 ? 1.0 : -1.0) * (k >= 6 ? options_.torque : 1.0);
    const NonnegativeLeastSquaresResult forces = solve_nonnegative_least_squares(G, target, cost);
    r.segment<6>(7 * k) = G * forces.x - target;
    r[7 * k + 6] = sqrt_cost * forces.x.norm();
    if (!jacobian) continue;
    // The forces held at lambda*: E_k is a minimum over lambda, so its gradient is that of
    // ||G lambda - w||^2 at fixed lambda (envelope theorem), and these rows give it exactly through J^T r.
    // The force row has no q at fixed lambda.
    for (int j : forces.free) jacobian->middleRows<6>(7 * k) += forces.x[j] * column_jacobian(j);
  }
}

void ContactDistanceTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                   Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  Eigen::Matrix3Xd J_WC;
  for (size_t i = 0; i < input.contacts.size(); ++i) {
    const LinkPoint& contact = input.contacts[i];
    const Eigen::Vector3d x = input.data.X_WL[contact.link] * contact.p_L;
    Eigen::Vector3d gradient;
    r[i] = input.object.signed_distance(x, &gradient, nullptr);
    if (!jacobian) continue;
    point_jacobian(input.hand, input.data, contact.link, contact.p_L, J_WC);
    jacobian->row(i) = gradient.transpose() * J_WC;
  }
}

std::unique_ptr<HandPenetrationTerm> HandPenetrationTerm::from_point_cloud(const HandModel& hand,
                                                                           double margin) {
  std::vector<LinkPoint> probes;
  const HandPointCloud& cloud = hand.point_cloud();
  for (int k = 0; k < cloud.size(); ++k) probes.push_back({cloud.link[k], cloud.p_L.row(k).transpose()});
  return std::make_unique<HandPenetrationTerm>(std::move(probes), margin);
}

void HandPenetrationTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                   Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WP;
  for (size_t k = 0; k < probes_.size(); ++k) {
    const Eigen::Vector3d p = input.data.X_WL[probes_[k].link] * probes_[k].p_L;
    Eigen::Vector3d gradient;
    const double depth = margin_ - input.object.signed_distance(p, jacobian ? &gradient : nullptr, nullptr);
    r[k] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    point_jacobian(input.hand, input.data, probes_[k].link, probes_[k].p_L, J_WP);
    jacobian->row(k) = -gradient.transpose() * J_WP;
  }
}

void JointLimitTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                              Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  const Eigen::VectorXd lower = input.hand.independent_lower(), upper = input.hand.independent_upper();
  if (jacobian) jacobian->setZero();
  for (int i = 0; i < input.hand.num_independent(); ++i) {
    const double q = input.q[i];
    r[i] = q < lower[i] ? lower[i] - q : (q > upper[i] ? q - upper[i] : 0.0);
    if (jacobian) (*jacobian)(i, i) = q < lower[i] ? -1.0 : (q > upper[i] ? 1.0 : 0.0);
  }
}

PalmOrientationTerm::PalmOrientationTerm(const PalmFrame& palm, const Eigen::Vector3d& direction_W,
                                         double cone_half_angle)
    : palm_link_(palm.link),
      approach_P_(palm.approach_P.normalized()),
      direction_W_(direction_W.normalized()),
      cos_half_angle_(std::cos(cone_half_angle)) {
  require_input(direction_W.allFinite() && direction_W.norm() > 1e-9,
                "palm direction must be a non-zero vector");
  require_input(cone_half_angle >= 0 && cone_half_angle <= M_PI, "palm cone half-angle must be in [0, pi]");
}

void PalmOrientationTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                   Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  const Eigen::Vector3d a_W = input.data.X_WL[palm_link_].linear() * approach_P_;
  const double violation = cos_half_angle_ - a_W.dot(direction_W_);
  r[0] = std::max(violation, 0.0);
  if (!jacobian) return;
  jacobian->setZero();
  if (violation <= 0.0) return;
  Eigen::Matrix3Xd Jw_WP;
  rotational_jacobian(input.hand, input.data, palm_link_, Jw_WP);
  // da/dt = w x a, so d(-a.d)/dq = -d . (w x a) = -(a x d) . w.
  jacobian->row(0) = -a_W.cross(direction_W_).transpose() * Jw_WP;
}

TablePlaneTerm::TablePlaneTerm(std::vector<LinkPoint> probes, const Eigen::Vector3d& normal_W, double offset)
    : probes_(std::move(probes)), normal_W_(normal_W.normalized()), offset_(offset) {
  require_input(normal_W.allFinite() && normal_W.norm() > 1e-9, "table normal must be a non-zero vector");
  require_input(std::isfinite(offset), "table offset must be finite");
}

void TablePlaneTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                              Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WP;
  for (size_t k = 0; k < probes_.size(); ++k) {
    const Eigen::Vector3d p = input.data.X_WL[probes_[k].link] * probes_[k].p_L;
    const double depth = offset_ - normal_W_.dot(p);
    r[k] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    point_jacobian(input.hand, input.data, probes_[k].link, probes_[k].p_L, J_WP);
    jacobian->row(k) = -normal_W_.transpose() * J_WP;
  }
}

namespace {

/// The hand at q = 0 clamped into the limits (fingers straight in most URDFs) blended towards the middle
/// of every range by `towards_middle`, in the palm link's frame: each fingertip, and the base of its finger.
struct FingerPoses {
  std::vector<Eigen::Vector3d> tip_P, root_P;
};
FingerPoses finger_poses(const HandModel& hand, int palm_link, double towards_middle) {
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.num_independent());
  for (int i = HandModel::kNumVirtual; i < q.size(); ++i)
    if (std::isfinite(lower[i]) && std::isfinite(upper[i]))
      q[i] = (1 - towards_middle) * std::clamp(0.0, lower[i], upper[i]) +
             towards_middle * 0.5 * (lower[i] + upper[i]);
  HandData data(hand);
  forward_kinematics(hand, data, hand.full_from_independent(q));
  const Eigen::Isometry3d X_PW = data.X_WL[palm_link].inverse();
  FingerPoses poses;
  for (const FingerTip& tip : hand.finger_tips()) {
    int root = tip.finger_link;
    while (hand.link(root).parent >= 0 && hand.link(root).parent != palm_link) root = hand.link(root).parent;
    poses.tip_P.push_back(X_PW * data.X_WL[tip.tip_link].translation());
    poses.root_P.push_back(X_PW * data.X_WL[root].translation());
  }
  return poses;
}

/// When the straight fingers point in opposing directions (their unit directions average to less than
/// half a unit), the sum over fingers of each tip's motion from straight to mid-range, less its part along
/// its own finger. Otherwise nothing.
std::optional<Eigen::Vector3d> approach_from_opposed_fingers(const HandModel& hand, int palm_link) {
  if (hand.finger_tips().size() < 2) return std::nullopt;
  const FingerPoses straight = finger_poses(hand, palm_link, 0.0),
                    middle = finger_poses(hand, palm_link, 1.0);
  Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero(), approach = Eigen::Vector3d::Zero();
  for (size_t f = 0; f < straight.tip_P.size(); ++f) {
    const Eigen::Vector3d finger = straight.tip_P[f] - straight.root_P[f];
    if (finger.norm() < 1e-9) return std::nullopt;
    const Eigen::Vector3d along = finger.normalized();
    mean_direction += along / static_cast<double>(straight.tip_P.size());
    const Eigen::Vector3d motion = middle.tip_P[f] - straight.tip_P[f];
    approach += motion - motion.dot(along) * along;
  }
  if (mean_direction.norm() >= 0.5 || approach.norm() < 1e-9) return std::nullopt;
  return approach.normalized();
}

}  // namespace

PalmFrame estimate_palm_frame(const HandModel& hand) {
  PalmFrame palm;
  palm.link = hand.base_link();
  if (hand.finger_tips().empty()) return palm;
  // Lowest common ancestor of the finger links: intersect their root paths.
  auto path_to_root = [&](int link) {
    std::vector<int> path;
    for (; link >= 0; link = hand.link(link).parent) path.push_back(link);
    return std::vector<int>(path.rbegin(), path.rend());
  };
  std::vector<int> common = path_to_root(hand.finger_tips().front().finger_link);
  for (const FingerTip& tip : hand.finger_tips()) {
    const std::vector<int> path = path_to_root(tip.finger_link);
    size_t shared = 0;
    while (shared < common.size() && shared < path.size() && common[shared] == path[shared]) ++shared;
    common.resize(shared);
  }
  palm.link = common.empty() ? hand.base_link() : common.back();
  while (palm.link > hand.base_link() && !hand.link(palm.link).has_geometry())
    palm.link = hand.link(palm.link).parent;

  // Fingertip centroids at two flexions, in the palm frame.
  auto tip_centroid_P = [&](double upper_weight) {
    Eigen::VectorXd q(hand.num_independent());
    const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
    for (int i = 0; i < q.size(); ++i) {
      const bool limited = std::isfinite(lower[i]) && std::isfinite(upper[i]);
      q[i] = i < HandModel::kNumVirtual || !limited ? 0.0
                                                    : (1 - upper_weight) * lower[i] + upper_weight * upper[i];
    }
    HandData data(hand);
    forward_kinematics(hand, data, hand.full_from_independent(q));
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const FingerTip& tip : hand.finger_tips()) centroid += data.X_WL[tip.tip_link].translation();
    return Eigen::Vector3d(data.X_WL[palm.link].inverse() * (centroid / hand.finger_tips().size()));
  };
  const Eigen::Vector3d open = tip_centroid_P(0.25), flexed = tip_centroid_P(0.75);
  const Eigen::Vector3d motion = flexed - open;

  const HandPointCloud& cloud = hand.point_cloud();
  std::vector<Eigen::Vector3d> palm_points;
  for (int k = 0; k < cloud.size(); ++k)
    if (cloud.link[k] == palm.link) palm_points.push_back(cloud.p_L.row(k).transpose());
  for (const Eigen::Vector3d& p : palm_points) palm.centre_P += p;
  if (!palm_points.empty()) palm.centre_P /= static_cast<double>(palm_points.size());
  const Eigen::Vector3d along = open - palm.centre_P;
  if (along.norm() > 1e-9) palm.fingers_P = along.normalized();

  // Where the flexed fingertips are, seen from the palm centre: the side the hand closes towards.
  Eigen::Vector3d approach = flexed - palm.centre_P;
  if (approach.norm() < 1e-9) approach = motion;
  approach.normalize();
  // Less its part along the fingers, unless that is nearly all of it (fingers that close over the
  // palm's top, as Barrett's do).
  const Eigen::Vector3d across = approach - approach.dot(palm.fingers_P) * palm.fingers_P;
  if (across.norm() > 0.3) approach = across.normalized();
  if (palm_points.size() >= 10) {
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& p : palm_points)
      covariance += (p - palm.centre_P) * (p - palm.centre_P).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(covariance);
    const Eigen::Vector3d spread = principal.eigenvalues().cwiseMax(0).cwiseSqrt();  // ascending
    const Eigen::Vector3d thinnest = principal.eigenvectors().col(0);
    // A flat palm whose face the closed fingers are in front of: its normal is the approach.
    if (spread[0] < 0.6 * spread[1] && std::abs(thinnest.dot(approach)) > 0.5)
      approach = thinnest.dot(approach) > 0 ? thinnest : Eigen::Vector3d(-thinnest);
  }
  // Fingers that stand on the palm pointing in opposite directions (Barrett: two on one side, one on the
  // other, straight out at q = 0) leave "towards the fingertips" meaningless; there each finger's own
  // closing motion, less its part along the finger, points over the palm.
  if (const auto over_palm = approach_from_opposed_fingers(hand, palm.link)) approach = *over_palm;
  if (approach.norm() > 1e-9) palm.approach_P = approach.normalized();
  return palm;
}

}  // namespace dexsynth
