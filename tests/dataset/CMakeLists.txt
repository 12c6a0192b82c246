find_package(nlohmann_json CONFIG REQUIRED)
dexsynth_add_test(test_dataset SOURCES test_dataset.cpp LIBS dexsynth::dataset nlohmann_json::nlohmann_json)

# The command-line pipeline: kill -9 and resume, and the same bytes on 1 thread, 2 threads, 2 shards and
# mpirun -np 2 (tests/dataset/test_pipeline.sh).
add_test(NAME dataset_pipeline_resume_and_identity
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pipeline.sh $<TARGET_FILE:dexsynth>
          ${PROJECT_SOURCE_DIR}/assets/demo_hand/demo_hand.urdf ${CMAKE_CURRENT_BINARY_DIR}/pipeline
          ${DEXSYNTH_WITH_MPI})
# 600 s, or DEXSYNTH_TEST_TIMEOUT where longer (scripts/sanitize.sh: 3000 s; under TSan it runs past 600 s).
set(pipeline_timeout 600)
if(DEXSYNTH_TEST_TIMEOUT GREATER pipeline_timeout)
  set(pipeline_timeout ${DEXSYNTH_TEST_TIMEOUT})
endif()
set_tests_properties(dataset_pipeline_resume_and_identity PROPERTIES TIMEOUT ${pipeline_timeout})

# Python users: h5py opens a built dataset; shapes, names and values checked against the C++ side.
add_test(NAME dataset_python_h5py
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_dataset_python.py $<TARGET_FILE:dexsynth>
          ${PROJECT_SOURCE_DIR}/assets/demo_hand/demo_hand.urdf ${CMAKE_CURRENT_BINARY_DIR}/python)
set_tests_properties(dataset_python_h5py PROPERTIES TIMEOUT 600)
