# FCL appears only here, as the baseline the exact query is measured against.
find_package(fcl 0.7 CONFIG REQUIRED)

add_executable(bench_object_sdf bench_object_sdf.cpp)
target_link_libraries(bench_object_sdf PRIVATE dexsynth::geometry dexsynth_bench_support fcl)
