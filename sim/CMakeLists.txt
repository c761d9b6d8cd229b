# sim: batch worlds (parameters, SoA state, physics, lidar, tasks, resets, RNG). No dependency on
# kernels or rl.
file(GLOB IR2L_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ir2l_sim ${IR2L_SIM_SOURCES})
target_link_libraries(ir2l_sim PUBLIC ir2l_common OpenMP::OpenMP_CXX PRIVATE tomlplusplus::tomlplusplus)
