dexsynth_add_test(test_hand_model SOURCES test_hand_model.cpp LIBS dexsynth::kinematics)
