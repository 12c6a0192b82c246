dexsynth_add_test(test_dro_net SOURCES test_dro_net.cpp LIBS dexsynth::learning)
dexsynth_add_test(test_dro_training SOURCES test_dro_training.cpp LIBS dexsynth::learning dexsynth::dro)
