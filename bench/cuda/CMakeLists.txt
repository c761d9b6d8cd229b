# bench/cuda (IR2L_CUDA): ir2l_gpu_bench, the CUDA backend's throughput as JSON (needs a GPU to run;
# plain executable, no Google Benchmark).
add_executable(ir2l_gpu_bench gpu_bench.cc)
target_link_libraries(ir2l_gpu_bench PRIVATE ir2l_sim_cuda ir2l_kernels_cuda)
