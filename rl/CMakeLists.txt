# rl: actor-critic towers, instinct composition, PPO, the IR²L phases. Uses sim and kernels.
add_library(ir2l_rl INTERFACE)
target_link_libraries(ir2l_rl INTERFACE ir2l_sim ir2l_kernels)
