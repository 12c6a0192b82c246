// Mesh files in every supported format, bad input with clear errors, and the clean-up steps.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/mesh_repair.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/geometry/procedural.h"
#include "test_support.h"

namespace dexsynth {
namespace {

std::filesystem::path write_file(const std::string& name, const std::string& contents) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("dexsynth_geometry_" + name);
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

// A tetrahedron with outward faces: volume 1/6 of the unit corner.
const char* kTetraObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

std::string binary_stl(const TriangleMesh& mesh) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "dexsynth_geometry_written.stl";
  write_binary_stl(mesh, path);
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string ascii_stl(const TriangleMesh& mesh) {
  std::string out = "solid tetra\n";
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = mesh.vertices.row(mesh.faces(f, k));
      out += "   vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
             std::to_string(v.z()) + "\n";
    }
    out += "  endloop\n endfacet\n";
  }
  return out + "endsolid tetra\n";
}

std::string ascii_ply(const TriangleMesh& mesh) {
  std::string out = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(mesh.num_vertices()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(mesh.num_faces()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int v = 0; v < mesh.num_vertices(); ++v)
    out += std::to_string(mesh.vertices(v, 0)) + " " + std::to_string(mesh.vertices(v, 1)) + " " +
           std::to_string(mesh.vertices(v, 2)) + "\n";
  for (int f = 0; f < mesh.num_faces(); ++f)
    out += "3 " + std::to_string(mesh.faces(f, 0)) + " " + std::to_string(mesh.faces(f, 1)) + " " +
           std::to_string(mesh.faces(f, 2)) + "\n";
  return out;
}

ObjectOptions quick() {
  ObjectOptions options;
  options.build_grid = false;
  return options;
}

/// The message of the InputError `load` throws (fails the test when it throws nothing).
std::string error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

TEST(MeshInput, EveryFormatGivesTheSameSolid) {
  const TriangleMesh tetra = load_mesh(write_file("tetra.obj", kTetraObj));
  for (const auto& [name, contents] :
       std::vector<std::pair<std::string, std::string>>{{"tetra.obj", kTetraObj},
                                                        {"tetra_binary.stl", binary_stl(tetra)},
                                                        {"tetra_ascii.stl", ascii_stl(tetra)},
                                                        {"tetra.ply", ascii_ply(tetra)}}) {
    const ObjectModel model = ObjectModel::from_mesh_file(write_file(name, contents), quick());
    EXPECT_EQ(model.mesh().num_faces(), 4) << name;
    EXPECT_EQ(model.mesh().num_vertices(), 4) << name;  // STL repeats vertices: merged
    EXPECT_TRUE(model.report().watertight()) << name;
    EXPECT_NEAR(model.mass_properties().volume, 1.0 / 6.0, 1e-6) << name;
    EXPECT_NEAR(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), -0.1, 1e-6) << name;
    EXPECT_NEAR(model.signed_distance(Eigen::Vector3d(-1, 0.2, 0.2)), 1.0, 1e-6) << name;
  }
  // Scale in metres: a file in millimetres.
  ObjectOptions millimetres = quick();
  millimetres.scale.setConstant(0.001);
  EXPECT_NEAR(ObjectModel::from_mesh_file(write_file("tetra_mm.obj", kTetraObj), millimetres)
                  .mass_properties()
                  .volume,
              1e-9 / 6.0, 1e-18);
}

