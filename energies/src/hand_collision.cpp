#include "dexsynth/energies/hand_collision.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <list>
#include <map>
#include <mutex>
#include <numeric>

#include "dexsynth/geometry/convex_hull.h"

namespace dexsynth {

double LinkHull::depth(const Eigen::Vector3d& p_L, Eigen::Vector3d* normal_L) const {
  Eigen::Index face = 0;
  const double value = (offsets - normals_L * p_L).minCoeff(&face);
  if (normal_L) *normal_L = normals_L.row(face).transpose();
  return value;
}

double LinkHull::depth_above(const Eigen::Vector3d& p_L, double floor, Eigen::Vector3d* normal_L) const {
  double value = std::numeric_limits<double>::infinity();
  Eigen::Index face = 0;
  for (Eigen::Index f = 0; f < offsets.size(); ++f) {
    const double slack = offsets[f] - normals_L.row(f).dot(p_L);
    if (slack < value) value = slack, face = f;
    if (value <= floor) return value;  // the depth can only fall further
  }
  if (normal_L) *normal_L = normals_L.row(face).transpose();
  return value;
}

LinkHull half_spaces_of(const TriangleMesh& convex_mesh) {
  // One half-space per plane (the triangles of a flat side, a box face or a cylinder cap, share it), the
  // largest sides first: they are the likeliest to show a point outside, which ends depth_above early.
  std::vector<int> order(convex_mesh.num_faces());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> areas(convex_mesh.num_faces());
  for (int f = 0; f < convex_mesh.num_faces(); ++f) areas[f] = convex_mesh.face_area_vector(f).norm();
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return areas[a] > areas[b]; });
  std::vector<Eigen::Vector3d> normals;
  std::vector<double> offsets;
  // The planes kept so far by their normal's x: a plane within the tolerance has x within 1e-9, so only
  // that window is compared (a mesh link's hull has thousands of triangles; all pairs took seconds).
  std::multimap<double, size_t> kept_by_x;
  for (const int f : order) {
    if (areas[f] < 1e-14) continue;  // a degenerate triangle has no normal
    const Eigen::Vector3d n = convex_mesh.face_area_vector(f).normalized();
    const double d = n.dot(Eigen::Vector3d(convex_mesh.vertices.row(convex_mesh.faces(f, 0))));
    bool seen = false;
    for (auto it = kept_by_x.lower_bound(n.x() - 1e-9);
         it != kept_by_x.end() && it->first <= n.x() + 1e-9 && !seen; ++it)
      seen = (normals[it->second] - n).squaredNorm() < 1e-18 && std::abs(offsets[it->second] - d) < 1e-12;
    if (!seen) kept_by_x.emplace(n.x(), normals.size()), normals.push_back(n), offsets.push_back(d);
  }
  LinkHull out;
  out.normals_L.resize(static_cast<Eigen::Index>(normals.size()), 3);
  out.offsets.resize(static_cast<Eigen::Index>(normals.size()));
  for (size_t f = 0; f < normals.size(); ++f) {
    out.normals_L.row(static_cast<Eigen::Index>(f)) = normals[f].transpose();
    out.offsets[static_cast<Eigen::Index>(f)] = offsets[f];
  }
  out.centre_L = 0.5 * (convex_mesh.min_corner() + convex_mesh.max_corner());
  out.radius = (convex_mesh.vertices.rowwise() - out.centre_L.transpose()).rowwise().norm().maxCoeff();
  return out;
}

namespace {

LinkHull hull_of(const LinkGeometry& piece) {
  const TriangleMesh mesh = piece.shape.tessellate(16);
  Points3 points_L(mesh.num_vertices(), 3);
  for (int v = 0; v < mesh.num_vertices(); ++v)
    points_L.row(v) = (piece.X_LG * Eigen::Vector3d(mesh.vertices.row(v))).transpose();
  return half_spaces_of(convex_hull_of(points_L));
}

}  // namespace

HandCollisionModel::HandCollisionModel(const HandModel& hand) {
  const int n = hand.num_links();
  hulls_.resize(n);
  link_spheres_L_.assign(n, Eigen::Vector4d(0, 0, 0, -1));
  for (int i = 0; i < n; ++i) {
    for (const LinkGeometry& piece : hand.link(i).collisions) hulls_[i].push_back(hull_of(piece));
    if (hulls_[i].empty()) continue;
    // A sphere around the hulls' spheres: centred on their mean centre, out to the farthest of them.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const LinkHull& hull : hulls_[i]) centre += hull.centre_L / static_cast<double>(hulls_[i].size());
    double radius = 0.0;
    for (const LinkHull& hull : hulls_[i])
      radius = std::max(radius, (hull.centre_L - centre).norm() + hull.radius);
    link_spheres_L_[i] << centre, radius;
    links_with_hulls_.push_back(i);
  }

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

std::shared_ptr<const HandCollisionModel> HandCollisionModel::shared(const HandModel& hand) {
  constexpr size_t kKept = 8;  // hands in use at once in one process: a handful at most
  static std::mutex mutex;
  static std::list<std::pair<std::uint64_t, std::shared_ptr<const HandCollisionModel>>>
      recent;  // newest first
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (auto it = recent.begin(); it != recent.end(); ++it)
      if (it->first == hand.id()) {
        recent.splice(recent.begin(), recent, it);
        return recent.front().second;
      }
  }
  // Built outside the lock; two threads that miss together both build, and the first one stored wins.
  auto model = std::make_shared<const HandCollisionModel>(hand);
  const std::lock_guard<std::mutex> lock(mutex);
  for (const auto& [id, kept] : recent)
    if (id == hand.id()) return kept;
  recent.emplace_front(hand.id(), model);
  if (recent.size() > kKept) recent.pop_back();
  return model;
}

