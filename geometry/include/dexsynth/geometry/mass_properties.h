#pragma once
// Volume, centre of mass and inertia of solids bounded by closed triangle meshes (divergence theorem over
// tetrahedra), and of unions of disjoint pieces.

#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// Mass properties per unit density, so one computation serves every density.
struct MassProperties {
  double volume = 0.0;                                       ///< m^3
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< p_OCm, in the mesh frame O
  /// Inertia about the centre of mass, axes of O, per unit density (m^5): multiply by the density.
  Eigen::Matrix3d unit_inertia = Eigen::Matrix3d::Zero();

  double mass(double density) const { return density * volume; }
  Eigen::Matrix3d inertia(double density) const { return density * unit_inertia; }
  /// The same solid moved by `p_OT` (every point p becomes p + p_OT).
  MassProperties translated(const Eigen::Vector3d& offset) const;
};

/// Mass properties of the solid a closed, outward-oriented mesh bounds. On an open mesh the result depends
/// on where the holes are (callers check MeshReport::watertight first).
MassProperties mesh_mass_properties(const TriangleMesh& mesh);

/// The union of pieces treated as disjoint (overlaps count twice, as a simulator that sums per-geom masses
/// does).
MassProperties combine_mass_properties(const std::vector<MassProperties>& pieces);

}  // namespace dexsynth
