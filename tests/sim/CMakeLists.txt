find_package(mujoco 2.2 CONFIG REQUIRED)

dexsynth_add_test(test_sim SOURCES test_sim.cpp LIBS dexsynth::sim mujoco::mujoco)
dexsynth_add_test(test_sim_controller SOURCES test_controller.cpp LIBS dexsynth::sim)
dexsynth_add_test(test_grasp_file SOURCES test_grasp_file.cpp LIBS dexsynth::sim)
dexsynth_add_test(test_self_penetration SOURCES test_self_penetration.cpp LIBS dexsynth::sim dexsynth::energies)
