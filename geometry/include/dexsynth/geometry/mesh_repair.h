#pragma once
// Clean-up of raw triangle soups (duplicate vertices, degenerate and duplicate faces, inconsistent
// orientation) and the diagnosis that decides which sign rule a mesh can use.

#include <string>
#include <vector>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth {

struct RepairOptions {
  /// Vertices closer than this (metres) are merged. 0 merges only bit-identical positions, which is what
  /// STL files need (each triangle repeats its vertices exactly); a positive value also welds near misses.
  double weld_tolerance = 0.0;
  /// Faces with area below this (m^2) are dropped as degenerate.
  double min_face_area = 1e-14;
};

/// What clean-up did and what is still wrong with the mesh. Counts refer to the cleaned mesh unless noted.
struct MeshReport {
  int input_vertices = 0, input_faces = 0;
  int merged_vertices = 0;        ///< vertices removed by welding
  int unused_vertices = 0;        ///< vertices no face referred to (removed)
  int degenerate_faces = 0;       ///< dropped: repeated vertex after welding or zero area
  int duplicate_faces = 0;        ///< dropped: same three vertices as an earlier face (either winding)
  int flipped_faces = 0;          ///< re-wound to agree with their neighbours / face outwards
  int components = 0;             ///< edge-connected components
  int boundary_edges = 0;         ///< edges with one face (holes)
  int non_manifold_edges = 0;     ///< edges with three or more faces
  int non_manifold_vertices = 0;  ///< vertices whose faces form more than one fan
  int orientation_conflicts = 0;  ///< manifold edges whose two faces could not be made to agree
  int self_intersections = -1;    ///< intersecting face pairs found (capped); -1 when not checked
  double signed_volume = 0.0;     ///< divergence-theorem volume of the cleaned mesh

  /// Closed, edge- and vertex-manifold, consistently oriented: the divergence theorem gives its volume.
  bool watertight() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0 &&
           orientation_conflicts == 0;
  }
  /// Every edge has two faces wound against each other: the divergence theorem gives the enclosed volume
  /// (overlaps of self-intersecting parts count twice), even with pinched vertices.
  bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0 && orientation_conflicts == 0; }
  /// Watertight and free of self-intersections: the sign of the closest feature's pseudo-normal is
  /// the inside/outside answer (Baerentzen and Aanaes 2005).
  bool pseudo_normal_sign_valid() const { return watertight() && self_intersections == 0; }
  /// One line per defect ("12 boundary edges (edges with one face)"), empty when there is none.
  std::vector<std::string> defects() const;
  /// One line per repair done.
  std::vector<std::string> repairs() const;
};

/// Welds vertices, drops degenerate and duplicate faces and unused vertices, orients faces consistently
/// across manifold edges and each closed component outwards (positive volume) unless it lies inside
/// another component (a cavity keeps its winding), and fills `report` (self_intersections is left at -1;
/// the ObjectModel checks that). Throws InputError for non-finite vertices or face indices out of range; the
/// result may be empty when every face was degenerate.
TriangleMesh repair_mesh(const TriangleMesh& mesh, const RepairOptions& options, MeshReport& report);

/// Counts boundary and non-manifold edges, non-manifold vertices and components of `mesh` without changing
/// it (fills those fields of `report`).
void analyse_topology(const TriangleMesh& mesh, MeshReport& report);

/// Divergence-theorem volume (positive for outward faces of a closed mesh).
double signed_mesh_volume(const TriangleMesh& mesh);

}  // namespace dexsynth
