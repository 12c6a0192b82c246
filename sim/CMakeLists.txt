find_package(mujoco 2.2 CONFIG REQUIRED)
find_package(tinyxml2 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)

set(DEXSYNTH_SIM_SOURCES
  src/sim_object.cpp src/protocol.cpp src/grasp_controller.cpp src/scene.cpp src/validator.cpp
  src/grasp_file.cpp src/closing.cpp)

dexsynth_add_module(sim
  SOURCES ${DEXSYNTH_SIM_SOURCES}
  PUBLIC dexsynth::kinematics dexsynth::geometry Eigen3::Eigen
  PRIVATE mujoco::mujoco tinyxml2::tinyxml2 nlohmann_json::nlohmann_json TBB::tbb hdf5::hdf5)
