dexsynth_add_test(test_dro_recovery SOURCES test_recovery.cpp LIBS dexsynth::dro)
dexsynth_add_test(test_dro_refine SOURCES test_refine.cpp LIBS dexsynth::dro)
