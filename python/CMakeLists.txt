# The `dexsynth` Python package: python/dexsynth (pure Python) plus the pybind11 extension _dexsynth.
# In the build tree it is assembled in ${CMAKE_CURRENT_BINARY_DIR}/dexsynth, so
#   PYTHONPATH=build/python python3 -c "import dexsynth"
# works; `cmake --install` puts it in DEXSYNTH_PYTHON_INSTALL_DIR (below the prefix).
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation (the work is in the shared libraries; LTO only slowed the link).
pybind11_add_module(dexsynth_python MODULE NO_EXTRAS
  src/module.cpp src/hand.cpp src/object.cpp src/options.cpp src/energies.cpp src/synthesis.cpp
  src/refine.cpp src/sim.cpp src/io.cpp)
target_link_libraries(dexsynth_python PRIVATE dexsynth::core dexsynth::geometry dexsynth::kinematics
  dexsynth::io dexsynth::energies dexsynth::solver dexsynth::dro dexsynth::sim dexsynth::dataset
  dexsynth_warnings)
target_compile_definitions(dexsynth_python PRIVATE DEXSYNTH_VERSION="${PROJECT_VERSION}")
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/dexsynth)
set_target_properties(dexsynth_python PROPERTIES
  OUTPUT_NAME _dexsynth
  LIBRARY_OUTPUT_DIRECTORY ${package_dir})

# The pure-Python files, copied beside the extension when they change.
set(python_files __init__.py __init__.pyi py.typed)
foreach(file ${python_files})
  configure_file(dexsynth/${file} ${package_dir}/${file} COPYONLY)
endforeach()

# Debian's python3 searches <prefix>/lib/python3/dist-packages for prefix /usr (Debian's own packages) and
# <prefix>/lib/python3.X/dist-packages for /usr/local; elsewhere add the folder to PYTHONPATH.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(python_default_dir lib/python3/dist-packages)
else()
  set(python_default_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(DEXSYNTH_PYTHON_INSTALL_DIR ${python_default_dir} CACHE STRING
  "Where `cmake --install` puts the dexsynth package, relative to the prefix")
# From <prefix>/<install dir>/dexsynth to <prefix>/<libdir>.
file(RELATIVE_PATH python_to_lib ${CMAKE_INSTALL_PREFIX}/${DEXSYNTH_PYTHON_INSTALL_DIR}/dexsynth
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
set_target_properties(dexsynth_python PROPERTIES INSTALL_RPATH "$ORIGIN/${python_to_lib}")
install(TARGETS dexsynth_python LIBRARY DESTINATION ${DEXSYNTH_PYTHON_INSTALL_DIR}/dexsynth)
list(TRANSFORM python_files PREPEND dexsynth/)
install(FILES ${python_files} DESTINATION ${DEXSYNTH_PYTHON_INSTALL_DIR}/dexsynth)

# The C++ reference of bench/python/bench_refine.py (the binding's overhead on refine).
add_executable(dexsynth_refine_bench ${PROJECT_SOURCE_DIR}/bench/python/refine_bench.cpp)
target_link_libraries(dexsynth_refine_bench PRIVATE dexsynth::dro dexsynth::dataset dexsynth::io dexsynth_warnings)
