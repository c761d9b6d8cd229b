// Plain twin of gemm: Eigen products on mapped row-major matrices, then std::tanh; for BF16 a scalar
// loop over the order that kernels/bf16.h defines.
#include "kernels/eigen.h"
#include <cmath>

#include "kernels/check.h"
#include "kernels/gemm.h"

namespace ir2l::kernels {
namespace {

// every element as the defined chain: start, K fused multiply-adds of BF16 values (DAZ, FTZ), +0
void gemm_plain_bf16(const GemmArgs& g) {
  for (int i = 0; i < g.M; ++i)
    for (int j = 0; j < g.N; ++j) {
      float& c = g.C[static_cast<long>(i) * g.ldc + j];
      float acc = g.accumulate ? c : g.bias != nullptr ? g.bias[i] : g.bias_cols != nullptr ? g.bias_cols[j] : 0.0f;
      for (int k = 0; k < g.K; ++k) {
        const float a = g.trans_a ? g.A[static_cast<long>(k) * g.lda + i] : g.A[static_cast<long>(i) * g.lda + k];
        const float b = g.trans_b ? g.B[static_cast<long>(j) * g.ldb + k] : g.B[static_cast<long>(k) * g.ldb + j];
        acc = bf16_fma_step(bf16_round(a), bf16_round(b), acc);
      }
      acc = bf16_ftz(acc + 0.0f);
      c = g.act == Activation::kTanh ? std::tanh(acc) : acc;
    }
}

}  // namespace

void gemm_plain(const GemmArgs& g) {
  check_gemm(g, "gemm_plain");
  require(g.packed_a == nullptr && g.packed_b == nullptr, "gemm_plain",
          "reads A and B themselves (no packed_a/packed_b)");
  if (g.precision == Precision::kBf16) {
    gemm_plain_bf16(g);
    return;
  }
  using RM = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using CMap = Eigen::Map<const RM, 0, Eigen::OuterStride<>>;
  using MMap = Eigen::Map<RM, 0, Eigen::OuterStride<>>;
  const CMap a =
      g.trans_a ? CMap(g.A, g.K, g.M, Eigen::OuterStride<>(g.lda)) : CMap(g.A, g.M, g.K, Eigen::OuterStride<>(g.lda));
  const CMap b =
      g.trans_b ? CMap(g.B, g.N, g.K, Eigen::OuterStride<>(g.ldb)) : CMap(g.B, g.K, g.N, Eigen::OuterStride<>(g.ldb));
  MMap c(g.C, g.M, g.N, Eigen::OuterStride<>(g.ldc));
  RM prod;
  if (!g.trans_a && !g.trans_b)
    prod.noalias() = a * b;
  else if (g.trans_a && !g.trans_b)
    prod.noalias() = a.transpose() * b;
  else if (!g.trans_a && g.trans_b)
    prod.noalias() = a * b.transpose();
  else
    prod.noalias() = a.transpose() * b.transpose();
  for (int i = 0; i < g.M; ++i) {
    const float bi = g.bias != nullptr ? g.bias[i] : 0.0f;
    for (int j = 0; j < g.N; ++j) {
      float v = prod(i, j) + bi + (g.bias_cols != nullptr ? g.bias_cols[j] : 0.0f);
      if (g.accumulate) v += c(i, j);
      c(i, j) = g.act == Activation::kTanh ? std::tanh(v) : v;
    }
  }
}

}  // namespace ir2l::kernels
