#include <cmath>
#include <string>
#include <vector>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth::dro {

Eigen::MatrixXd distance_matrix(const Points3& robot_W, const Points3& object_W) {
  Eigen::MatrixXd distances(robot_W.rows(), object_W.rows());
  for (Eigen::Index j = 0; j < object_W.rows(); ++j)
    distances.col(j) = (robot_W.rowwise() - object_W.row(j)).rowwise().norm();
  return distances;
}

Points3 robot_points(const HandModel& hand, const Eigen::VectorXd& q_full, const std::vector<int>& rows) {
  require_input(q_full.size() == hand.num_full(), "D(R,O): q has " + std::to_string(q_full.size()) +
                                                      " values, hand '" + hand.name() + "' needs " +
                                                      std::to_string(hand.num_full()));
  require_input(q_full.allFinite(), "D(R,O): q has a NaN or infinite value");
  HandData data(hand);
  forward_kinematics(hand, data, q_full);
  const Points3 cloud = posed_point_cloud(hand, data);
  if (rows.empty()) return cloud;
  Points3 selected(rows.size(), 3);
  for (size_t i = 0; i < rows.size(); ++i) {
    require_input(rows[i] >= 0 && rows[i] < cloud.rows(), "D(R,O): robot index " + std::to_string(rows[i]) +
                                                              " is outside the hand's " +
                                                              std::to_string(cloud.rows()) + "-point cloud");
    selected.row(i) = cloud.row(rows[i]);
  }
  return selected;
}

Eigen::MatrixXd exact_matrix(const HandModel& hand, const Eigen::VectorXd& q_full, const Points3& object_W,
                             const std::vector<int>& rows) {
  return distance_matrix(robot_points(hand, q_full, rows), object_W);
}

void check_matrix(const HandModel& hand, const Eigen::MatrixXd& distances, const Points3& object_W,
                  const std::vector<int>& rows, const std::string& where) {
  const int cloud_size = hand.point_cloud().size();
  const Eigen::Index expected_rows = rows.empty() ? cloud_size : static_cast<Eigen::Index>(rows.size());
  require_input(
      distances.rows() == expected_rows,
      where + ": distances has " + std::to_string(distances.rows()) + " rows, but hand '" + hand.name() +
          "' has " + std::to_string(expected_rows) +
          (rows.empty() ? " canonical cloud points (rows must be the hand's point_cloud(), in order)"
                        : " robot_indices"));
  require_input(object_W.rows() >= 4, where + ": object_points has " + std::to_string(object_W.rows()) +
                                          " points; multilateration needs at least 4");
  require_input(distances.cols() == object_W.rows(),
                where + ": distances has " + std::to_string(distances.cols()) +
                    " columns but object_points has " + std::to_string(object_W.rows()) +
                    " points (one column per object point)");
  require_input(object_W.allFinite(), where + ": object_points has a NaN or infinite coordinate");
  std::vector<char> seen(cloud_size, 0);
  for (int row : rows) {
    require_input(row >= 0 && row < cloud_size, where + ": robot_indices holds " + std::to_string(row) +
                                                    ", outside [0, " + std::to_string(cloud_size) + ")");
    require_input(!seen[row], where + ": robot_indices holds " + std::to_string(row) + " twice");
    seen[row] = 1;
  }
  // The message is built only for the first bad entry: 262,144 entries, most of them fine.
  if ((distances.array().isFinite() && distances.array() >= 0.0).all()) return;
  for (Eigen::Index j = 0; j < distances.cols(); ++j)
    for (Eigen::Index i = 0; i < distances.rows(); ++i) {
      const double d = distances(i, j);
      if (!std::isfinite(d))
        throw InputError(where + ": distances(" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                         std::to_string(d) + " (NaN or infinite)");
      if (d < 0.0)
        throw InputError(where + ": distances(" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                         std::to_string(d) + " (distances must be >= 0)");
    }
}

}  // namespace dexsynth::dro
