find_package(mujoco 2.2 CONFIG REQUIRED)
find_package(ccd CONFIG REQUIRED)  # libccd-dev: MuJoCo's MPR, called by collision.cpp
find_package(nlohmann_json CONFIG REQUIRED)

# Offscreen pictures need OSMesa (libosmesa6-dev) and libpng (libpng-dev): on by default when found.
find_library(DEXSYNTH_OSMESA_LIBRARY OSMesa)
find_path(DEXSYNTH_OSMESA_INCLUDE_DIR GL/osmesa.h)
find_package(PNG QUIET)
if(DEXSYNTH_OSMESA_LIBRARY AND DEXSYNTH_OSMESA_INCLUDE_DIR AND PNG_FOUND)
  set(_dexsynth_rendering_default ON)
else()
  set(_dexsynth_rendering_default OFF)
endif()
option(DEXSYNTH_WITH_RENDERING "Build `dexsynth render` (MuJoCo offscreen rendering through OSMesa, PNG via libpng)"
       ${_dexsynth_rendering_default})

# The MuJoCo fast paths (src/blas.cpp, src/collision.cpp; dexsynth/sim/fast_paths.h) reproduce MuJoCo
# 2.2.2's own code bit for bit and take its place (functions defined again, its collision table): on by
# default only for that version. Off, they are not compiled: MuJoCo's own code runs.
if(mujoco_VERSION VERSION_EQUAL 2.2.2)
  set(_dexsynth_fastpaths_default ON)
else()
  set(_dexsynth_fastpaths_default OFF)
endif()
option(DEXSYNTH_MUJOCO_FASTPATHS
       "MuJoCo 2.2.2's linear algebra and convex collision evaluated faster (same bits; checked at run time)"
       ${_dexsynth_fastpaths_default})
if(DEXSYNTH_MUJOCO_FASTPATHS AND NOT mujoco_VERSION VERSION_EQUAL 2.2.2)
  message(WARNING "DEXSYNTH_MUJOCO_FASTPATHS with MuJoCo ${mujoco_VERSION}: they reproduce 2.2.2; "
                  "the run-time self-check will keep them off")
endif()
message(STATUS "dexsynth: MuJoCo ${mujoco_VERSION}, fast paths ${DEXSYNTH_MUJOCO_FASTPATHS}")

set(DEXSYNTH_SIM_SOURCES
  src/sim_object.cpp src/protocol.cpp src/grasp_controller.cpp src/scene.cpp src/validator.cpp
  src/closing.cpp src/results_file.cpp src/fast_paths.cpp)
if(DEXSYNTH_MUJOCO_FASTPATHS)
  list(APPEND DEXSYNTH_SIM_SOURCES src/collision.cpp src/blas.cpp)
endif()
if(DEXSYNTH_WITH_RENDERING)
  if(NOT (DEXSYNTH_OSMESA_LIBRARY AND DEXSYNTH_OSMESA_INCLUDE_DIR AND PNG_FOUND))
    message(FATAL_ERROR "DEXSYNTH_WITH_RENDERING needs libosmesa6-dev and libpng-dev")
  endif()
  list(APPEND DEXSYNTH_SIM_SOURCES src/render.cpp)
else()
  list(APPEND DEXSYNTH_SIM_SOURCES src/render_unavailable.cpp)
endif()
message(STATUS "dexsynth: rendering ${DEXSYNTH_WITH_RENDERING}")

dexsynth_add_module(sim
  SOURCES ${DEXSYNTH_SIM_SOURCES}
  PUBLIC dexsynth::io dexsynth::kinematics dexsynth::geometry Eigen3::Eigen
  PRIVATE mujoco::mujoco ccd ${CMAKE_DL_LIBS} nlohmann_json::nlohmann_json TBB::tbb)
# These reproduce MuJoCo's arithmetic bit for bit: no fused multiply-adds, whatever -march a user sets.
set_source_files_properties(src/collision.cpp src/blas.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
target_compile_definitions(dexsynth_sim PRIVATE DEXSYNTH_MUJOCO_FASTPATHS=$<BOOL:${DEXSYNTH_MUJOCO_FASTPATHS}>)
if(DEXSYNTH_WITH_RENDERING)
  target_include_directories(dexsynth_sim PRIVATE ${DEXSYNTH_OSMESA_INCLUDE_DIR})
  target_link_libraries(dexsynth_sim PRIVATE ${DEXSYNTH_OSMESA_LIBRARY} PNG::PNG)
endif()
