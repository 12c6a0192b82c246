find_package(nlohmann_json CONFIG REQUIRED)

dexsynth_add_module(dataset
  SOURCES src/object_set.cpp src/synthesis_table.cpp src/shard.cpp src/run_folder.cpp src/build.cpp
          src/filter.cpp src/stats.cpp src/dro_export.cpp
  PUBLIC dexsynth::io dexsynth::solver dexsynth::sim
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(dexsynth_dataset PRIVATE DEXSYNTH_VERSION="${PROJECT_VERSION}")
if(DEXSYNTH_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(dexsynth_dataset PRIVATE MPI::MPI_CXX)
  target_compile_definitions(dexsynth_dataset PRIVATE DEXSYNTH_HAVE_MPI)
endif()
message(STATUS "dexsynth: MPI ${DEXSYNTH_WITH_MPI}")
