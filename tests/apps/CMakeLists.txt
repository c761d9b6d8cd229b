# end-to-end tests of the ir2l command line: they run the built binary
ir2l_add_test_suite(ir2l_apps_tests ir2l_sim ir2l_io nlohmann_json::nlohmann_json)
if(TARGET ir2l_apps_tests)
  add_dependencies(ir2l_apps_tests ir2l)
  target_compile_definitions(ir2l_apps_tests PRIVATE IR2L_BINARY="$<TARGET_FILE:ir2l>"
                             IR2L_APPS_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  if(IR2L_MPI)  # tests/apps/sweep_cli_test.cc runs `ir2l sweep --mpi` under it
    target_compile_definitions(ir2l_apps_tests PRIVATE IR2L_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
endif()

# analysis/pool_instincts.py's stratified permutation test against exact enumeration (numpy only)
add_test(NAME analysis.pool_instincts COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pool_instincts_check.py
                                              ${PROJECT_SOURCE_DIR}/analysis)
