find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

add_executable(dexsynth main.cpp hand_commands.cpp object_commands.cpp sim_commands.cpp generate_command.cpp
  dataset_commands.cpp synthesis_cli.cpp dro_commands.cpp run_cli.cpp)
target_link_libraries(dexsynth PRIVATE dexsynth::kinematics CLI11::CLI11 nlohmann_json::nlohmann_json dexsynth_warnings)
target_link_libraries(dexsynth PRIVATE dexsynth::sim dexsynth::solver dexsynth::dataset dexsynth::dro dexsynth::io TBB::tbb)
target_compile_definitions(dexsynth PRIVATE DEXSYNTH_VERSION="${PROJECT_VERSION}"
  DEXSYNTH_SOURCE_SCRIPTS="${PROJECT_SOURCE_DIR}/scripts")
install(TARGETS dexsynth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/export_dro.py ${PROJECT_SOURCE_DIR}/scripts/plot_dataset.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/dexsynth/scripts)
# The learned network's commands (`dexsynth dro train|predict` run it): their own program, so that only
# they load libtorch.
if(DEXSYNTH_WITH_TORCH)
  add_executable(dexsynth-learn learning_commands.cpp synthesis_cli.cpp run_cli.cpp)
  target_link_libraries(dexsynth-learn PRIVATE dexsynth::learning dexsynth::dro dexsynth::dataset dexsynth::io
    CLI11::CLI11 nlohmann_json::nlohmann_json dexsynth_warnings)
  target_compile_definitions(dexsynth-learn PRIVATE DEXSYNTH_VERSION="${PROJECT_VERSION}")
  install(TARGETS dexsynth-learn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
