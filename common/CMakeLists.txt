# common: the few header-only pieces that both leaves (kernels, sim) need: the counter-based RNG and
# error reporting. Depends on nothing.
add_library(ir2l_common INTERFACE)
target_include_directories(ir2l_common INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(ir2l_common INTERFACE ir2l_flags)
