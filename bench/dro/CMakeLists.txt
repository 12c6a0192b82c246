add_executable(dro_bench dro_bench.cpp)
target_link_libraries(dro_bench PRIVATE dexsynth_bench_support dexsynth::dro)
