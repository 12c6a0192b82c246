dexsynth_add_test(test_shape SOURCES test_shape.cpp LIBS dexsynth::geometry)
