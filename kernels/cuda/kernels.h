// The GPU twins of kernels/: dense forward / backward (cuBLAS SGEMM + fused element-wise passes),
// Adam and the global gradient norm over flat buffers, the diagonal Gaussian head, the PPO loss of
// MODEL.md §7. Same layouts, arguments and semantics as the CPU functions of the same names
// (kernels/dense.h, optim.h, gaussian_head.h, ppo_loss.h), but every array is a DEVICE pointer and
// the work is queued on blas.stream(); functions that return a host value wait for it. Bad
// arguments throw std::invalid_argument naming the function and the argument, as on the CPU.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "kernels/cuda/blas.h"
#include "kernels/dense.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"

namespace ir2l::kernels::cuda {

// Y = act(W·X + b): one cuBLAS SGEMM (X[D][N] and Y[H][N] feature-major, W[H][D] row-major), then
// bias + activation in one element-wise pass over Y.
void dense_forward(Blas& blas, const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                   int ldy, Activation act);
// kernels::dense_backward on the GPU: dY becomes dZ (tanh' fused with the bias-gradient row sums),
// dW (+)= dZ·Xᵀ and dX = Wᵀ·dZ by cuBLAS.
void dense_backward(Blas& blas, const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy,
                    float* dY, int lddy, Activation act, const DenseGrads& out);

// torch.optim.Adam step t (>= 1) over n parameters; bias corrections in double on the host, as the CPU
void adam_step(Blas& blas, const AdamConfig& c, std::int64_t t, float* p, const float* g, float* m, float* v,
               std::size_t n);
// Σ x² in double (fixed block order); waits
double sum_squares(Blas& blas, const float* x, std::size_t n);
// PyTorch clip_grad_norm_ over device buffers (one global norm); returns it before clipping; waits
float clip_grad_norm(Blas& blas, std::span<const Buffer> grads, float max_norm = 0.5f);

// the diagonal Gaussian head (kernels/gaussian_head.h); logstd is a device array of A floats
void gaussian_log_prob(Blas& blas, const float* mean, int ldm, const float* logstd, const float* actions, int lda,
                       int A, int N, float* logp);
void gaussian_log_prob_backward(Blas& blas, const float* mean, int ldm, const float* logstd, const float* actions,
                                int lda, int A, int N, const float* dlogp, float* dmean, int ldd, float* dlogstd,
                                bool accumulate = false);
// writes the entropy Σ_j (½ + ½ln 2π + logstd_j) to the device float *out
void gaussian_entropy(Blas& blas, const float* logstd, int A, float* out);

// kernels::ppo_loss on the GPU (PpoInputs' arrays are device pointers; entropy is a host value):
// writes dL/dlogp_new and dL/dV (either may be null), returns the loss terms; waits
PpoLoss ppo_loss(Blas& blas, const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue);
// dlogstd[j] −= c_H for j < A (device array)
void ppo_add_entropy_grad(Blas& blas, const PpoConfig& c, float* dlogstd, int A);

}  // namespace ir2l::kernels::cuda
