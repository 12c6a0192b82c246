dexsynth_add_test(test_dro_recovery SOURCES test_recovery.cpp LIBS dexsynth::dro)
dexsynth_add_test(test_dro_refine SOURCES test_refine.cpp LIBS dexsynth::dro)
# The command line on bad input: a clear error, nothing written (needs the dexsynth program).
add_test(NAME dro_cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh $<TARGET_FILE:dexsynth>)
set_tests_properties(dro_cli_bad_input PROPERTIES TIMEOUT 300)
