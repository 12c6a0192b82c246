// libFuzzer target: the mesh reader (assimp, and dexsynth's own OBJ fallback) on arbitrary bytes in a file
// named with DEXSYNTH_FUZZ_MESH_EXTENSION (obj, stl, ply: one target each, fuzz/CMakeLists.txt).

#include "dexsynth/geometry/triangle_mesh.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = dexsynth::fuzz::write_input(data, size, DEXSYNTH_FUZZ_MESH_EXTENSION);
  dexsynth::fuzz::expect_only_input_errors([&] {
    const dexsynth::TriangleMesh mesh = dexsynth::load_mesh(path);
    // What later steps assume of an accepted mesh: finite vertices, faces that index them.
    for (int f = 0; f < mesh.num_faces(); ++f)
      for (int k = 0; k < 3; ++k)
        if (mesh.faces(f, k) < 0 || mesh.faces(f, k) >= mesh.num_vertices()) std::abort();
    if (!mesh.vertices.allFinite()) std::abort();
  });
  return 0;
}
