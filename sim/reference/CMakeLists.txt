# sim/reference: the same worlds on Box2D 2.4.1, the physics twin for tests and benchmarks only.
find_package(box2d REQUIRED)
file(GLOB IR2L_REFERENCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ir2l_sim_reference ${IR2L_REFERENCE_SOURCES})
target_link_libraries(ir2l_sim_reference PUBLIC ir2l_sim box2d::box2d)
