# Google Benchmark targets: speed is measured here and by `ir2l bench`, never by tests.
add_subdirectory(kernels)
add_subdirectory(sim)
