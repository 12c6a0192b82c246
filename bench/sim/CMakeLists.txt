# Validations per second per core of the physics success test, per hand and protocol.
add_executable(sim_bench sim_bench.cpp)
target_include_directories(sim_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/sim)
target_compile_definitions(sim_bench PRIVATE DEXSYNTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sim_bench PRIVATE dexsynth_bench_support dexsynth::sim)

# Where a validation's time goes inside MuJoCo (stage timers, collision calls per geom-type pair).
find_package(mujoco 2.2 CONFIG REQUIRED)
add_executable(sim_profile sim_profile.cpp)
target_link_libraries(sim_profile PRIVATE dexsynth::sim mujoco::mujoco)
