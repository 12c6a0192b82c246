cmake_minimum_required(VERSION 3.22)
project(dexsynth VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes its C library
include(GNUInstallDirs)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Shared libraries keep each module's private dependencies (urdfdom, assimp, ...) out of users' links.
option(BUILD_SHARED_LIBS "Build the dexsynth modules as shared libraries" ON)
# Relative, so an installed tree works wherever it is unpacked.
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DEXSYNTH_BUILD_TESTS "Build the unit tests" ON)
option(DEXSYNTH_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
# libFuzzer targets of the file readers (fuzz/; clang++ only; scripts/fuzz.sh configures build-fuzz/).
option(DEXSYNTH_FUZZ "Build the libFuzzer targets in fuzz/ (needs CMAKE_CXX_COMPILER=clang++)" OFF)
# The heavy optional parts stay behind these options so the core builds and tests without them. Those not
# written yet say so when turned on instead of silently building nothing.
# MPI is on when Open MPI is installed (scripts/install-deps.sh installs it), like rendering in sim/.
find_package(MPI QUIET COMPONENTS CXX)
option(DEXSYNTH_WITH_MPI "dataset build under mpirun: ranks split the work, rank 0 merges (Open MPI)" ${MPI_CXX_FOUND})
# The Python module is on when Debian's pybind11 (pybind11-dev) and python3-dev are found.
# Debian's interpreter (its numpy, h5py and torch), not another python3 earlier on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 QUIET COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(dexsynth_python_default ON)
else()
  set(dexsynth_python_default OFF)
endif()
# Build trees configured while this option was an OFF placeholder (ON was an error) hold that OFF in their
# cache, not a choice (told apart by the placeholder's help text): drop it, so they get the found-or-not
# default like a new tree. An OFF given with -D keeps.
get_property(dexsynth_python_help CACHE DEXSYNTH_WITH_PYTHON PROPERTY HELPSTRING)
if(dexsynth_python_help STREQUAL "Build the pybind11 module")
  unset(DEXSYNTH_WITH_PYTHON CACHE)
endif()
option(DEXSYNTH_WITH_PYTHON "Build the pybind11 module (python/)" ${dexsynth_python_default})
# The learned D(R,O) network (learning/, docs/LEARNING.md) on libtorch (Debian's libtorch-dev): on where
# libtorch is installed. Only dexsynth-learn and the learning tests link it (it loads about 490 MB of
# libraries); `dexsynth dro train|predict` run dexsynth-learn.
find_package(Torch CONFIG QUIET)
option(DEXSYNTH_WITH_TORCH "Build the libtorch-based learned initialiser (learning/)" ${Torch_FOUND})
if(DEXSYNTH_WITH_TORCH)
  find_package(Torch CONFIG REQUIRED)
endif()
message(STATUS "dexsynth: libtorch (learning/, dexsynth-learn) ${DEXSYNTH_WITH_TORCH}")

include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED CONFIG)

# Flags for our own targets only, so that warnings in third-party headers stay out of the way.
add_library(dexsynth_warnings INTERFACE)
target_compile_options(dexsynth_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-deprecated-copy)
install(TARGETS dexsynth_warnings EXPORT dexsynthTargets)

# dexsynth_add_module(NAME SOURCES ... DEPENDS ...): one namespaced library per folder.
function(dexsynth_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(dexsynth_${name} ${ARG_SOURCES})
  add_library(dexsynth::${name} ALIAS dexsynth_${name})
  set_target_properties(dexsynth_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME dexsynth_${name})
  target_include_directories(dexsynth_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(dexsynth_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE} dexsynth_warnings)
  install(TARGETS dexsynth_${name} EXPORT dexsynthTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(kinematics)
add_subdirectory(io)
add_subdirectory(energies)
add_subdirectory(solver)
add_subdirectory(dro)
add_subdirectory(sim)
add_subdirectory(dataset)
add_subdirectory(apps)
if(DEXSYNTH_WITH_TORCH)
  add_subdirectory(learning)
endif()
if(DEXSYNTH_WITH_PYTHON)
  add_subdirectory(python)
endif()

if(DEXSYNTH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEXSYNTH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(DEXSYNTH_FUZZ)
  add_subdirectory(fuzz)
endif()

install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dexsynth/assets)
# The trained D(R,O) model (docs/LEARNING.md, "The shipped model"): `dro predict --model`, `--init dro:`.
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dexsynth/models)
install(EXPORT dexsynthTargets NAMESPACE dexsynth:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dexsynth)
configure_package_config_file(cmake/dexsynthConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/dexsynthConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dexsynth
  PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dexsynthConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dexsynthConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/dexsynthConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dexsynth)
