// The BF16 GEMM on the CPU's own BF16 units (internal to kernels/): AVX512-BF16 (VDPBF16PS, a 12 x 32
// register-blocked micro-kernel) and AMX (TDPBF16PS on 2 x 2 tiles of 16 x 16, the bias loaded into
// the accumulator tiles, the +0 and tanh epilogue on the FP32 tiles). Both follow the order that
// kernels/bf16.h defines, so they give the emulation's bits.
//
// Compiled where the compiler targets AVX-512 (an -march=native build on an AVX-512 CPU, or
// -march=sapphirerapids); elsewhere both report unavailable and every BF16 GEMM is emulated.
#pragma once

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

}  // namespace ir2l::kernels
