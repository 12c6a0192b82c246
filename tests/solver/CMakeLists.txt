dexsynth_add_test(test_solvers SOURCES test_solvers.cpp LIBS dexsynth::solver)
dexsynth_add_test(test_synthesis SOURCES test_synthesis.cpp LIBS dexsynth::solver)
