dexsynth_add_test(test_solvers SOURCES test_solvers.cpp LIBS dexsynth::solver)
dexsynth_add_test(test_synthesis SOURCES test_synthesis.cpp LIBS dexsynth::solver)
find_package(nlohmann_json CONFIG REQUIRED)
dexsynth_add_test(test_options_json SOURCES test_options_json.cpp LIBS dexsynth::solver nlohmann_json::nlohmann_json)
