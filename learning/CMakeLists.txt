# The learned D(R,O) network on libtorch (docs/LEARNING.md). Added only with DEXSYNTH_WITH_TORCH.
dexsynth_add_module(learning
  SOURCES src/config.cpp src/encoders.cpp src/distance_kernel.cpp src/dro_net.cpp src/training_data.cpp
    src/training.cpp src/inference.cpp
  PUBLIC dexsynth::core dexsynth::kinematics dexsynth::dataset dexsynth::dro
  PRIVATE TBB::tbb)
# The public headers hold torch::nn modules, so torch is a public dependency. Only in the build tree: the
# installed package config does not find Torch yet (docs/LEARNING.md), and an exported reference to the
# imported `torch` target would break find_package(dexsynth) for every user, not only those of learning.
target_link_libraries(dexsynth_learning PUBLIC "$<BUILD_INTERFACE:${TORCH_LIBRARIES}>")
separate_arguments(dexsynth_torch_cxx_flags UNIX_COMMAND "${TORCH_CXX_FLAGS}")
target_compile_options(dexsynth_learning PUBLIC ${dexsynth_torch_cxx_flags})
