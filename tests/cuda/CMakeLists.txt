# GPU parity tests (IR2L_CUDA): sim/cuda and kernels/cuda against their CPU twins. Each test skips
# itself without a CUDA device; CTest label `gpu` (exclude with `ctest -LE gpu`).
file(GLOB cuda_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(ir2l_cuda_tests ${cuda_test_sources})
target_link_libraries(ir2l_cuda_tests PRIVATE ir2l_sim_cuda ir2l_kernels_cuda GTest::gtest GTest::gtest_main)
gtest_discover_tests(ir2l_cuda_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS gpu)
