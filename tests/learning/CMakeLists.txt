dexsynth_add_test(test_dro_net SOURCES test_dro_net.cpp LIBS dexsynth::learning)
dexsynth_add_test(test_dro_training SOURCES test_dro_training.cpp LIBS dexsynth::learning dexsynth::dro)
dexsynth_add_test(test_shipped_model SOURCES test_shipped_model.cpp LIBS dexsynth::learning dexsynth::dro dexsynth::dataset)

# --init dro:MODEL from the command line (tests/learning/test_network_init.sh): dexsynth hands the command
# to dexsynth-learn; the same bytes on 1 thread, 2 threads and 2 shards; other starts refused on resume.
add_test(NAME network_init_command_line
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_network_init.sh $<TARGET_FILE:dexsynth>
          ${PROJECT_SOURCE_DIR}/assets/demo_hand/demo_hand.urdf ${CMAKE_CURRENT_BINARY_DIR}/network_init)
set_tests_properties(network_init_command_line PROPERTIES TIMEOUT 600)
