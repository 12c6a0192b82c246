#include "dexsynth/geometry/winding_number.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include <Eigen/Geometry>

namespace dexsynth {
namespace detail {

double triangle_winding(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Van Oosterom and Strackee (1983): tan(omega / 2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| +
  // (c.a)|b|).
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double numerator = a.dot(b.cross(c));
  const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return std::atan2(numerator, denominator) / (2.0 * std::numbers::pi);
}

double brute_force_winding_number(const TriangleMesh& mesh, const std::vector<int>& faces,
                                  const Eigen::Vector3d& p) {
  double w = 0.0;
  for (int f : faces)
    w += triangle_winding(mesh.vertices.row(mesh.faces(f, 0)).transpose() - p,
                          mesh.vertices.row(mesh.faces(f, 1)).transpose() - p,
                          mesh.vertices.row(mesh.faces(f, 2)).transpose() - p);
  return w;
}

}  // namespace detail

double winding_number(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  double w = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f)
    w += detail::triangle_winding(mesh.vertices.row(mesh.faces(f, 0)).transpose() - p,
                                  mesh.vertices.row(mesh.faces(f, 1)).transpose() - p,
                                  mesh.vertices.row(mesh.faces(f, 2)).transpose() - p);
  return w;
}

WindingNumberTree::WindingNumberTree(const TriangleMesh& mesh, double accuracy) {
  const int n = mesh.num_faces();
  if (n == 0) return;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::vector<Eigen::Vector3d> centroid(n), area_normal(n);
  for (int f = 0; f < n; ++f) {
    centroid[f] = (mesh.vertices.row(mesh.faces(f, 0)) + mesh.vertices.row(mesh.faces(f, 1)) +
                   mesh.vertices.row(mesh.faces(f, 2)))
                      .transpose() /
                  3.0;
    area_normal[f] = 0.5 * mesh.face_area_vector(f);
  }
  constexpr int kLeafSize = 8;
  nodes_.reserve(2 * n / kLeafSize + 2);
  struct Task {
    int node, first, count;
  };
  std::vector<Task> stack;
  nodes_.push_back(Node{});
  stack.push_back({0, 0, n});
  while (!stack.empty()) {
    const Task task = stack.back();
    stack.pop_back();
    Node node;
    node.first = task.first;
    node.count = task.count;
    double area = 0.0;
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero(), lo, hi, clo, chi;
    lo.setConstant(INFINITY), hi.setConstant(-INFINITY), clo = lo, chi = hi;
    node.dipole.setZero();
    for (int i = task.first; i < task.first + task.count; ++i) {
      const int f = order[i];
      const double a = area_normal[f].norm();
      area += a;
      weighted += a * centroid[f];
      node.dipole += area_normal[f];
      clo = clo.cwiseMin(centroid[f]), chi = chi.cwiseMax(centroid[f]);
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d v = mesh.vertices.row(mesh.faces(f, k));
        lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
      }
    }
    node.center = area > 0 ? Eigen::Vector3d(weighted / area) : Eigen::Vector3d(0.5 * (lo + hi));
    double radius2 = 0.0;
    for (int i = task.first; i < task.first + task.count; ++i)
      for (int k = 0; k < 3; ++k)
        radius2 = std::max(
            radius2, (mesh.vertices.row(mesh.faces(order[i], k)).transpose() - node.center).squaredNorm());
    node.radius_squared = accuracy * accuracy * radius2;
    for (int i = task.first; i < task.first + task.count; ++i)
      node.second += area_normal[order[i]] * (centroid[order[i]] - node.center).transpose();
    if (task.count > kLeafSize) {
      int axis;
      (chi - clo).maxCoeff(&axis);
      const int middle = task.first + task.count / 2;
      std::nth_element(order.begin() + task.first, order.begin() + middle,
                       order.begin() + task.first + task.count,
                       [&](int a, int b) { return centroid[a][axis] < centroid[b][axis]; });
      node.left = static_cast<int>(nodes_.size());
      node.right = node.left + 1;
      nodes_.push_back(Node{});
      nodes_.push_back(Node{});
      stack.push_back({node.left, task.first, middle - task.first});
      stack.push_back({node.right, middle, task.first + task.count - middle});
    }
    nodes_[task.node] = node;
  }
  corners_.resize(9 * static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) corners_[9 * i + 3 * k + d] = mesh.vertices(mesh.faces(order[i], k), d);
}

double WindingNumberTree::operator()(const Eigen::Vector3d& p) const {
  if (nodes_.empty()) return 0.0;
  double w = 0.0;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    const Eigen::Vector3d r = node.center - p;
    const double r2 = r.squaredNorm();
    if (r2 > node.radius_squared) {
      // Taylor expansion of sum_t a_t n_t . (c_t - p) / |c_t - p|^3 about the node centre: the dipole term
      // and the second-order one, H : M with H = I / |r|^3 - 3 r r^T / |r|^5.
      const double r3 = r2 * std::sqrt(r2);
      const double first = r.dot(node.dipole) / r3;
      const double second = (node.second.trace() - 3.0 * r.dot(node.second * r) / r2) / r3;
      w += (first + second) / (4.0 * std::numbers::pi);
    } else if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const double* c = &corners_[9 * static_cast<size_t>(i)];
        w += detail::triangle_winding(Eigen::Vector3d(c[0], c[1], c[2]) - p,
                                      Eigen::Vector3d(c[3], c[4], c[5]) - p,
                                      Eigen::Vector3d(c[6], c[7], c[8]) - p);
      }
    } else {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  return w;
}

}  // namespace dexsynth
