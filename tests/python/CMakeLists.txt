# The Python module's tests (pytest, Debian's python3-pytest), one ctest entry per file: python.<name>.
# They import the package assembled in build/python, run the built command line (DEXSYNTH_CLI) as the
# independent reference, and read the shared assets from DEXSYNTH_ASSETS like the C++ tests.
set(python_tests hand object energies refine validate errors options threads)
foreach(name ${python_tests})
  add_test(NAME python.${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${name} PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;DEXSYNTH_CLI=$<TARGET_FILE:dexsynth>;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
endforeach()
# The threads test times two calls against one: alone, so other tests do not share its cores.
set_tests_properties(python.threads PROPERTIES RUN_SERIAL TRUE)
