# GoogleTest suites, one folder per library; files mirror the sources they test.
add_subdirectory(common)
add_subdirectory(kernels)
add_subdirectory(sim)
add_subdirectory(io)
add_subdirectory(apps)
add_subdirectory(rl)
