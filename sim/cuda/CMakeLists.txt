# sim/cuda (IR2L_CUDA): the simulator on the GPU, one thread per world, running the plain twin's own
# rules (sim/*_impl.h). --fmad=false: no contraction into FMAs, the GPU rounds like the portable
# scalar CPU build (parity tolerances in docs/CUDA.md).
add_library(ir2l_sim_cuda cuda_batch_env.cu)
target_link_libraries(ir2l_sim_cuda PUBLIC ir2l_sim CUDA::cudart PRIVATE ir2l_cuda_flags)
target_compile_options(ir2l_sim_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
