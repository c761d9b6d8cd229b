# GoogleTest suites, one folder per library; files mirror the sources they test.
add_subdirectory(common)
add_subdirectory(kernels)
add_subdirectory(sim)
add_subdirectory(io)
add_subdirectory(apps)
add_subdirectory(rl)
if(IR2L_CUDA)
  add_subdirectory(cuda)
endif()

# one format for the tree (.clang-format; scripts/format.sh applies it): skipped (77) without
# clang-format 14
find_program(IR2L_CLANG_FORMAT clang-format)
if(IR2L_CLANG_FORMAT)
  add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/format.sh --check)
  set_tests_properties(format PROPERTIES ENVIRONMENT "CLANG_FORMAT=${IR2L_CLANG_FORMAT}" SKIP_RETURN_CODE 77)
endif()

# the build-time git revision (cmake/GitRevision.cmake) on throw-away repositories: skipped (77)
# without git
add_test(NAME git_revision COMMAND ${PROJECT_SOURCE_DIR}/tests/cmake/git_revision_test.sh ${CMAKE_COMMAND}
                                   ${PROJECT_SOURCE_DIR}/cmake/GitRevision.cmake)
set_tests_properties(git_revision PROPERTIES SKIP_RETURN_CODE 77)
