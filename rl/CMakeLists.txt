# rl: actor-critic towers, instinct composition, normalizers, rollouts, PPO, the IR²L phases,
# evaluation, checkpoints and run logging. Uses sim and kernels.
file(GLOB ir2l_rl_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ir2l_rl ${ir2l_rl_sources})
target_include_directories(ir2l_rl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ir2l_rl PUBLIC ir2l_sim ir2l_kernels nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus
                      OpenMP::OpenMP_CXX)
target_compile_definitions(ir2l_rl PRIVATE IR2L_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
