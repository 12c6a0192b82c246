dexsynth_add_test(test_hand_model SOURCES test_hand_model.cpp LIBS dexsynth::kinematics)

# FK and Jacobians against MuJoCo loading the same URDFs (tests/support/mujoco_urdf.h).
find_package(mujoco 2.2 CONFIG REQUIRED)
dexsynth_add_test(test_mujoco_fk SOURCES test_mujoco_fk.cpp LIBS dexsynth::kinematics mujoco::mujoco)
