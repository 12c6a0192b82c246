find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

# The commands both programs offer: dexsynth-learn runs `generate` and `dataset build` with --init dro:MODEL.
add_library(dexsynth_cli_jobs OBJECT generate_command.cpp dataset_commands.cpp sim_commands.cpp synthesis_cli.cpp network_init.cpp
  run_cli.cpp)
target_link_libraries(dexsynth_cli_jobs PUBLIC dexsynth::kinematics dexsynth::sim dexsynth::solver dexsynth::dataset
  dexsynth::dro dexsynth::io TBB::tbb CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE dexsynth_warnings)
target_compile_definitions(dexsynth_cli_jobs PUBLIC DEXSYNTH_VERSION="${PROJECT_VERSION}"
  DEXSYNTH_SOURCE_SCRIPTS="${PROJECT_SOURCE_DIR}/scripts")
add_executable(dexsynth main.cpp hand_commands.cpp object_commands.cpp dro_commands.cpp)
target_link_libraries(dexsynth PRIVATE dexsynth_cli_jobs dexsynth_warnings)
install(TARGETS dexsynth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/export_dro.py ${PROJECT_SOURCE_DIR}/scripts/plot_dataset.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/dexsynth/scripts)
# The learned network's commands (`dexsynth dro train|predict` run it): their own program, so that only
# they load libtorch.
if(DEXSYNTH_WITH_TORCH)
  add_executable(dexsynth-learn learning_commands.cpp)
  target_link_libraries(dexsynth-learn PRIVATE dexsynth_cli_jobs dexsynth::learning dexsynth_warnings)
  install(TARGETS dexsynth-learn RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
