find_package(HDF5 REQUIRED COMPONENTS C CXX)

# HDF5 grasp files and generic tables: what synthesis writes and simulation reads, linkable without MuJoCo.
dexsynth_add_module(io
  SOURCES src/global_heap_check.cpp src/grasp_file.cpp src/hdf5_table.cpp
  PUBLIC dexsynth::kinematics Eigen3::Eigen
  PRIVATE hdf5::hdf5)