std::vector<Eigen::Vector4d> HandCollisionModel::world_spheres(const HandData& data) const {
  std::vector<Eigen::Vector4d> spheres_W(link_spheres_L_.size());
  for (size_t b = 0; b < link_spheres_L_.size(); ++b) {
    const Eigen::Vector4d& sphere_L = link_spheres_L_[b];
    spheres_W[b] << data.X_WL[b] * Eigen::Vector3d(sphere_L.head<3>()), sphere_L[3];
  }
  return spheres_W;
}

double HandCollisionModel::deepest(const HandData& data, const std::vector<Eigen::Vector4d>& spheres_W,
                                   const Eigen::Vector3d& p_W, const std::vector<int>& links, int& link,
                                   Eigen::Vector3d& normal_W) const {
  double best = 0.0;  // only depths inside a hull count
  link = -1;
  for (const int b : links) {
    // Every hull sphere of the link lies inside the link's sphere: a point outside it is outside them all.
    const double radius = spheres_W[b][3];
    if ((p_W - spheres_W[b].head<3>()).squaredNorm() > radius * radius) continue;
    const Eigen::Isometry3d& X_WB = data.X_WL[b];
    const Eigen::Vector3d p_B = X_WB.linear().transpose() * (p_W - X_WB.translation());
    for (const LinkHull& hull : hulls_[b]) {
      if ((p_B - hull.centre_L).squaredNorm() > hull.radius * hull.radius) continue;
      Eigen::Vector3d normal_B;
      const double depth = hull.depth_above(p_B, best, &normal_B);
      if (depth > best) best = depth, link = b, normal_W = X_WB.linear() * normal_B;
    }
  }
  return link < 0 ? -1.0 : best;
}

void ObjectInHandTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WB;
  const std::vector<Eigen::Vector4d> spheres_W = collision_.world_spheres(input.data);
  for (Eigen::Index j = 0; j < points_.rows(); ++j) {
    const Eigen::Vector3d o_W = points_.row(j).transpose();
    int link;
    Eigen::Vector3d normal_W;
    const double depth =
        collision_.deepest(input.data, spheres_W, o_W, collision_.links_with_hulls(), link, normal_W);
    r[j] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    // The point is fixed in the world; the hull moves with its link: depth changes by +n . (link velocity).
    point_jacobian(input.hand, input.data, link, input.data.X_WL[link].inverse() * o_W, J_WB);
    jacobian->row(j) = normal_W.transpose() * J_WB;
  }
}

SelfPenetrationTerm::SelfPenetrationTerm(const HandCollisionModel& collision, std::vector<LinkPoint> probes)
    : collision_(collision), probes_(std::move(probes)) {
  int num_links = 0;
  for (const LinkPoint& probe : probes_) num_links = std::max(num_links, probe.link + 1);
  std::vector<Eigen::Vector3d> lower(num_links, Eigen::Vector3d::Constant(INFINITY)),
      upper(num_links, Eigen::Vector3d::Constant(-INFINITY));
  for (const LinkPoint& probe : probes_) {
    lower[probe.link] = lower[probe.link].cwiseMin(probe.p_L);
    upper[probe.link] = upper[probe.link].cwiseMax(probe.p_L);
  }
  probe_spheres_L_.assign(num_links, Eigen::Vector4d(0, 0, 0, -1));
  for (int a = 0; a < num_links; ++a)
    if (lower[a].x() <= upper[a].x())
      probe_spheres_L_[a] << 0.5 * (lower[a] + upper[a]), 0.5 * (upper[a] - lower[a]).norm();
}

void SelfPenetrationTerm::evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                                   Eigen::Ref<Eigen::MatrixXd>* jacobian) const {
  if (jacobian) jacobian->setZero();
  Eigen::Matrix3Xd J_WA, J_WB;
  const std::vector<Eigen::Vector4d> spheres_W = collision_.world_spheres(input.data);
  // Per probe link, the links it is checked against whose spheres meet the sphere around its probes.
  std::vector<std::vector<int>> candidates(probe_spheres_L_.size());
  for (size_t a = 0; a < probe_spheres_L_.size(); ++a) {
    if (probe_spheres_L_[a][3] < 0.0) continue;
    const Eigen::Vector3d centre_W = input.data.X_WL[a] * Eigen::Vector3d(probe_spheres_L_[a].head<3>());
    for (const int b : collision_.links_with_hulls()) {
      const double reach = probe_spheres_L_[a][3] + spheres_W[b][3];
      if (collision_.checks(static_cast<int>(a), b) &&
          (centre_W - spheres_W[b].head<3>()).squaredNorm() <= reach * reach)
        candidates[a].push_back(b);
    }
  }
  for (size_t k = 0; k < probes_.size(); ++k) {
    const LinkPoint& probe = probes_[k];
    const Eigen::Vector3d p_W = input.data.X_WL[probe.link] * probe.p_L;
    int link;
    Eigen::Vector3d normal_W;
    const double depth =
        collision_.deepest(input.data, spheres_W, p_W, candidates[probe.link], link, normal_W);
    r[k] = std::max(depth, 0.0);
    if (!jacobian || depth <= 0.0) continue;
    // Depth = d - n . p_B: it grows as the probe moves against the face normal relative to the hull.
    point_jacobian(input.hand, input.data, probe.link, probe.p_L, J_WA);
    point_jacobian(input.hand, input.data, link, input.data.X_WL[link].inverse() * p_W, J_WB);
    jacobian->row(static_cast<Eigen::Index>(k)) = -normal_W.transpose() * (J_WA - J_WB);
  }
}

}  // namespace dexsynth
