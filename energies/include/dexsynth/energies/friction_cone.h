#pragma once
// The linearised friction cone that the wrench-resistance term and the balanced squeeze
// (solver/closing_poses.h) share: six edges per contact, e = c + mu (d - (c.d) c) for d = +-x, +-y, +-z,
// each with unit normal part and a tangential part of at most mu, smooth in the inward normal c (no
// tangent frame).

#include <Eigen/Core>

#include "dexsynth/energies/nonnegative_least_squares.h"

namespace dexsynth {

constexpr int kFrictionConeEdges = 6;

/// The direction d of edge e: +x, -x, +y, -y, +z, -z.
inline Eigen::Vector3d friction_cone_direction(int e) {
  return (e % 2 == 0 ? 1.0 : -1.0) * Eigen::Vector3d::Unit(e / 2);
}

/// Sets columns [kFrictionConeEdges * contact, + kFrictionConeEdges) of G to the edges' wrenches
/// [edge; arm x edge] of the cone about the inward unit normal c.
inline void set_friction_cone_wrenches(WrenchMatrix& G, int contact, const Eigen::Vector3d& c,
                                       const Eigen::Vector3d& arm, double friction) {
  for (int e = 0; e < kFrictionConeEdges; ++e) {
    const Eigen::Vector3d d = friction_cone_direction(e);
    const Eigen::Vector3d edge = c + friction * (d - c.dot(d) * c);
    G.col(kFrictionConeEdges * contact + e) << edge, arm.cross(edge);
  }
}

}  // namespace dexsynth
