#include "dexsynth/energies/hand_collision.h"

#include <limits>

#include "dexsynth/geometry/convex_hull.h"

namespace dexsynth {

double LinkHull::depth(const Eigen::Vector3d& p_L, Eigen::Vector3d* normal_L) const {
  Eigen::Index face = 0;
  const double value = (offsets - normals_L * p_L).minCoeff(&face);
  if (normal_L) *normal_L = normals_L.row(face).transpose();
  return value;
}

namespace {

LinkHull hull_of(const LinkGeometry& piece) {
  const TriangleMesh mesh = piece.shape.tessellate(16);
  Points3 points_L(mesh.num_vertices(), 3);
  for (int v = 0; v < mesh.num_vertices(); ++v)
    points_L.row(v) = (piece.X_LG * Eigen::Vector3d(mesh.vertices.row(v))).transpose();
  const TriangleMesh hull = convex_hull_of(points_L);
  LinkHull out;
  out.normals_L.resize(hull.num_faces(), 3);
  out.offsets.resize(hull.num_faces());
  for (int f = 0; f < hull.num_faces(); ++f) {
    const Eigen::Vector3d n = hull.face_area_vector(f).normalized();
    out.normals_L.row(f) = n.transpose();
    out.offsets[f] = n.dot(Eigen::Vector3d(hull.vertices.row(hull.faces(f, 0))));
  }
  out.centre_L = 0.5 * (hull.min_corner() + hull.max_corner());
  out.radius = (hull.vertices.rowwise() - out.centre_L.transpose()).rowwise().norm().maxCoeff();
  return out;
}

}  // namespace

HandCollisionModel::HandCollisionModel(const HandModel& hand) {
  const int n = hand.num_links();
  hulls_.resize(n);
  for (int i = 0; i < n; ++i)
    for (const LinkGeometry& piece : hand.link(i).collisions) hulls_[i].push_back(hull_of(piece));

  // Rigid bodies: a link joined to its parent by a fixed joint moves with it.
  std::vector<int> body(n);
  for (int i = 0; i < n; ++i) {
    const Link& link = hand.link(i);
    body[i] = link.parent >= 0 && !link.joint.is_movable() ? body[link.parent] : i;
  }
  auto parent_body = [&](int b) { return hand.link(b).parent >= 0 ? body[hand.link(b).parent] : -1; };
  checked_.assign(n, std::vector<bool>(n, false));
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      checked_[a][b] = !hulls_[b].empty() && body[a] != body[b] && parent_body(body[a]) != body[b] &&
                       parent_body(body[b]) != body[a];

  // Pairs that already overlap at the canonical configuration are left alone.
  HandData data(hand);
  forward_kinematics(hand, data, hand.canonical_full_configuration());
  const HandPointCloud& cloud = hand.point_cloud();
  for (int k = 0; k < cloud.size(); ++k) {
    const int a = cloud.link[k];
    const Eigen::Vector3d p_W = data.X_WL[a] * Eigen::Vector3d(cloud.p_L.row(k).transpose());
    for (int b = 0; b < n; ++b) {
      if (!checked_[a][b]) continue;
      const Eigen::Vector3d p_B = data.X_WL[b].inverse() * p_W;
      for (const LinkHull& hull : hulls_[b])
        if (hull.depth(p_B, nullptr) > 0.0) checked_[a][b] = checked_[b][a] = false;
    }
  }
}

double HandCollisionModel::deepest(const HandData& data, const Eigen::Vector3d& p_W, int probe_link,
                                   int& link, Eigen::Vector3d& normal_W) const {
  double best = -std::numeric_limits<double>::infinity();
  link = -1;
  for (int b = 0; b < static_cast<int>(hulls_.size()); ++b) {
    if (hulls_[b].empty() || (probe_link >= 0 && !checked_[probe_link][b])) continue;
    const Eigen::Isometry3d& X_WB = data.X_WL[b];
    const Eigen::Vector3d p_B = X_WB.linear().transpose() * (p_W - X_WB.translation());
    for (const LinkHull& hull : hulls_[b]) {
      if ((p_B - hull.centre_L).squaredNorm() > hull.radius * hull.radius) continue;
      Eigen::Vector3d normal_B;
      const double depth = hull.depth(p_B, &normal_B);
      if (depth > best) best = depth, link = b, normal_W = X_WB.linear() * normal_B;
    }
  }
  return link < 0 ? -1.0 : best;
}

void ObjectInHandTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WB;
  for (Eigen::Index j = 0; j < points_.rows(); ++j) {
    const Eigen::Vector3d o_W = points_.row(j).transpose();
    int link;
    Eigen::Vector3d normal_W;
    const double depth = collision_.deepest(input.data, o_W, -1, link, normal_W);
    r[j] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    // The point is fixed in the world; the hull moves with its link: depth changes by +n . (link velocity).
    point_jacobian(input.hand, input.data, link, input.data.X_WL[link].inverse() * o_W, J_WB);
    jacobian->row(j) = normal_W.transpose() * J_WB;
  }
}

void SelfPenetrationTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                   Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WA, J_WB;
  for (size_t k = 0; k < probes_.size(); ++k) {
    const LinkPoint& probe = probes_[k];
    const Eigen::Vector3d p_W = input.data.X_WL[probe.link] * probe.p_L;
    int link;
    Eigen::Vector3d normal_W;
    const double depth = collision_.deepest(input.data, p_W, probe.link, link, normal_W);
    r[k] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    // Depth = d - n . p_B: it grows as the probe moves against the face normal relative to the hull.
    point_jacobian(input.hand, input.data, probe.link, probe.p_L, J_WA);
    point_jacobian(input.hand, input.data, link, input.data.X_WL[link].inverse() * p_W, J_WB);
    jacobian->row(static_cast<Eigen::Index>(k)) = -normal_W.transpose() * (J_WA - J_WB);
  }
}

}  // namespace dexsynth