// write_binary_stl read back by assimp (not by dexsynth's code): the same triangles at float precision, in
// the same winding (face normals point out: the enclosed volume stays positive), and a clear error when
// the file cannot be written.
TEST(MeshInput, WrittenBinaryStlReadsBackThroughAssimp) {
  const TriangleMesh torus =
      ObjectModel::procedural(ProceduralShape::parse("torus:0.05,0.015"), 24, quick()).mesh();
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "dexsynth_geometry_torus.stl";
  write_binary_stl(torus, path);
  EXPECT_EQ(std::filesystem::file_size(path), 84u + 50u * torus.num_faces());
  const TriangleMesh back = load_mesh(path);
  ASSERT_EQ(back.num_faces(), torus.num_faces());
  double max_error = 0.0;
  for (int f = 0; f < torus.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      max_error =
          std::max(max_error, (back.vertices.row(back.faces(f, k)) - torus.vertices.row(torus.faces(f, k)))
                                  .cwiseAbs()
                                  .maxCoeff());
  EXPECT_LT(max_error, 1e-8);  // float32 of values under 0.07 m
  EXPECT_NEAR(back.surface_area(), torus.surface_area(), 1e-6 * torus.surface_area());
  EXPECT_NEAR(ObjectModel::from_mesh(back, "torus back", quick()).mass_properties().volume,
              ObjectModel::from_mesh(torus, "torus", quick()).mass_properties().volume, 1e-9);
  EXPECT_THROW(write_binary_stl(torus, "/nonexistent-folder/torus.stl"), std::system_error);
}

TEST(MeshInput, ObjGroupsArePieces) {
  const std::string two =
      std::string("o first\n") + kTetraObj +
      "o second\nv 2 0 0\nv 3 0 0\nv 2 1 0\nv 2 0 1\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
  const std::filesystem::path path = write_file("two.obj", two);
  EXPECT_EQ(load_mesh_pieces(path).size(), 2u);
  const ObjectModel model = ObjectModel::from_mesh_file(path, quick());
  EXPECT_EQ(model.num_file_pieces(), 2);
  EXPECT_EQ(model.report().components, 2);
  EXPECT_NEAR(model.mass_properties().volume, 2.0 / 6.0, 1e-12);
}

TEST(MeshInput, ObjWithDanglingTextureIndicesLoads) {
  // As in the YCB meshes: faces name texture coordinates and normals that the file does not define.
  const std::filesystem::path path =
      write_file("dangling.obj",
                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1/1/1 3/3/3 2/2/2\nf 1/1/1 2/2/2 4/4/4\n"
                 "f 1/1/1 4/4/4 3/3/3\nf 2/2/2 3/3/3 4/4/4\n");
  EXPECT_NEAR(ObjectModel::from_mesh_file(path, quick()).mass_properties().volume, 1.0 / 6.0, 1e-12);
}

TEST(MeshInput, BadInputGivesClearErrors) {
  const std::filesystem::path missing = std::filesystem::temp_directory_path() / "dexsynth_no_such_mesh.obj";
  std::string message = error_of([&] { ObjectModel::from_mesh_file(missing); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;

  const std::filesystem::path empty = write_file("empty.stl", "");
  message = error_of([&] { ObjectModel::from_mesh_file(empty); });
  EXPECT_NE(message.find(empty.string()), std::string::npos) << message;
  EXPECT_NE(message.find("empty"), std::string::npos) << message;

  const std::filesystem::path unknown =
      write_file("mesh.xyz", "this is not a mesh format anyone knows\n1 2 3\n");
  message = error_of([&] { ObjectModel::from_mesh_file(unknown); });
  EXPECT_NE(message.find(unknown.string()), std::string::npos) << message;
  EXPECT_NE(message.find("cannot be read"), std::string::npos) << message;

  const std::filesystem::path nan_vertex = write_file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  message = error_of([&] { ObjectModel::from_mesh_file(nan_vertex); });
  EXPECT_NE(message.find(nan_vertex.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not finite"), std::string::npos) << message;

  const std::filesystem::path out_of_range = write_file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  message = error_of([&] { ObjectModel::from_mesh_file(out_of_range); });
  EXPECT_NE(message.find(out_of_range.string()), std::string::npos) << message;
  EXPECT_NE(message.find("vertex 9"), std::string::npos) << message;

  const std::filesystem::path flat =
      write_file("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n");
  message = error_of([&] { ObjectModel::from_mesh_file(flat); });
  EXPECT_NE(message.find(flat.string()), std::string::npos) << message;
  EXPECT_NE(message.find("degenerate"), std::string::npos) << message;

  const std::filesystem::path no_faces = write_file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  message = error_of([&] { ObjectModel::from_mesh_file(no_faces); });
  EXPECT_NE(message.find(no_faces.string()), std::string::npos) << message;

  // In memory: the same rules, named after the mesh.
  TriangleMesh bad = load_mesh(write_file("tetra2.obj", kTetraObj));
  bad.vertices(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { ObjectModel::from_mesh(bad, "my mesh"); }).find("my mesh"), std::string::npos);
  bad = load_mesh(write_file("tetra3.obj", kTetraObj));
  bad.faces(1, 2) = 17;
  EXPECT_NE(error_of([&] { ObjectModel::from_mesh(bad, "my mesh"); }).find("vertex 17"), std::string::npos);
}

// How a test writes a PLY, independently of the reader: one scalar type for the coordinates, extra
// properties and elements that the reader must read past, and the face list's count and index types.
struct PlyLayout {
  std::string format = "ascii";  // or binary_little_endian, binary_big_endian
  std::string coordinate = "double";
  std::string list_count = "uchar";
  std::string list_index = "int";
  bool extras = false;  // normals and a colour per vertex, an 'edge' element, a texture list per face
};

void put_binary(std::string& out, const void* value, int size, bool big_endian) {
  std::string bytes(static_cast<const char*>(value), size);
  if (big_endian) std::reverse(bytes.begin(), bytes.end());
  out += bytes;
}

/// `value` written as PLY type `type` (the names of PlyLayout) in `layout`'s format.
void put_value(std::string& out, double value, const std::string& type, const PlyLayout& layout) {
  if (layout.format == "ascii") {
    char text[40];
    std::snprintf(text, sizeof text, "%.17g ", value);
    out += text;
    return;
  }
  const bool big = layout.format == "binary_big_endian";
  if (type == "double" || type == "float64") {
    put_binary(out, &value, 8, big);
  } else if (type == "float" || type == "float32") {
    const float v = static_cast<float>(value);
    put_binary(out, &v, 4, big);
  } else if (type == "uchar" || type == "uint8") {
    const std::uint8_t v = static_cast<std::uint8_t>(value);
    put_binary(out, &v, 1, big);
  } else if (type == "ushort" || type == "uint16") {
    const std::uint16_t v = static_cast<std::uint16_t>(value);
    put_binary(out, &v, 2, big);
  } else if (type == "int" || type == "int32") {
    const std::int32_t v = static_cast<std::int32_t>(value);
    put_binary(out, &v, 4, big);
  } else if (type == "uint" || type == "uint32") {
    const std::uint32_t v = static_cast<std::uint32_t>(value);
    put_binary(out, &v, 4, big);
  } else {
    ADD_FAILURE() << "put_value: no type " << type;
  }
}

/// `polygons` over `vertices` as a PLY file of `layout`.
std::string ply_file(const Points3& vertices, const std::vector<std::vector<int>>& polygons,
                     const PlyLayout& layout) {
  const auto& c = layout.coordinate;
  std::string out = "ply\r\nformat " + layout.format + " 1.0\r\ncomment written by test_mesh_input\r\n";
  out += "element vertex " + std::to_string(vertices.rows()) + "\nproperty " + c + " x\n";
  if (layout.extras) out += "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n";
  out += "property " + c + " y\nproperty " + c + " z\n";
  if (layout.extras) out += "element edge 2\nproperty int vertex1\nproperty int vertex2\n";
  out += "element face " + std::to_string(polygons.size()) + "\n";
  if (layout.extras) out += "property list uchar float texcoord\n";
  out += "property list " + layout.list_count + " " + layout.list_index + " vertex_indices\nend_header\n";
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    put_value(out, vertices(v, 0), c, layout);
    if (layout.extras)
      for (const auto& [value, type] : std::vector<std::pair<double, std::string>>{
               {0.25, "float"}, {-0.5, "float"}, {1.0, "float"}, {200, "uchar"}})
        put_value(out, value, type, layout);
    put_value(out, vertices(v, 1), c, layout);
    put_value(out, vertices(v, 2), c, layout);
    if (layout.format == "ascii") out += "\n";
  }
  if (layout.extras)
    for (int edge = 0; edge < 2; ++edge) {
      put_value(out, edge, "int", layout);
      put_value(out, edge + 1, "int", layout);
    }
  for (const std::vector<int>& polygon : polygons) {
    if (layout.extras) {
      put_value(out, 2, "uchar", layout);
      put_value(out, 0.5, "float", layout);
      put_value(out, 0.75, "float", layout);
    }
    put_value(out, static_cast<double>(polygon.size()), layout.list_count, layout);
    for (int index : polygon) put_value(out, index, layout.list_index, layout);
    if (layout.format == "ascii") out += "\n";
  }
  return out;
}

// dexsynth's own PLY reader against assimp's STL reader: a real object, read by assimp from its STL, written
// as PLY in each encoding and with properties and elements to read past, reads back as the same triangles
// (exactly where the coordinates are doubles, to float precision where they are floats).
TEST(MeshInput, PlyInEveryEncodingReadsTheSameTrianglesAsTheStl) {
  const TriangleMesh stl = load_mesh(testing::shared_assets() / "objects/contactdb/apple/apple.stl");
  ASSERT_GT(stl.num_faces(), 100);
  std::vector<std::vector<int>> triangles;
  for (int f = 0; f < stl.num_faces(); ++f)
    triangles.push_back({stl.faces(f, 0), stl.faces(f, 1), stl.faces(f, 2)});
  std::vector<PlyLayout> layouts(6);
  layouts[1].format = "binary_little_endian";
  layouts[1].extras = true;
  layouts[2].format = "binary_big_endian";
  layouts[2].coordinate = "float64";
  layouts[2].list_count = "ushort";
  layouts[2].list_index = "uint";
  layouts[3].extras = true;
  layouts[3].list_index = "uint32";
  layouts[4].format = "binary_little_endian";
  layouts[4].coordinate = "float";
  layouts[5].format = "binary_big_endian";
  layouts[5].coordinate = "float32";
  layouts[5].extras = true;
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    const PlyLayout& layout = layouts[l];
    SCOPED_TRACE(layout.format + " " + layout.coordinate + " list " + layout.list_count + " " +
                 layout.list_index + (layout.extras ? " with extras" : ""));
    const TriangleMesh ply = load_mesh(
        write_file("apple_" + std::to_string(l) + ".ply", ply_file(stl.vertices, triangles, layout)));
    ASSERT_EQ(ply.num_vertices(), stl.num_vertices());
    ASSERT_EQ(ply.faces, stl.faces);
    const bool floats = layout.coordinate == "float" || layout.coordinate == "float32";
    EXPECT_LE((ply.vertices - stl.vertices).cwiseAbs().maxCoeff(), floats ? 1e-7 : 0.0);
  }
  // Scaled as the other readers scale.
  const TriangleMesh millimetres =
      load_mesh(write_file("apple_mm.ply", ply_file(stl.vertices, triangles, layouts[1])),
                Eigen::Vector3d::Constant(1000.0));
  EXPECT_LE((millimetres.vertices - 1000.0 * stl.vertices).cwiseAbs().maxCoeff(), 1e-9);
}

// Polygons become fans: a unit cube of six quads holds volume 1 (closed form), and reads as assimp reads the
// same quads from an OBJ.
TEST(MeshInput, PlyPolygonsAreFans) {
  Points3 corners(8, 3);
  for (int v = 0; v < 8; ++v) corners.row(v) << (v & 1), ((v >> 1) & 1), ((v >> 2) & 1);
  const std::vector<std::vector<int>> quads = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                               {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::string obj;
  for (int v = 0; v < 8; ++v)
    obj += "v " + std::to_string(corners(v, 0)) + " " + std::to_string(corners(v, 1)) + " " +
           std::to_string(corners(v, 2)) + "\n";
  for (const auto& quad : quads)
    obj += "f " + std::to_string(quad[0] + 1) + " " + std::to_string(quad[1] + 1) + " " +
           std::to_string(quad[2] + 1) + " " + std::to_string(quad[3] + 1) + "\n";
  const ObjectModel from_ply =
      ObjectModel::from_mesh_file(write_file("cube.ply", ply_file(corners, quads, {})), quick());
  const ObjectModel from_obj = ObjectModel::from_mesh_file(write_file("cube.obj", obj), quick());
  EXPECT_EQ(from_ply.mesh().num_faces(), 12);
  EXPECT_TRUE(from_ply.report().watertight());
  EXPECT_NEAR(from_ply.mass_properties().volume, 1.0, 1e-12);
  EXPECT_NEAR(from_obj.mass_properties().volume, 1.0, 1e-12);
  EXPECT_NEAR(from_ply.mesh().surface_area(), from_obj.mesh().surface_area(), 1e-12);
}

// Every malformed PLY is refused naming the file and what broke: the header line, or the element, the entry
// and the property.
TEST(MeshInput, BadPlyNamesTheElementEntryAndProperty) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  const std::string vertices = "0 0 0\n1 0 0\n0 1 0\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {header + vertices + "3 0 1", "face 0, property 'vertex_indices': the file ends here"},
      {header + vertices + "3 0 1 7\n", "face 0 refers to vertex 7 but the file has 3 vertices"},
      {header + "0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n", "vertex 1, property 'y': 'abc' is not a number"},
      {header + vertices + "-3 0 1 2\n", "face 0, property 'vertex_indices': '-3' is not an integer"},
      {header + vertices + "3 0 1.5 2\n", "'1.5' is not an integer of the declared type"},
      {header + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "vertex 1 is not finite"},
      {header + "0 0 0\n1e9 0 0\n0 1 0\n3 0 1 2\n", "vertex 1 at (1e+09, 0, 0) is beyond"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "format 'binary_middle_endian' is not ascii"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", "type 'half' is not one of"},
      {"ply\nformat ascii 1.0\nproperty float x\nend_header\n", "a property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\nend_header\n1 0\n",
       "a list's count type 'float' is not an integer type"},
      {"ply\nelement vertex 0\nend_header\n", "has no 'format' line"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
       "lacks one of the scalar properties x, y, z"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "end_header\n" +
           vertices,
       "contains no triangles"},
      {"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar float vertex_indices\nend_header\n" +
           vertices + "3 0 1 2\n",
       "no integer list 'vertex_indices'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nbogus line\nend_header\n",
       "line 5 ('bogus line'): 'bogus' is not format, element"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n" +
           std::string(20, '\0'),
       "claims 3 entries, more than the file's 20 bytes"},
      {"plx\nformat ascii 1.0\nend_header\n", "not a PLY file"},
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const std::filesystem::path path = write_file("bad_" + std::to_string(c) + ".ply", cases[c].first);
    const std::string message = error_of([&] { load_mesh(path); });
    EXPECT_NE(message.find("mesh '" + path.string() + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(cases[c].second), std::string::npos) << "case " << c << ": " << message;
  }
}

TriangleMesh tetrahedron() {
  TriangleMesh tetra;
  tetra.vertices.resize(4, 3);
  tetra.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tetra.faces.resize(4, 3);
  tetra.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return tetra;
}

TEST(MeshRepair, WeldsDropsAndOrients) {
  const TriangleMesh tetra = tetrahedron();
  // Unshare every vertex (as STL stores them), flip one face, duplicate one, add a degenerate one.
  TriangleMesh soup;
  soup.vertices.resize(3 * 6, 3);
  soup.faces.resize(6, 3);
  for (int f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k) {
      soup.vertices.row(3 * f + k) = tetra.vertices.row(tetra.faces(f, k));
      soup.faces(f, k) = 3 * f + k;
    }
  std::swap(soup.faces(2, 1), soup.faces(2, 2));  // wound the wrong way
  soup.vertices.middleRows(12, 3) = soup.vertices.middleRows(0, 3);
  soup.faces.row(4) << 12, 13, 14;  // a duplicate of face 0
  soup.vertices.row(15) = soup.vertices.row(0);
  soup.vertices.row(16) = soup.vertices.row(0);
  soup.vertices.row(17) = soup.vertices.row(1);
  soup.faces.row(5) << 15, 16, 17;  // degenerate after welding
  MeshReport report;
  const TriangleMesh clean = repair_mesh(soup, RepairOptions{}, report);
  EXPECT_EQ(clean.num_vertices(), 4);
  EXPECT_EQ(clean.num_faces(), 4);
  EXPECT_EQ(report.merged_vertices, 14);
  EXPECT_EQ(report.duplicate_faces, 1);
  EXPECT_EQ(report.degenerate_faces, 1);
  EXPECT_EQ(report.flipped_faces, 1);
  EXPECT_TRUE(report.watertight());
  EXPECT_NEAR(signed_mesh_volume(clean), 1.0 / 6.0, 1e-12);

  // An inside-out closed mesh is turned outwards.
  TriangleMesh inverted = tetra;
  for (int f = 0; f < 4; ++f) std::swap(inverted.faces(f, 1), inverted.faces(f, 2));
  const TriangleMesh outward = repair_mesh(inverted, RepairOptions{}, report);
  EXPECT_EQ(report.flipped_faces, 4);
  EXPECT_NEAR(signed_mesh_volume(outward), 1.0 / 6.0, 1e-12);
  TriangleMesh broken = tetra;
  broken.faces(0, 0) = 9;
  EXPECT_THROW(repair_mesh(broken, RepairOptions{}, report), InputError);

  // Near-miss vertices weld only with a tolerance.
  TriangleMesh cracked = tetra;
  cracked.vertices.conservativeResize(5, 3);
  cracked.vertices.row(4) = cracked.vertices.row(3) + Eigen::RowVector3d(1e-9, 0, 0);
  cracked.faces(3, 2) = 4;
  repair_mesh(cracked, RepairOptions{}, report);
  EXPECT_GT(report.boundary_edges, 0);
  RepairOptions weld;
  weld.weld_tolerance = 1e-8;
  repair_mesh(cracked, weld, report);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_TRUE(report.watertight());

  // A hole: reported, and the model then signs by winding number.
  TriangleMesh open = tetra;
  open.faces.conservativeResize(3, 3);
  ObjectOptions options = quick();
  const ObjectModel model = ObjectModel::from_mesh(open, "open tetra", options);
  EXPECT_EQ(model.report().boundary_edges, 3);
  EXPECT_EQ(model.sign_rule(), SignRule::kWindingNumber);
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), 0.0);  // w = 3/4 of the closed solid's 1
  EXPECT_GT(model.signed_distance(Eigen::Vector3d(1, 1, 1)), 0.0);
  options.open_mesh = OpenMeshPolicy::kRefuse;
  const std::string message = error_of([&] { ObjectModel::from_mesh(open, "open tetra", options); });
  EXPECT_NE(message.find("open tetra"), std::string::npos) << message;
  EXPECT_NE(message.find("3 boundary edges"), std::string::npos) << message;
}

TEST(MeshRepair, SelfIntersectionsAreFoundAndChangeTheSignRule) {
  // Two overlapping tetrahedra in one mesh: closed, but the pseudo-normal sign would be wrong inside the
  // overlap's hidden walls, so the winding number signs it.
  const std::string two =
      std::string(kTetraObj) +
      "v 0.2 0.2 0.2\nv 1.2 0.2 0.2\nv 0.2 1.2 0.2\nv 0.2 0.2 1.2\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
  const ObjectModel model = ObjectModel::from_mesh_file(write_file("overlap.obj", two), quick());
  EXPECT_GT(model.report().self_intersections, 0);
  EXPECT_TRUE(model.report().closed());
  EXPECT_EQ(model.sign_rule(), SignRule::kWindingNumber);
  // Inside the first tetrahedron, next to a wall of the second that lies inside the first.
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), 0.0);
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.25, 0.25, 0.19)), 0.0);
  EXPECT_GT(model.signed_distance(Eigen::Vector3d(1.0, 1.0, 1.0)), 0.0);
}

}  // namespace
}  // namespace dexsynth
