#pragma once
// ObjectModel: an object's geometry as the energies and the simulator read it. Built once from a mesh file
// or a procedural shape, immutable afterwards; copies share the built data. The object frame O is the
// world frame (the object sits at the origin). Thread-safe for concurrent queries.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/core/random.h"
#include "dexsynth/geometry/distance_grid.h"
#include "dexsynth/geometry/mass_properties.h"
#include "dexsynth/geometry/mesh_repair.h"
#include "dexsynth/geometry/procedural.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

/// How inside and outside are told apart.
enum class SignRule {
  /// Sign of the angle-weighted pseudo-normal of the closest feature: exact and O(1) after the closest-point
  /// query, valid for closed, manifold, consistently oriented meshes without self-intersections.
  kPseudoNormal,
  /// Generalised winding number w > 1/2 (hierarchical): for open, non-manifold or self-intersecting meshes.
  kWindingNumber,
};
const char* to_string(SignRule rule);

/// What to do with a mesh that is not watertight (holes, non-manifold parts, self-intersections).
enum class OpenMeshPolicy { kUseWindingNumber, kRefuse };

enum class ConvexPieceSource {
  kShipped,  ///< collision/contact*.stl (ContactDB) or the groups of collision/vhacd.obj (YCB), or the file
             ///< given
  kConvexHull,  ///< none shipped: the convex hull of the mesh
};
const char* to_string(ConvexPieceSource source);

enum class MassSource { kMesh, kConvexPieces };
const char* to_string(MassSource source);

struct ObjectOptions {
  /// Multiplies every coordinate (per axis) of the mesh and of its convex pieces.
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  RepairOptions repair;
  OpenMeshPolicy open_mesh = OpenMeshPolicy::kUseWindingNumber;
  /// Look for intersecting faces (needed before trusting the pseudo-normal sign; a few ms per 10k faces).
  bool check_self_intersections = true;
  /// Translate mesh and pieces so the centre of mass is the origin of O (offset in ObjectModel::p_FO()).
  bool recenter_at_center_of_mass = false;
  /// Build (or load) the cached distance grid.
  bool build_grid = true;
  GridOptions grid;
  /// When set: load the grid from this file if it exists (refusing a mismatched one), else build it and
  /// save it there. Empty: build in memory.
  std::filesystem::path grid_file;
  /// When set and grid_file is not: the grid's file in this folder, named by the mesh's content hash and
  /// the grid options, loaded when there, else built and saved there (an unwritable folder only skips the
  /// saving). A mesh seen before then costs no grid build. default_grid_cache_directory() is what the
  /// commands use.
  std::filesystem::path grid_cache_directory;
  /// Convex pieces from this file (every o/g group a piece) instead of looking beside the mesh.
  std::filesystem::path convex_pieces_file;
  /// Look for collision/contact*.stl and collision/vhacd.obj beside the mesh file.
  bool find_shipped_pieces = true;
  /// The solid the distance describes is the mesh united with its convex pieces: what the simulator
  /// collides with (its pieces fill a mug's cavity). Outside, the distance to the union is exact (the
  /// nearest of mesh and pieces); inside, the deepest of the mesh's and the containing pieces' own depths
  /// (a lower bound of the depth below the union's surface). Off: the mesh alone.
  bool solid_with_pieces = false;
  /// Far-field threshold of the hierarchical winding number (node distance / node radius).
  double winding_accuracy = 2.5;
};

/// $DEXSYNTH_CACHE_DIR, else $XDG_CACHE_HOME/dexsynth, else $HOME/.cache/dexsynth; empty (no caching) when
/// DEXSYNTH_CACHE_DIR is set to "off" or none of them can be found.
std::filesystem::path default_grid_cache_directory();

struct ConvexPieces {
  std::vector<TriangleMesh> pieces;  ///< closed convex meshes in O
  ConvexPieceSource source = ConvexPieceSource::kConvexHull;
  std::string origin;  ///< the file(s) they came from, or "convex hull of the mesh"
};

/// Result of an exact query.
struct DistanceQuery {
  double distance = 0.0;  ///< signed, negative inside
  Eigen::Vector3d gradient =
      Eigen::Vector3d::UnitZ();                    ///< unit, outward (the direction of increasing distance)
  Eigen::Vector3d p_OC = Eigen::Vector3d::Zero();  ///< closest surface point
  int face = -1;                                   ///< face of mesh() that holds p_OC
};

class ObjectModel {
 public:
  /// Loads OBJ (o/g groups = pieces), STL (binary or ASCII), PLY, in metres. Throws InputError naming the
  /// file and the rule broken: empty, unknown format, no triangles, NaN vertices, face index out of range,
  /// zero area after clean-up, not watertight under OpenMeshPolicy::kRefuse, a mismatched grid file.
  static ObjectModel from_mesh_file(const std::filesystem::path& path, const ObjectOptions& options = {});
  /// From a mesh already in memory; `name` appears in messages.
  static ObjectModel from_mesh(const TriangleMesh& mesh, const std::string& name,
                               const ObjectOptions& options = {});
  /// A procedural solid, tessellated with `segments` around each curved direction; its convex pieces are
  /// the convex hull (torus: the hull too, which fills the hole).
  static ObjectModel procedural(const ProceduralShape& shape, int segments = 64,
                                const ObjectOptions& options = {});

