# benchmarks for sim/: env steps/s of BatchEnv (fast and plain) and of the Box2D ReferenceEnv
if(IR2L_BOX2D_REFERENCE)
  add_executable(bench_sim bench_sim.cc)
  target_link_libraries(bench_sim PRIVATE ir2l_sim ir2l_sim_reference benchmark::benchmark)
endif()
