#include "dexsynth/kinematics/forward_kinematics.h"

#include <cmath>

#include "dexsynth/core/error.h"
#include "dexsynth/core/parallel.h"

namespace dexsynth {

HandData::HandData(const HandModel& model)
    : q_full(Eigen::VectorXd::Zero(model.num_full())),
      X_WL(model.num_links(), Eigen::Isometry3d::Identity()),
      axis_W(model.num_links(), Eigen::Vector3d::Zero()) {}

namespace {

/// For a unit axis along a coordinate axis (+-x, +-y, +-z: every joint of the shared hands), its index
/// and sign; -1 for any other direction.
inline int coordinate_axis(const Eigen::Vector3d& axis, double& sign) {
  for (int k = 0; k < 3; ++k) {
    if (axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0) {
      sign = axis[k] > 0.0 ? 1.0 : -1.0;
      return k;
    }
  }
  return -1;
}

}  // namespace

void forward_kinematics(const HandModel& model, HandData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q_full) {
  // The message is built only on failure: this runs in every solver iteration.
  if (q_full.size() != model.num_full()) {
    throw InputError("forward_kinematics: hand '" + model.name() + "' expects " +
                     std::to_string(model.num_full()) + " joint values (full vector), got " +
                     std::to_string(q_full.size()));
  }
  data.q_full = q_full;
  const int num_links = model.num_links();
  for (int i = 0; i < num_links; ++i) {
    const Link& link = model.link(i);
    const Joint& joint = link.joint;
    // X_WJ = X_WP * X_PJ; links are topologically sorted, so X_WP is ready. Plain 3x3 and 3-vector
    // temporaries: Eigen multiplies them faster than the blocks of the 4x4 Isometry storage.
    Eigen::Matrix3d R_WJ;
    Eigen::Vector3d p_WJ;
    if (link.parent >= 0) {
      const Eigen::Isometry3d& X_WP = data.X_WL[link.parent];
      const Eigen::Matrix3d R_WP = X_WP.linear();
      R_WJ.noalias() = R_WP * joint.X_PJ.linear();
      p_WJ.noalias() = R_WP * joint.X_PJ.translation();
      p_WJ += X_WP.translation();
    } else {
      R_WJ = joint.X_PJ.linear();
      p_WJ = joint.X_PJ.translation();
    }
    Eigen::Isometry3d& X_WL = data.X_WL[i];
    Eigen::Vector3d& axis_W = data.axis_W[i];
    if (joint.type == JointType::kFixed) {
      axis_W.setZero();
      X_WL.linear() = R_WJ;
      X_WL.translation() = p_WJ;
      continue;
    }
    const double value = q_full[joint.full_index];
    double sign = 1.0;
    const int k = coordinate_axis(joint.axis_J, sign);
    if (k >= 0) {
      axis_W = sign * R_WJ.col(k);
    } else {
      axis_W.noalias() = R_WJ * joint.axis_J;
    }
    if (joint.type == JointType::kPrismatic) {
      X_WL.linear() = R_WJ;
      X_WL.translation() = p_WJ + value * axis_W;
      continue;
    }
    // Revolute or continuous: R_WL = R_WJ * Rot(axis_J, value).
    X_WL.translation() = p_WJ;
    if (k >= 0) {
      // About coordinate axis k only the other two columns turn: e_a -> c e_a + s e_b, e_b -> c e_b - s e_a.
      const double s = sign * std::sin(value), c = std::cos(value);
      const int a = (k + 1) % 3, b = (k + 2) % 3;
      X_WL.linear().col(k) = R_WJ.col(k);
      X_WL.linear().col(a) = c * R_WJ.col(a) + s * R_WJ.col(b);
      X_WL.linear().col(b) = c * R_WJ.col(b) - s * R_WJ.col(a);
    } else {
      const Eigen::Matrix3d R_JL = Eigen::AngleAxisd(value, joint.axis_J).toRotationMatrix();
      X_WL.linear().noalias() = R_WJ * R_JL;
    }
  }
}

namespace {

/// The column a joint's motion goes to, and the factor it carries there.
inline void joint_column(const Joint& joint, Coordinates columns, int& column, double& factor) {
  if (columns == Coordinates::kFull) {
    column = joint.full_index;
    factor = 1.0;
  } else {
    column = joint.independent_index;
    factor = joint.mimic_multiplier;
  }
}

inline int num_columns(const HandModel& model, Coordinates columns) {
  return columns == Coordinates::kFull ? model.num_full() : model.num_independent();
}

}  // namespace

void point_jacobian(const HandModel& model, const HandData& data, int link, const Eigen::Vector3d& p_LP,
                    Eigen::Matrix3Xd& J_WP, Coordinates columns) {
  J_WP.setZero(3, num_columns(model, columns));
  const Eigen::Vector3d p_WP = data.X_WL[link] * p_LP;
  for (int joint_link : model.supporting_joint_links(link)) {
    const Joint& joint = model.link(joint_link).joint;
    int column;
    double factor;
    joint_column(joint, columns, column, factor);
    const Eigen::Vector3d& axis_W = data.axis_W[joint_link];
    if (joint.type == JointType::kPrismatic) {
      J_WP.col(column) += factor * axis_W;
    } else {
      // The joint origin lies on the axis and coincides with the child link's origin.
      J_WP.col(column) += factor * axis_W.cross(p_WP - data.X_WL[joint_link].translation());
    }
  }
}

void rotational_jacobian(const HandModel& model, const HandData& data, int link, Eigen::Matrix3Xd& Jw_WL,
                         Coordinates columns) {
  Jw_WL.setZero(3, num_columns(model, columns));
  for (int joint_link : model.supporting_joint_links(link)) {
    const Joint& joint = model.link(joint_link).joint;
    if (joint.type == JointType::kPrismatic) continue;
    int column;
    double factor;
    joint_column(joint, columns, column, factor);
    Jw_WL.col(column) += factor * data.axis_W[joint_link];
  }
}

Points3 posed_point_cloud(const HandModel& model, const HandData& data) {
  const HandPointCloud& cloud = model.point_cloud();
  Points3 p_W(cloud.size(), 3);
  for (int k = 0; k < cloud.size(); ++k)
    p_W.row(k) = (data.X_WL[cloud.link[k]] * Eigen::Vector3d(cloud.p_L.row(k))).transpose();
  return p_W;
}

std::vector<HandData> forward_kinematics_batch(const HandModel& model, const Eigen::MatrixXd& Q_full) {
  require_input(Q_full.cols() == model.num_full(), "forward_kinematics_batch: hand '" + model.name() +
                                                       "' expects " + std::to_string(model.num_full()) +
                                                       " columns, got " + std::to_string(Q_full.cols()));
  std::vector<HandData> batch(Q_full.rows(), HandData(model));
  parallel_for_chunks(Eigen::Index(0), Eigen::Index(Q_full.rows()), [&](const auto& range) {
    for (Eigen::Index i = range.begin(); i != range.end(); ++i)
      forward_kinematics(model, batch[i], Q_full.row(i).transpose());
  });
  return batch;
}

Points3 posed_point_cloud_batch(const HandModel& model, const Eigen::MatrixXd& Q_full) {
  require_input(Q_full.cols() == model.num_full(), "posed_point_cloud_batch: hand '" + model.name() +
                                                       "' expects " + std::to_string(model.num_full()) +
                                                       " columns, got " + std::to_string(Q_full.cols()));
  const int n = model.point_cloud().size();
  Points3 p_W(Q_full.rows() * n, 3);
  parallel_for_chunks(Eigen::Index(0), Eigen::Index(Q_full.rows()), [&](const auto& range) {
    HandData data(model);
    for (Eigen::Index i = range.begin(); i != range.end(); ++i) {
      forward_kinematics(model, data, Q_full.row(i).transpose());
      p_W.middleRows(i * n, n) = posed_point_cloud(model, data);
    }
  });
  return p_W;
}

}  // namespace dexsynth
