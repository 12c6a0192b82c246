#pragma once
// Pieces shared by the mesh readers of triangle_mesh.cpp and ply_file.cpp (not installed).

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/triangle_mesh.h"

namespace dexsynth::detail {

/// Whether `vertex` is finite and within +-1e6 of the origin: no graspable object, in any unit, reaches
/// that far, and a coordinate that does is a corrupt file that would make every later step (hull, volume,
/// distance grid) meaningless or exhaust memory.
bool is_usable_vertex(const Eigen::Vector3d& vertex);

/// Throws InputError(`what` + why `vertex` is not usable).
[[noreturn]] void throw_unusable_vertex(const Eigen::Vector3d& vertex, const std::string& what);

/// Throws unless is_usable_vertex; `what()` names the vertex, and is built only for the message (readers
/// check every vertex of a file).
template <class What>
void require_usable_vertex(const Eigen::Vector3d& vertex, What&& what) {
  if (!is_usable_vertex(vertex)) throw_unusable_vertex(vertex, what());
}

/// Reads a PLY file (ascii, binary_little_endian or binary_big_endian) as one piece: the `vertex`
/// element's x, y, z times `scale`, and the `face` element's `vertex_indices` (or `vertex_index`) lists,
/// polygons as fans; faces of fewer than three corners are skipped, every other element and property is
/// read past. Throws InputError naming the file, the element, the entry and the property for anything
/// else: a header it does not understand, a count the file cannot hold, a number that does not parse, an
/// index out of range, a file that ends early.
std::vector<TriangleMesh> read_ply(const std::filesystem::path& path, const Eigen::Vector3d& scale);

}  // namespace dexsynth::detail
