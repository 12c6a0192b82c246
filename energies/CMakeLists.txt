dexsynth_add_module(energies
  SOURCES src/object_field.cpp src/object_model_field.cpp src/terms.cpp src/grasp_energy.cpp
  PUBLIC dexsynth::kinematics dexsynth::geometry)
