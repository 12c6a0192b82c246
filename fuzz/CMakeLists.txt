# libFuzzer targets for the readers of user files (docs/RELIABILITY.md; run them with scripts/fuzz.sh).
# Configured with -DDEXSYNTH_FUZZ=ON and clang++, which scripts/fuzz.sh does in build-fuzz/, passing
# -fsanitize=fuzzer-no-link,address,undefined in CMAKE_CXX_FLAGS so that every module is instrumented.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DEXSYNTH_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "(scripts/fuzz.sh does)")
endif()
if(NOT CMAKE_CXX_FLAGS MATCHES "fuzzer-no-link")
  message(WARNING "DEXSYNTH_FUZZ: the modules are not instrumented for coverage (CMAKE_CXX_FLAGS lacks "
                  "-fsanitize=fuzzer-no-link); scripts/fuzz.sh sets it")
endif()
find_package(HDF5 REQUIRED COMPONENTS C)

# dexsynth_add_fuzzer(NAME LIBS...): fuzz/NAME.cpp linked with libFuzzer's main.
function(dexsynth_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

dexsynth_add_fuzzer(fuzz_urdf dexsynth::kinematics)
# One mesh target per file type, from one source: the reader picks its parser by the extension.
foreach(extension obj stl ply)
  add_executable(fuzz_mesh_${extension} fuzz_mesh.cpp)
  target_compile_definitions(fuzz_mesh_${extension} PRIVATE DEXSYNTH_FUZZ_MESH_EXTENSION="${extension}")
  target_link_libraries(fuzz_mesh_${extension} PRIVATE dexsynth::geometry)
  target_link_options(fuzz_mesh_${extension} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
dexsynth_add_fuzzer(fuzz_grasp_file dexsynth::io)
dexsynth_add_fuzzer(fuzz_table dexsynth::io)
# The matrix reader alone (dro/src/matrix_file.cpp needs only io and HDF5): the rest of dro, the solvers
# and the energies stay out of this build.
add_executable(fuzz_dro_matrix fuzz_dro_matrix.cpp ${PROJECT_SOURCE_DIR}/dro/src/matrix_file.cpp)
target_include_directories(fuzz_dro_matrix PRIVATE
  $<TARGET_PROPERTY:dexsynth_dro,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(fuzz_dro_matrix PRIVATE dexsynth::io dexsynth::geometry hdf5::hdf5 Eigen3::Eigen)
target_link_options(fuzz_dro_matrix PRIVATE -fsanitize=fuzzer,address,undefined)
