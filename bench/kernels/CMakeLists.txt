# benchmarks for kernels/: fast kernels beside their plain twins, the measured FMA peak, and the three
# workloads of kernels/workloads.h
add_executable(bench_kernels bench_kernels.cc)
target_link_libraries(bench_kernels PRIVATE ir2l_kernels benchmark::benchmark)
