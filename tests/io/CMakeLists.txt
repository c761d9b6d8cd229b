# rollout files: export checked by h5py, a writer killed mid-run, bad input
ir2l_add_test_suite(ir2l_io_tests ir2l_io)
if(TARGET ir2l_io_tests)
  target_compile_definitions(ir2l_io_tests PRIVATE IR2L_IO_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endif()
