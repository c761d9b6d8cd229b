# the Box2D alignment tests need the reference library; the rest of the suite does not
set(sim_test_libs ir2l_sim)
set(sim_test_exclude "")
if(IR2L_BOX2D_REFERENCE)
  list(APPEND sim_test_libs ir2l_sim_reference)
else()
  set(sim_test_exclude box2d_world_test.cc reference_alignment_test.cc)
endif()
ir2l_add_test_suite(ir2l_sim_tests ${sim_test_libs} EXCLUDE ${sim_test_exclude})
