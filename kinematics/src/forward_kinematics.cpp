#include "dexsynth/kinematics/forward_kinematics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "dexsynth/core/error.h"

namespace dexsynth {

HandData::HandData(const HandModel& model)
    : q_full(Eigen::VectorXd::Zero(model.num_full())),
      X_WL(model.num_links(), Eigen::Isometry3d::Identity()),
      axis_W(model.num_links(), Eigen::Vector3d::Zero()) {}

void forward_kinematics(const HandModel& model, HandData& data, const Eigen::Ref<const Eigen::VectorXd>& q_full) {
  require_input(q_full.size() == model.num_full(),
                "forward_kinematics: hand '" + model.name() + "' expects " + std::to_string(model.num_full()) +
                    " joint values (full vector), got " + std::to_string(q_full.size()));
  data.q_full = q_full;
  const int num_links = model.num_links();
  for (int i = 0; i < num_links; ++i) {
    const Link& link = model.link(i);
    const Joint& joint = link.joint;
    Eigen::Isometry3d& X_WL = data.X_WL[i];
    // X_WL = X_WP * X_PJ * motion(q); links are topologically sorted, so X_WP is ready.
    if (link.parent >= 0) {
      const Eigen::Isometry3d& X_WP = data.X_WL[link.parent];
      X_WL.linear().noalias() = X_WP.linear() * joint.X_PJ.linear();
      X_WL.translation() = X_WP.linear() * joint.X_PJ.translation() + X_WP.translation();
    } else {
      X_WL = joint.X_PJ;
    }
    switch (joint.type) {
      case JointType::kFixed: data.axis_W[i].setZero(); continue;
      case JointType::kPrismatic:
        data.axis_W[i].noalias() = X_WL.linear() * joint.axis_J;
        X_WL.translation() += q_full[joint.full_index] * data.axis_W[i];
        break;
      case JointType::kRevolute:
      case JointType::kContinuous: {
        data.axis_W[i].noalias() = X_WL.linear() * joint.axis_J;
        const Eigen::Matrix3d R_JL = Eigen::AngleAxisd(q_full[joint.full_index], joint.axis_J).toRotationMatrix();
        const Eigen::Matrix3d R_WJ = X_WL.linear();
        X_WL.linear().noalias() = R_WJ * R_JL;
        break;
      }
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
  require_input(Q_full.cols() == model.num_full(),
                "forward_kinematics_batch: hand '" + model.name() + "' expects " +
                    std::to_string(model.num_full()) + " columns, got " + std::to_string(Q_full.cols()));
  std::vector<HandData> batch(Q_full.rows(), HandData(model));
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, Q_full.rows()), [&](const auto& range) {
    for (Eigen::Index i = range.begin(); i != range.end(); ++i)
      forward_kinematics(model, batch[i], Q_full.row(i).transpose());
  });
  return batch;
}

Points3 posed_point_cloud_batch(const HandModel& model, const Eigen::MatrixXd& Q_full) {
  require_input(Q_full.cols() == model.num_full(),
                "posed_point_cloud_batch: hand '" + model.name() + "' expects " +
                    std::to_string(model.num_full()) + " columns, got " + std::to_string(Q_full.cols()));
  const int n = model.point_cloud().size();
  Points3 p_W(Q_full.rows() * n, 3);
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, Q_full.rows()), [&](const auto& range) {
    HandData data(model);
    for (Eigen::Index i = range.begin(); i != range.end(); ++i) {
      forward_kinematics(model, data, Q_full.row(i).transpose());
      p_W.middleRows(i * n, n) = posed_point_cloud(model, data);
    }
  });
  return p_W;
}

}  // namespace dexsynth
