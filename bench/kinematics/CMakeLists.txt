# dexsynth's FK and Jacobians against MuJoCo on the same URDFs. The MuJoCo loader is header-only and lives
# with the tests (tests/support/mujoco_urdf.h), which use it too.
find_package(mujoco 2.2 CONFIG REQUIRED)
add_executable(kinematics_bench kinematics_bench.cpp)
target_include_directories(kinematics_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(kinematics_bench PRIVATE dexsynth_bench_support dexsynth::kinematics mujoco::mujoco)
