// Dense layers in the feature-major, batch-contiguous layout:
//   X[D][N] (row d = feature d of all N samples, leading dimension ldx >= N),
//   W[H][D] row-major (ld = D), b[H], Y[H][N] = act(W·X + b) (ldy >= N).
// Fast path: the packed SIMD GEMM of gemm.h with bias and activation fused into its epilogue,
// OpenMP over tiles. Plain twin (*_plain): Eigen and std::tanh.
// `precision` kBf16: every product (W·X, dZ·Xᵀ, Wᵀ·dZ) takes BF16 inputs with FP32 accumulation
// (kernels/bf16.h); dZ, db and the activation stay FP32.
#pragma once

#include "kernels/activation.h"
#include "kernels/bf16.h"

namespace ir2l::kernels {

struct DenseShape {
  int in = 0;     // D
  int out = 0;    // H
  int batch = 0;  // N
};

void dense_forward(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y, int ldy,
                   Activation act, Precision precision = Precision::kFp32);
void dense_forward_plain(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                         int ldy, Activation act, Precision precision = Precision::kFp32);
// the same, in the calling thread only (for use inside a parallel region)
void dense_forward_serial(const float* W, const float* b, const DenseShape& s, const float* X, int ldx, float* Y,
                          int ldy, Activation act, Precision precision = Precision::kFp32);

// Backward of Y = act(W·X + b). On entry dY[H][N] (lddy) holds dL/dY; on exit it holds
// dZ = dL/d(W·X + b) (for tanh dZ = dY ⊙ (1 − Y²), fused with the bias gradient db = Σ_n dZ).
// Writes dW[H][D] (ld = D) and db[H] (or adds to them when accumulate), and dX[D][N] = Wᵀ·dZ
// (lddx >= N) unless dX is null. Y is only read for tanh (may be null for identity).
struct DenseGrads {
  float* dW = nullptr;
  float* db = nullptr;
  float* dX = nullptr;  // optional
  int lddx = 0;
  bool accumulate = false;
};
void dense_backward(const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy, float* dY,
                    int lddy, Activation act, const DenseGrads& out, Precision precision = Precision::kFp32);
void dense_backward_plain(const float* W, const DenseShape& s, const float* X, int ldx, const float* Y, int ldy,
                          float* dY, int lddy, Activation act, const DenseGrads& out,
                          Precision precision = Precision::kFp32);

}  // namespace ir2l::kernels
