find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt CONFIG REQUIRED)

dexsynth_add_module(solver
  SOURCES src/problem.cpp src/ipopt_adapter.cpp src/nlopt_adapter.cpp
  PUBLIC dexsynth::energies
  PRIVATE PkgConfig::IPOPT NLopt::nlopt)
