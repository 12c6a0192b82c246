find_package(benchmark CONFIG REQUIRED)

# Benchmarks share fixtures that load real hands and objects from DEXSYNTH_ASSETS (bench_support.h).
add_library(dexsynth_bench_support INTERFACE)
target_include_directories(dexsynth_bench_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dexsynth_bench_support INTERFACE
  DEXSYNTH_DEFAULT_ASSETS="${PROJECT_SOURCE_DIR}/../shared/assets")
target_link_libraries(dexsynth_bench_support INTERFACE benchmark::benchmark dexsynth_warnings)

add_subdirectory(geometry)
add_subdirectory(energies)
add_subdirectory(kinematics)
add_subdirectory(solver)
add_subdirectory(dro)
add_subdirectory(sim)
if(DEXSYNTH_WITH_TORCH)
  add_subdirectory(learning)
endif()
