# kernels/cuda (IR2L_CUDA): the GPU twins of kernels/ (dense, Adam, Gaussian head, PPO loss, towers).
# Host logic (checks, coefficients, cuBLAS calls) in .cc files compiled by g++ with the project's
# warnings; the kernels in launch.cu. Uses kernels/ for the shared structs and the Mlp layout.
add_library(ir2l_kernels_cuda blas.cc dense.cc optim.cc gaussian_head.cc ppo_loss.cc tower.cc launch.cu)
target_link_libraries(ir2l_kernels_cuda PUBLIC ir2l_kernels CUDA::cudart CUDA::cublas PRIVATE ir2l_cuda_flags)
