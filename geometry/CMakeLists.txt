find_package(assimp CONFIG REQUIRED)
# CGAL is header-only; it stays private to the one translation unit that includes it (src/cgal_backend.cpp).
find_package(CGAL 5.5 REQUIRED)

dexsynth_add_module(geometry
  SOURCES src/triangle_mesh.cpp src/ply_file.cpp src/shape.cpp src/mesh_repair.cpp src/winding_number.cpp
          src/mass_properties.cpp src/procedural.cpp src/distance_grid.cpp src/object_model.cpp src/convex_hull.cpp
          src/cgal_backend.cpp
  PUBLIC dexsynth::core Eigen3::Eigen
  PRIVATE assimp::assimp CGAL::CGAL TBB::tbb)