  const std::string& name() const;
  /// The file it came from (empty for in-memory and procedural objects).
  const std::filesystem::path& source_path() const;
  /// The procedural shape, when it is one.
  const std::optional<ProceduralShape>& shape() const;
  /// The cleaned mesh in O, faces wound outwards.
  const TriangleMesh& mesh() const;
  /// Pieces (OBJ groups, PLY/STL solids) in the file before merging.
  int num_file_pieces() const;
  const MeshReport& report() const;
  SignRule sign_rule() const;
  /// Why that sign rule (one sentence).
  const std::string& sign_rule_reason() const;
  /// p_FO: where O's origin sits in the file's frame F (zero unless re-centred); p_OQ = p_FQ - p_FO.
  const Eigen::Vector3d& p_FO() const;
  Eigen::Vector3d min_corner() const;
  Eigen::Vector3d max_corner() const;
  /// Identifies the cleaned mesh, the sign rule and, with solid_with_pieces, the pieces (what a stored grid
  /// must match).
  std::uint64_t content_hash() const;

  /// Exact signed distance at p_OQ through the AABB tree, with the sign of sign_rule() (with
  /// ObjectOptions::solid_with_pieces, to the union of mesh and pieces; DistanceQuery::face is then -1
  /// where a piece is nearer). `gradient` and
  /// `p_OC` (nullable) get the unit outward gradient and the closest surface point. On the surface the
  /// gradient is the closest feature's pseudo-normal (winding-number meshes: the face normal).
  double signed_distance(const Eigen::Vector3d& p_OQ, Eigen::Vector3d* gradient = nullptr,
                         Eigen::Vector3d* p_OC = nullptr) const;
  DistanceQuery query(const Eigen::Vector3d& p_OQ) const;
  /// Many exact queries in parallel: P x 3 points in, P distances (and P x 3 gradients when non-null) out.
  void signed_distances(const Points3& p_OQ, Eigen::VectorXd& distance, Points3* gradient = nullptr) const;
  /// Inside test with sign_rule() (on the surface counts as inside).
  bool is_inside(const Eigen::Vector3d& p_OQ) const { return signed_distance(p_OQ) <= 0.0; }
  /// Hierarchical generalised winding number (about 1 inside, 0 outside).
  double winding_number(const Eigen::Vector3d& p_OQ) const;

  bool has_grid() const { return grid_ != nullptr; }
  /// Throws InputError when built without a grid.
  const DistanceGrid& grid() const;
  /// Cached signed distance (DistanceGrid::query): no checks, requires has_grid().
  double cached_signed_distance(const Eigen::Vector3d& p_OQ, Eigen::Vector3d* gradient = nullptr) const {
    return grid_->query(p_OQ, gradient);
  }
  /// Whether the grid was loaded from ObjectOptions::grid_file (else built in this process).
  bool grid_loaded_from_file() const;

  /// `count` points uniform over the surface area with outward normals; same seed, same points.
  SurfaceSamples sample_surface(int count, Random& random) const;

  /// Volume, centre of mass and inertia: from the mesh when it is closed (MeshReport::closed), else from the
  /// convex pieces.
  const MassProperties& mass_properties() const;
  MassSource mass_source() const;
  /// From the mesh (nullopt when it is not closed).
  const std::optional<MassProperties>& mesh_mass_properties() const;
  /// Sum over the convex pieces (overlaps count twice, as in a simulator that sums per-geom masses).
  const MassProperties& pieces_mass_properties() const;
  const ConvexPieces& convex_pieces() const;

 private:
  struct Data;
  std::shared_ptr<const Data> data_;
  std::shared_ptr<const DistanceGrid> grid_;
  // With ObjectOptions::solid_with_pieces: the union's distance from the mesh's (`out`) and the pieces'.
  void unite_with_pieces(const Eigen::Vector3d& p_OQ, DistanceQuery& out) const;
  static ObjectModel build(std::vector<TriangleMesh> pieces, const std::string& name,
                           const std::filesystem::path& path, std::optional<ProceduralShape> shape,
                           const ObjectOptions& options);
};

/// Error of the cached grid against the exact query at points within `band` of the surface.
struct GridErrorStats {
  int points = 0;
  double max_error = 0.0, median_error = 0.0, p99_error = 0.0;       ///< |cached - exact| (m)
  double max_gradient_degrees = 0.0, median_gradient_degrees = 0.0;  ///< angle between the gradients
};
/// Draws `count` surface samples, moves each along its normal by a uniform offset in [-band, band], keeps
/// those whose exact |distance| <= band, and compares the cached query with the exact one there.
GridErrorStats measure_grid_error(const ObjectModel& model, int count, double band, std::uint64_t seed);

/// The partial view of the seed: keep the half of `cloud` (2N points in, N out, in their original order)
/// with the largest r . (p_i - centroid) for a random unit direction r (returned in `direction`, nullable).
SurfaceSamples partial_view(const SurfaceSamples& cloud, Random& random,
                            Eigen::Vector3d* direction = nullptr);

/// `count` rows of `samples` chosen by farthest-point sampling from a seeded random first point.
SurfaceSamples farthest_point_subset(const SurfaceSamples& samples, int count, Random& random);

}  // namespace dexsynth
