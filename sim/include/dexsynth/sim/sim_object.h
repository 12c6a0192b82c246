#pragma once
// The object a grasp is tested on: convex pieces in the object frame O (= world at the start of every
// simulation), a density, and the mass properties computed from the closed pieces.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// What the simulator needs of an object. MuJoCo collides with the convex hull of each piece, so the
/// pieces should be convex (a convex decomposition); the mass comes from the pieces' own volume.
struct SimObject {
  std::string name;
  std::vector<TriangleMesh> convex_pieces;  ///< in the object frame O, metres, outward-wound
  double density = 500.0;                   ///< kg/m^3, used unless a mass is set
  std::optional<double> mass_override;      ///< kg; the inertia is scaled to match
};

/// Mass properties of a solid, about its centre of mass, in the object frame.
struct MassProperties {
  double volume = 0.0;                              ///< m^3 (sum over pieces)
  double mass = 0.0;                                ///< kg
  Eigen::Vector3d p_OCm = Eigen::Vector3d::Zero();  ///< centre of mass in O
  Eigen::Matrix3d I_Cm = Eigen::Matrix3d::Zero();   ///< inertia about the centre of mass, O axes
};

/// Volume, centre of mass and inertia of the union of closed, outward-wound pieces (divergence theorem
/// over each piece's triangles; overlaps between pieces are counted twice). The mass is density x volume
/// unless `mass` is given, in which case the density is mass / volume. Throws InputError when the total
/// volume is not positive (open or inward-wound pieces) or a piece is empty.
MassProperties compute_mass_properties(const std::vector<TriangleMesh>& pieces, double density,
                                       std::optional<double> mass = std::nullopt);

/// Mass properties of `object` (its density or mass override).
MassProperties compute_mass_properties(const SimObject& object);

/// Loads an object's convex pieces: a mesh file (each OBJ `o`/`g` group, or the whole file, a piece), or a
/// folder whose mesh files (sorted by name) are the pieces, or an object folder with a `collision/`
/// subfolder (the shared ContactDB layout). Throws InputError when nothing loadable is found.
SimObject load_sim_object(const std::filesystem::path& path, double density = 500.0);

}  // namespace dexsynth
