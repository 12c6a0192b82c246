find_package(nlohmann_json CONFIG REQUIRED)

dexsynth_add_module(energies
  SOURCES src/object_field.cpp src/object_model_field.cpp src/terms.cpp src/grasp_energy.cpp src/hand_collision.cpp src/nonnegative_least_squares.cpp
  PUBLIC dexsynth::kinematics dexsynth::geometry
  PRIVATE nlohmann_json::nlohmann_json)
