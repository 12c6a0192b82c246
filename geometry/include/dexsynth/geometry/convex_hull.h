#pragma once
// Convex hulls (CGAL, kept out of this header).

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// Convex hull of `points`, triangulated, faces wound outwards. Throws InputError when fewer than four
/// affinely independent points are given.
TriangleMesh convex_hull_of(const Points3& points);

}  // namespace dexsynth
