# A user's project: finds an installed dexsynth and links its modules.
cmake_minimum_required(VERSION 3.22)
project(dexsynth_consumer LANGUAGES CXX)
find_package(dexsynth REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE dexsynth::kinematics)
target_compile_definitions(consumer PRIVATE DEMO_HAND="${dexsynth_ASSETS_DIR}/demo_hand/demo_hand.urdf")

# Writing grasp files needs io/ and solver/ only, not the simulator (run_consumer_test.cmake checks).
add_executable(grasp_writer grasp_writer.cpp)
target_link_libraries(grasp_writer PRIVATE dexsynth::io dexsynth::solver)
target_compile_definitions(grasp_writer PRIVATE DEMO_HAND="${dexsynth_ASSETS_DIR}/demo_hand/demo_hand.urdf")
