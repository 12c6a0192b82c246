dexsynth_add_test(test_solvers SOURCES test_solvers.cpp LIBS dexsynth::solver)
