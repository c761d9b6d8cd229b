// The BF16 GEMM on the CPU's own BF16 units (internal to kernels/): AVX512-BF16 (VDPBF16PS, a 12 x 32
// register-blocked micro-kernel) and AMX (TDPBF16PS on 2 x 2 tiles of 16 x 16, the bias loaded into
// the accumulator tiles, the +0 and tanh epilogue on the FP32 tiles). Both follow the order that
// kernels/bf16.h defines, so they give the emulation's bits.
//
// Compiled where the compiler targets AVX-512 (an -march=native build on an AVX-512 CPU, or
// -march=sapphirerapids); elsewhere both report unavailable and every BF16 GEMM is emulated.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kernels/gemm.h"

namespace ir2l::kernels {

bool bf16_avx512bf16_available();  // compiled in, CPU has AVX512-BF16 (+F, BW, VL), OS saves ZMM state
bool bf16_amx_available();         // compiled in, CPU has AMX-TILE and AMX-BF16, OS granted tile data

// runs g (precision kBf16, no packed operands) on bf16_active_path() when that is a hardware path and
// returns true; returns false (nothing done) when the emulation must run it
bool bf16_gemm_hardware(const GemmArgs& g, bool parallel);

// the unit's own peak (all `threads` together, GFLOP/s, 1 multiply-add = 2 flops): TDPBF16PS on
// tiles held in registers (AMX) or 12 independent VDPBF16PS chains (AVX512-BF16), median of
// `repeats` runs of about `seconds`; 0 for the emulation (its peak is the FP32 FMA peak)
double bf16_unit_peak_gflops(Bf16Path path, int threads, double seconds = 0.2, int repeats = 5);

// Operands packed once for the AVX512-BF16 micro-kernel (bf16_packed_hw.cc), as the packed towers
// keep a layer's W and Wᵀ (kernels/packed_tower.h): op(A) in panels of 12 rows, op(B) in panels of 32
// columns (gemm_row_block() and gemm_col_block() of an AVX-512 build), each K pair one 32-bit word
// as the unit reads it. The products below run in the calling thread, pack the other operand
// themselves, and give every element of C the bits gemm() gives it. AMX has no packed form here:
// bf16_packed_hw() is true only while AVX512-BF16 is the active path (bf16_active_path()).
bool bf16_packed_hw();
std::size_t bf16_hw_packed_a_words(int M, int K);
void bf16_hw_pack_a(const GemmArgs& g, std::uint32_t* out);  // op(A) of g (A, lda, trans_a, M, K)
std::size_t bf16_hw_packed_b_words(int N, int K);
void bf16_hw_pack_b(const GemmArgs& g, std::uint32_t* out);  // op(B) of g (B, ldb, trans_b, N, K)
std::size_t bf16_hw_packed_b_panel(int n0, int K);           // where column n0's panel starts (n0 % 32 == 0)
// rows [m0, m1) of C (m0 a multiple of 12; m1 one too, or M) from op(A) packed by bf16_hw_pack_a
void bf16_hw_gemm_rows(const GemmArgs& g, const std::uint32_t* packed_a, int m0, int m1);
// all of C from op(B)'s panels starting at `packed_b` (packed by bf16_hw_pack_b)
void bf16_hw_gemm_packed_b(const GemmArgs& g, const std::uint32_t* packed_b);

}  // namespace ir2l::kernels
