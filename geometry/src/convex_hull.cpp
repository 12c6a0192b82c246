#include "dexsynth/geometry/convex_hull.h"

#include "cgal_backend.h"
#include "dexsynth/core/error.h"
#include "dexsynth/geometry/mass_properties.h"

namespace dexsynth {

TriangleMesh convex_hull_of(const Points3& points) {
  require_input(points.rows() >= 4,
                "convex hull: needs at least 4 points, got " + std::to_string(points.rows()));
  require_input(points.allFinite(), "convex hull: a point is not finite");
  TriangleMesh hull = detail::convex_hull(points);
  require_input(hull.num_faces() >= 4 && mesh_mass_properties(hull).volume > 0.0,
                "convex hull: the points are coplanar (no volume)");
  return hull;
}

}  // namespace dexsynth
