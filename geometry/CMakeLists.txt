find_package(assimp CONFIG REQUIRED)

dexsynth_add_module(geometry
  SOURCES src/triangle_mesh.cpp src/shape.cpp
  PUBLIC dexsynth::core Eigen3::Eigen
  PRIVATE assimp::assimp)
