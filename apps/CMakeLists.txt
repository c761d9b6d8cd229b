# the ir2l command line: thin mains over library code
add_executable(ir2l main.cc cmd_replay.cc cmd_rollout.cc cmd_train.cc cmd_pipeline.cc cmd_eval.cc cmd_bench.cc bench_bf16.cc bench_env.cc bench_logging.cc bench_report.cc cmd_sweep.cc cmd_checkpoint.cc interrupt.cc rollout_loop.cc
                    run_recorder.cc pipeline_plots.cc)
target_link_libraries(ir2l PRIVATE ir2l_rl ir2l_io CLI11::CLI11)
target_compile_definitions(ir2l PRIVATE IR2L_VERSION="${PROJECT_VERSION}" IR2L_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# the git revision recorded in run folders and HDF5 files: generated/git_revision.h, refreshed at
# every build (cmake/GitRevision.cmake), not frozen at configure time
set(IR2L_REVISION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/git_revision.h)
add_custom_target(ir2l_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${IR2L_REVISION_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${IR2L_REVISION_HEADER}
  COMMENT "git revision" VERBATIM)
add_dependencies(ir2l ir2l_git_revision)
target_include_directories(ir2l PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# ir2l sweep --mpi: the only file that includes mpi.h; without MPI, --mpi is a one-line error
if(IR2L_MPI)
  target_sources(ir2l PRIVATE sweep_mpi.cc)
  target_link_libraries(ir2l PRIVATE MPI::MPI_CXX)
  target_compile_definitions(ir2l PRIVATE IR2L_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
else()
  target_compile_definitions(ir2l PRIVATE IR2L_HAVE_MPI=0)
endif()
