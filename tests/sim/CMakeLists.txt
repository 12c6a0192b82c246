find_package(mujoco 2.2 CONFIG REQUIRED)

dexsynth_add_test(test_sim SOURCES test_sim.cpp LIBS dexsynth::sim mujoco::mujoco)
dexsynth_add_test(test_sim_controller SOURCES test_controller.cpp LIBS dexsynth::sim)
