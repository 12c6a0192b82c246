dexsynth_add_test(test_energy_terms SOURCES test_terms.cpp LIBS dexsynth::energies)
