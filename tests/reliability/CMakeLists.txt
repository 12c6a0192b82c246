# Reliability under bad input and faults (docs/RELIABILITY.md).

# The command line on the bad inputs of bad_inputs.tsv (made at run time by make_bad_inputs.sh): the
# table's exit status, a clear message naming the input and field, and no output left behind.
add_test(NAME reliability_bad_inputs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.sh $<TARGET_FILE:dexsynth>
          ${PROJECT_SOURCE_DIR}/assets/demo_hand/demo_hand.urdf ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.tsv)
set_tests_properties(reliability_bad_inputs PROPERTIES TIMEOUT 900)

# NaN and infinity reaching the simulation and the synthesis: per-grasp failures, the batch unharmed.
dexsynth_add_test(test_numerical_faults SOURCES test_numerical_faults.cpp LIBS dexsynth::sim dexsynth::solver)

# The inputs fuzzing found (tests/reliability/regressions/), through the readers of the normal build.
find_package(HDF5 REQUIRED COMPONENTS C)
dexsynth_add_test(test_reader_regressions SOURCES test_reader_regressions.cpp
                  LIBS dexsynth::io dexsynth::geometry hdf5::hdf5)
