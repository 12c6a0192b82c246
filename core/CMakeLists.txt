add_library(dexsynth_core INTERFACE)
add_library(dexsynth::core ALIAS dexsynth_core)
set_target_properties(dexsynth_core PROPERTIES EXPORT_NAME core)
target_include_directories(dexsynth_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexsynth_core INTERFACE Eigen3::Eigen)
# Public headers use C++20 (std::numbers): users compile them as C++20 too.
target_compile_features(dexsynth_core INTERFACE cxx_std_20)
install(TARGETS dexsynth_core EXPORT dexsynthTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
