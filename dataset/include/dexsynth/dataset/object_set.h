#pragma once
// Which objects a dataset covers: built-in procedural shapes (no download), every object of a folder,
// or a list file. Each object gets a stable, filesystem-safe name in the paper's "collection+name" form
// (contactdb+apple, ycb+banana, builtin+sphere_0.04), which also seeds its grasps.

#include <string>
#include <vector>

namespace dexsynth {

struct ObjectSource {
  std::string name;    ///< "collection+name"
  std::string source;  ///< a mesh path (absolute) or a procedural spec, as dexsynth generate takes it
};

/// How many built-in objects there are.
inline constexpr int kNumBuiltinObjects = 24;

/// The first `count` (1..24) built-in objects: spheres, boxes, cylinders, capsules, ellipsoids, tori and
/// superquadrics of 3 to 16 cm, sized for hands like Allegro's. Throws InputError outside 1..24.
std::vector<ObjectSource> builtin_objects(int count = kNumBuiltinObjects);

/// Resolves one --objects argument:
///  - "builtin:N" (or "builtin" for all 24);
///  - a folder: every object folder NAME/ holding NAME.stl|obj|ply below it (ContactDB and YCB layouts;
///    collision/ folders are skipped), plus loose mesh files, sorted by path; the collection is the name
///    of the folder that holds the object folder;
///  - a text file (.txt or .list): one entry per line (a mesh path relative to the file, a procedural
///    spec, builtin:N or a folder); '#' starts a comment;
///  - a mesh file or a procedural spec: that one object.
/// Throws InputError for what exists but holds no object, or does not exist.
std::vector<ObjectSource> resolve_objects(const std::string& argument);

/// Every argument resolved in turn; throws InputError when two objects get the same name.
std::vector<ObjectSource> resolve_objects(const std::vector<std::string>& arguments);

}  // namespace dexsynth
