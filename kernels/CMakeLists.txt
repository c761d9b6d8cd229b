# kernels: pure compute over raw arrays (dense layers, activations, Gaussian heads, PPO loss, Adam).
# Knows nothing of worlds or RL. Every fast kernel has a plain twin.
file(GLOB IR2L_KERNELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ir2l_kernels ${IR2L_KERNELS_SOURCES})
target_link_libraries(ir2l_kernels PUBLIC ir2l_common OpenMP::OpenMP_CXX Eigen3::Eigen)
