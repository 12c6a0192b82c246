find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

add_library(dexsynth_test_support INTERFACE)
target_include_directories(dexsynth_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dexsynth_test_support INTERFACE
  DEXSYNTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEXSYNTH_DEFAULT_ASSETS="${PROJECT_SOURCE_DIR}/../shared/assets")
target_link_libraries(dexsynth_test_support INTERFACE GTest::gtest_main dexsynth_warnings)

# Seconds one test may run. Sanitizer builds run several times slower (scripts/sanitize.sh raises it).
set(DEXSYNTH_TEST_TIMEOUT 300 CACHE STRING "Time limit of one GoogleTest test, seconds")

# dexsynth_add_test(NAME SOURCES ... LIBS ...): one GoogleTest binary, each TEST its own ctest entry.
function(dexsynth_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE dexsynth_test_support ${ARG_LIBS})
  # Listed when ctest runs (PRE_TEST), in its environment: tests over the shared assets (DEXSYNTH_ASSETS) are
  # then never lost to a build made without it.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST PROPERTIES TIMEOUT ${DEXSYNTH_TEST_TIMEOUT})
endfunction()

add_subdirectory(geometry)
add_subdirectory(kinematics)
add_subdirectory(energies)
add_subdirectory(solver)
add_subdirectory(dro)
add_subdirectory(sim)
add_subdirectory(dataset)
add_subdirectory(reliability)
if(DEXSYNTH_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(DEXSYNTH_WITH_TORCH)
  add_subdirectory(learning)
endif()

# A user's project finds the installed package and links the modules (tests/consumer).
# It is compiled with this build's own flags: a program without the sanitizers cannot load libraries built
# with them (scripts/sanitize.sh), as a user's project would not mix them either.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          "-DCONSUMER_CXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DCONSUMER_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
          -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_check
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600)
