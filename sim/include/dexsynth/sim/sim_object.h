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
struct SimMassProperties {
  double volume = 0.0;                              ///< m^3 (sum over pieces)
  double mass = 0.0;                                ///< kg
  Eigen::Vector3d p_OCm = Eigen::Vector3d::Zero();  ///< centre of mass in O
  Eigen::Matrix3d I_Cm = Eigen::Matrix3d::Zero();   ///< inertia about the centre of mass, O axes
};

/// Volume, centre of mass and inertia of the union of closed, outward-wound pieces (divergence theorem
/// over each piece's triangles; overlaps between pieces are counted twice). The mass is density x volume
/// unless `mass` is given, in which case the density is mass / volume. Throws InputError when the total
/// volume is not positive (open or inward-wound pieces) or a piece is empty.
SimMassProperties compute_mass_properties(const std::vector<TriangleMesh>& pieces, double density,
                                          std::optional<double> mass = std::nullopt);

/// Mass properties of `object` (its density or mass override).
SimMassProperties compute_mass_properties(const SimObject& object);

/// Loads an object's convex pieces from what `dexsynth generate` also accepts: a mesh file (its pieces are
/// the ObjectModel's: shipped collision/contact*.stl or collision/vhacd.obj beside it, else the convex
/// hull), a procedural spec such as sphere:0.04 (the convex hull of its tessellation), a folder whose mesh
/// files (sorted by name) are the pieces, or an object folder with a `collision/` subfolder (the shared
/// ContactDB layout). Throws InputError when nothing loadable is found.
SimObject load_sim_object(const std::string& spec, double density = 500.0);

class ObjectModel;
/// The simulator's object from an ObjectModel: its convex pieces, in its frame O.
SimObject sim_object_from_model(const ObjectModel& model, double density = 500.0);

}  // namespace dexsynth
