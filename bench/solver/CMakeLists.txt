add_executable(synthesis_bench synthesis_bench.cpp)
target_link_libraries(synthesis_bench PRIVATE dexsynth_bench_support dexsynth::solver)

# The standalone reproduction of what two Ipopt solves at once share (docs/SYNTHESIS.md, "Ipopt in parallel"):
# Ipopt, sequential MUMPS' C interface and the dense MA27-interface solver, nothing else of dexsynth.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_library(DMUMPS_SEQ dmumps_seq REQUIRED)
add_executable(ipopt_threads_repro ipopt_threads_repro.cpp)
target_include_directories(ipopt_threads_repro PRIVATE /usr/include/mumps_seq)
target_link_libraries(ipopt_threads_repro PRIVATE dexsynth::solver PkgConfig::IPOPT ${DMUMPS_SEQ} dexsynth_warnings)
