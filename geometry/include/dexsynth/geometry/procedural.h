#pragma once
// Procedural solids with analytic signed distance: the oracle the mesh distance is tested against, and the
// demo objects. Every shape is centred at the origin of its frame O; axes of symmetry along z.

#include <optional>
#include <string>

#include <Eigen/Core>

#include "dexsynth/geometry/mass_properties.h"
#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

enum class ProceduralType { kSphere, kBox, kCylinder, kCapsule, kEllipsoid, kTorus, kSuperquadric };

const char* to_string(ProceduralType type);

/// A solid given by a few size parameters (metres). Build with the named constructors, which check them.
struct ProceduralShape {
  ProceduralType type = ProceduralType::kSphere;
  /// sphere: radius; cylinder/capsule: radius; torus: tube (minor) radius.
  double radius = 0.0;
  /// cylinder: full length; capsule: length of the straight part (the total is length + 2 radius).
  double length = 0.0;
  /// torus: radius of the tube's centre circle (major radius, > radius).
  double major_radius = 0.0;
  /// box: half edge lengths; ellipsoid and superquadric: semi-axes.
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  /// superquadric exponents: e1 shapes the z profile, e2 the xy section; both in (0, 2] (convex).
  double e1 = 1.0, e2 = 1.0;

  static ProceduralShape sphere(double radius);
  static ProceduralShape box(const Eigen::Vector3d& size);  ///< full edge lengths
  static ProceduralShape cylinder(double radius, double length);
  static ProceduralShape capsule(double radius, double length);
  static ProceduralShape ellipsoid(const Eigen::Vector3d& semi_axes);
  static ProceduralShape torus(double major_radius, double minor_radius);
  static ProceduralShape superquadric(const Eigen::Vector3d& semi_axes, double e1, double e2);
  /// Parses "sphere:R", "box:X,Y,Z", "cylinder:R,L", "capsule:R,L", "ellipsoid:A,B,C", "torus:R,r",
  /// "superquadric:A,B,C,E1,E2" (metres). Throws InputError naming the spec and the rule it broke.
  static ProceduralShape parse(const std::string& spec);

  /// "sphere(r=0.05)" and the like.
  std::string describe() const;

  /// True when signed_distance is the exact Euclidean signed distance. The superquadric has no closed form:
  /// its value is the radial distance |p| (1 - F(p)^(-e1/2)) (F the inside-outside function), which has the
  /// exact sign and zero set, and is at least the true distance in magnitude.
  bool distance_is_exact() const { return type != ProceduralType::kSuperquadric; }

  /// Signed distance (negative inside) at `p_OQ`; `gradient` (nullable) gets its gradient, the unit outward
  /// normal direction for exact shapes. At points where the gradient is not defined (centre, medial axis)
  /// one of the one-sided values is returned.
  double signed_distance(const Eigen::Vector3d& p_OQ, Eigen::Vector3d* gradient = nullptr) const;

  /// A closed, outward-wound triangulation with every vertex on the surface; `segments` around each curved
  /// direction (at least 8).
  TriangleMesh tessellate(int segments = 64) const;

  /// An upper bound on the largest distance between the surface and `tessellate(segments)`'s mesh (the
  /// chordal sagitta; see docs/GEOMETRY.md). Not available (nullopt) for the superquadric.
  std::optional<double> tessellation_bound(int segments) const;

  /// Closed forms (superquadric: nullopt, use the mesh).
  std::optional<MassProperties> mass_properties() const;
  /// Axis-aligned bounds of the solid.
  Eigen::Vector3d half_bounds() const;
};

}  // namespace dexsynth
