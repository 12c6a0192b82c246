find_package(urdfdom CONFIG REQUIRED)
find_package(tinyxml2 CONFIG REQUIRED)

dexsynth_add_module(kinematics
  SOURCES src/hand_model.cpp src/forward_kinematics.cpp
  PUBLIC dexsynth::geometry Eigen3::Eigen TBB::tbb
  PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 console_bridge::console_bridge)
