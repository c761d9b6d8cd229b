// The one matrix-multiply engine behind the dense layers (forward, dW, dX), and its plain twin.
//
//   C[M][Nc] (=, or += when accumulate) op(A)[M][K] · op(B)[K][Nc]  (+ bias[M] per row), then act.
//   op(A) = A stored row-major [M][K] (lda >= K), or with trans_a A stored [K][M] (lda >= M).
//   op(B) = B stored row-major [K][Nc] (ldb >= Nc), or with trans_b B stored [Nc][K] (ldb >= K).
//   C is row-major with ldc >= Nc. bias may be null; with accumulate it must be null.
//
// Fast path (gemm): packed panels, a register-blocked micro-kernel (AVX-512: 12 rows x 32 columns,
// 24 zmm accumulators; AVX2: 6 x 16; scalar: 4 x 4); K <= 1024 accumulated whole in registers (C
// written once), longer K in blocks of 512; column tiles of 128; bias and activation fused into the
// micro-kernel's last K block. Every
// element of C is produced by exactly one task with the same K order whatever the thread count, so
// the result is bit-identical for any number of threads. `parallel` = false runs in the calling
// thread (used inside an enclosing parallel region).
// Plain twin (gemm_plain): Eigen products on mapped matrices, then std::tanh; for Precision::kBf16 a
// scalar loop over the defined order of kernels/bf16.h (bit-identical to every BF16 path before the
// activation).
//
// BF16 (GemmArgs::precision): without packed operands, gemm() runs on the fastest unit available
// (bf16_active_path(): AMX, AVX512-BF16, or the emulation); with packed_a / packed_b on the
// emulation, which gives the same bits. (On AVX512-BF16 the packed towers and tower_infer keep their
// operands packed for that unit instead: kernels/bf16_gemm_hw.h.)
#pragma once

#include <cstddef>

#include "kernels/activation.h"
#include "kernels/bf16.h"

namespace ir2l::kernels {

struct GemmArgs {
  bool trans_a = false, trans_b = false;
  int M = 0, N = 0, K = 0;
  const float* A = nullptr;
  int lda = 0;
  const float* B = nullptr;
  int ldb = 0;
  float* C = nullptr;
  int ldc = 0;
  const float* bias = nullptr;
  Activation act = Activation::kIdentity;
  bool accumulate = false;
  // optional: op(A) already packed by pack_a_matrix (then A/lda are not read)
  const float* packed_a = nullptr;
  // optional: op(B) already packed by pack_b_matrix (then B/ldb are not read; K <= gemm_max_packed_b_k())
  const float* packed_b = nullptr;
  // optional: a bias per column of C (bias_cols[Nc]) instead of per row; not with bias or accumulate
  const float* bias_cols = nullptr;
  // kBf16: A and B rounded to BF16, FP32 accumulation in the order kernels/bf16.h defines (a packed
  // operand must have been packed with the same precision)
  Precision precision = Precision::kFp32;
};

void gemm(const GemmArgs& g, bool parallel = true);
void gemm_plain(const GemmArgs& g);

// op(A) packed into micro-kernel panels once, for reuse across calls / tiles (e.g. a layer's W in
// tower inference). gemm packs A itself when GemmArgs::packed_a is null.
std::size_t packed_a_size(int M, int K);
void pack_a_matrix(const GemmArgs& g, float* out, bool parallel = true);

// Rows [m0, m1) of C, every column, in the calling thread, from an already packed A (g.packed_a must
// be set; m0 a multiple of gemm_row_block()). Every element gets exactly the arithmetic gemm gives it,
// so splitting the rows of one product over threads (small-batch inference: one B tile, the weights
// streamed once) is bit-identical to gemm.
int gemm_row_block();
int gemm_col_block();  // columns of one micro-kernel block (B panel width)
void gemm_rows(const GemmArgs& g, int m0, int m1);

// op(B) packed into micro-kernel panels once (e.g. Wᵀ of a layer run sample-major, rows = samples:
// small-batch inference, kernels/packed_tower.h). Only for K <= gemm_max_packed_b_k() (one K block).
// Every element of C gets the same arithmetic as with B packed by gemm itself.
int gemm_max_packed_b_k();
std::size_t packed_b_size(int N, int K);
void pack_b_matrix(const GemmArgs& g, float* out);

// checks shapes and pointers; throws std::invalid_argument naming `fn` and the argument
void check_gemm(const GemmArgs& g, const char* fn);

}  // namespace ir2l::kernels
