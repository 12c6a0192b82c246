dexsynth_add_test(test_shape SOURCES test_shape.cpp LIBS dexsynth::geometry)
dexsynth_add_test(test_procedural SOURCES test_procedural.cpp LIBS dexsynth::geometry)
dexsynth_add_test(test_object_model SOURCES test_object_model.cpp LIBS dexsynth::geometry)
dexsynth_add_test(test_mesh_input SOURCES test_mesh_input.cpp LIBS dexsynth::geometry)
