find_package(HDF5 REQUIRED COMPONENTS C)

dexsynth_add_module(dro
  SOURCES src/matrix.cpp src/multilateration.cpp src/pose_recovery.cpp src/refine.cpp src/tabletop.cpp
          src/matrix_file.cpp
  PUBLIC dexsynth::solver dexsynth::energies dexsynth::kinematics dexsynth::geometry
  PRIVATE dexsynth::io TBB::tbb hdf5::hdf5)
