find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_executable(dexsynth main.cpp hand_commands.cpp object_commands.cpp sim_commands.cpp generate_command.cpp)
target_link_libraries(dexsynth PRIVATE dexsynth::kinematics CLI11::CLI11 nlohmann_json::nlohmann_json dexsynth_warnings)
target_link_libraries(dexsynth PRIVATE dexsynth::sim dexsynth::solver TBB::tbb)
target_compile_definitions(dexsynth PRIVATE DEXSYNTH_VERSION="${PROJECT_VERSION}")
install(TARGETS dexsynth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
