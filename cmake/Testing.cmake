# ir2l_add_test_suite(NAME LIBS... [EXCLUDE files...]): one GoogleTest executable from every
# *_test.cc of the calling folder (less the excluded ones), registered with CTest test by test and
# labelled with the folder's name (kernels, sim, io, rl, apps, common), so a build that compiles only
# some suites runs them with `ctest -L` (scripts/test.sh).
function(ir2l_add_test_suite name)
  cmake_parse_arguments(ARG "" "" "EXCLUDE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  foreach(ex IN LISTS ARG_EXCLUDE)
    list(REMOVE_ITEM sources ${CMAKE_CURRENT_SOURCE_DIR}/${ex})
  endforeach()
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARG_UNPARSED_ARGUMENTS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE IR2L_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  get_filename_component(label ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" LABELS ${label})
endfunction()
