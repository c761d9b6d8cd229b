// IR2L_HD marks a function that one source compiles for both the CPU and the GPU: __host__
// __device__ under nvcc, nothing for the host compiler. The simulator's per-world rules (sim/) carry
// it so that the CUDA backend (sim/cuda/) runs the plain twin's own code, not a port of it.
#pragma once

#if defined(__CUDACC__)
#define IR2L_HD __host__ __device__
#else
#define IR2L_HD
#endif
