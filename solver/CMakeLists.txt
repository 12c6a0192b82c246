find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)

dexsynth_add_module(solver
  SOURCES src/problem.cpp src/ipopt_adapter.cpp src/nlopt_adapter.cpp src/synthesis.cpp src/options_json.cpp src/closing_poses.cpp
          src/ma27/dense_ma27.cpp
  PUBLIC dexsynth::energies TBB::tbb
  PRIVATE PkgConfig::IPOPT NLopt::nlopt nlohmann_json::nlohmann_json)
