#include "dexsynth/dataset/object_set.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/procedural.h"

namespace dexsynth {
namespace {

namespace fs = std::filesystem;

bool is_mesh(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
  return extension == ".stl" || extension == ".obj" || extension == ".ply" || extension == ".off";
}

std::string safe(std::string text) {
  for (char& c : text)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_')) c = '_';
  return text;
}

ObjectSource mesh_object(const fs::path& mesh, const std::string& collection) {
  const fs::path absolute = fs::absolute(mesh).lexically_normal();
  return {safe(collection) + "+" + safe(mesh.stem().string()), absolute.string()};
}

// The folder holding the object folder NAME/ of NAME.ext (contactdb for contactdb/apple/apple.stl), else
// the folder holding the mesh.
std::string collection_of(const fs::path& mesh) {
  const fs::path folder = fs::absolute(mesh).lexically_normal().parent_path();
  return (folder.filename() == mesh.stem() ? folder.parent_path() : folder).filename().string();
}

ObjectSource procedural_object(const std::string& spec) {
  ProceduralShape::parse(spec);  // refuses a bad spec here, naming it
  return {"builtin+" + safe(spec), spec};
}

std::vector<ObjectSource> folder_objects(const fs::path& folder) {
  std::vector<fs::path> meshes;
  for (auto it = fs::recursive_directory_iterator(folder, fs::directory_options::follow_directory_symlink);
       it != fs::recursive_directory_iterator(); ++it) {
    const fs::path& path = it->path();
    if (it->is_directory() && path.filename() == "collision") {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file() || !is_mesh(path)) continue;
    // An object folder NAME/NAME.ext, or a loose mesh directly in the given folder.
    if (path.parent_path().filename() == path.stem() || path.parent_path() == folder) meshes.push_back(path);
  }
  std::sort(meshes.begin(), meshes.end());
  std::vector<ObjectSource> objects;
  for (const fs::path& mesh : meshes) objects.push_back(mesh_object(mesh, collection_of(mesh)));
  require_input(!objects.empty(),
                "--objects '" + folder.string() +
                    "': no object in this folder (expected NAME/NAME.stl|obj|ply or mesh files)");
  return objects;
}

std::vector<ObjectSource> list_objects(const fs::path& list) {
  std::ifstream in(list);
  require_input(in.good(), "--objects '" + list.string() + "': cannot read the list file");
  std::vector<ObjectSource> objects;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    line.erase(0, line.find_first_not_of(" \t\r"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty()) continue;
    std::string entry = line;
    const fs::path relative = list.parent_path() / line;
    if (!fs::path(line).is_absolute() && fs::exists(relative)) entry = relative.string();
    try {
      for (ObjectSource& object : resolve_objects(entry)) objects.push_back(std::move(object));
    } catch (const InputError& error) {
      throw InputError("--objects '" + list.string() + "', line " + std::to_string(number) + ": " +
                       error.what());
    }
  }
  require_input(!objects.empty(), "--objects '" + list.string() + "': the list names no object");
  return objects;
}

}  // namespace

std::vector<ObjectSource> builtin_objects(int count) {
  static const char* const kSpecs[kNumBuiltinObjects] = {"sphere:0.03",
                                                         "sphere:0.04",
                                                         "sphere:0.05",
                                                         "sphere:0.035",
                                                         "box:0.05,0.05,0.05",
                                                         "box:0.07,0.07,0.07",
                                                         "box:0.04,0.06,0.12",
                                                         "box:0.03,0.08,0.16",
                                                         "box:0.10,0.05,0.02",
                                                         "cylinder:0.02,0.10",
                                                         "cylinder:0.03,0.12",
                                                         "cylinder:0.04,0.08",
                                                         "cylinder:0.015,0.15",
                                                         "cylinder:0.05,0.03",
                                                         "capsule:0.02,0.08",
                                                         "capsule:0.03,0.06",
                                                         "ellipsoid:0.06,0.04,0.03",
                                                         "ellipsoid:0.05,0.05,0.025",
                                                         "ellipsoid:0.08,0.03,0.03",
                                                         "torus:0.04,0.015",
                                                         "torus:0.05,0.02",
                                                         "superquadric:0.04,0.04,0.04,0.3,0.3",
                                                         "superquadric:0.05,0.03,0.03,0.5,1.0",
                                                         "superquadric:0.03,0.03,0.06,0.4,1.0"};
  require_input(count >= 1 && count <= kNumBuiltinObjects,
                "builtin:" + std::to_string(count) + ": there are 1 to " +
                    std::to_string(kNumBuiltinObjects) + " built-in objects");
  std::vector<ObjectSource> objects;
  for (int i = 0; i < count; ++i) objects.push_back(procedural_object(kSpecs[i]));
  return objects;
}

std::vector<ObjectSource> resolve_objects(const std::string& argument) {
  require_input(!argument.empty(), "--objects: empty argument");
  if (argument == "builtin") return builtin_objects();
  if (argument.rfind("builtin:", 0) == 0) {
    const std::string count = argument.substr(8);
    require_input(!count.empty() && count.find_first_not_of("0123456789") == std::string::npos,
                  "--objects '" + argument + "': expected builtin:N with N in 1.." +
                      std::to_string(kNumBuiltinObjects));
    return builtin_objects(std::stoi(count));
  }
  const fs::path path(argument);
  if (fs::is_directory(path)) return folder_objects(path);
  if (fs::is_regular_file(path)) {
    if (is_mesh(path)) return {mesh_object(path, collection_of(path))};
    return list_objects(path);
  }
  if (argument.find(':') != std::string::npos) return {procedural_object(argument)};
  throw InputError("--objects '" + argument +
                   "': no such file or folder (and not builtin:N or a procedural spec such as sphere:0.04)");
}

std::vector<ObjectSource> resolve_objects(const std::vector<std::string>& arguments) {
  std::vector<ObjectSource> objects;
  std::set<std::string> names;
  for (const std::string& argument : arguments)
    for (ObjectSource& object : resolve_objects(argument)) {
      require_input(names.insert(object.name).second, "--objects: two objects are named '" + object.name +
                                                          "' (the second from '" + object.source +
                                                          "'); names must be unique");
      objects.push_back(std::move(object));
    }
  require_input(!objects.empty(), "--objects: no object given");
  return objects;
}

}  // namespace dexsynth
