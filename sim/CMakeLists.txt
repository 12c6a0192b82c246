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

set(DEXSYNTH_SIM_SOURCES
  src/sim_object.cpp src/protocol.cpp src/grasp_controller.cpp src/scene.cpp src/validator.cpp
  src/closing.cpp src/results_file.cpp src/collision.cpp src/blas.cpp)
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
if(DEXSYNTH_WITH_RENDERING)
  target_include_directories(dexsynth_sim PRIVATE ${DEXSYNTH_OSMESA_INCLUDE_DIR})
  target_link_libraries(dexsynth_sim PRIVATE ${DEXSYNTH_OSMESA_LIBRARY} PNG::PNG)
endif()
