// BF16 arithmetic of the towers' GEMMs: the precision switch, rounding, and the one defined order of
// operations that every BF16 path (plain twin, emulation, AVX512-BF16, AMX) reproduces bit for bit.
//
// Precision::kBf16 rounds both GEMM inputs (weights and activations, or dZ and X in the backward) to
// BF16 and accumulates in FP32. Everything else (bias, activation, loss, gradients of the loss,
// grad-norm, Adam, master weights) stays FP32. The result of one output element is defined as
//
//   acc = daz(c0)                       c0: the bias (or C when accumulating, else +0)
//   for k = 0 .. K-1:                   in K order, one element at a time (pairs (2j, 2j+1): 2j first)
//     acc = ftz(fma(daz(bf16(a_k)), daz(bf16(b_k)), acc))     one rounding, to nearest even
//   acc = acc + 0.0f                    (turns an exact -0 into +0: the zero padding of K)
//   then the activation in FP32 (tanh), as in the FP32 path.
//
// bf16(x) rounds to nearest even (NaN stays NaN, quieted); daz() reads a denormal as a zero of the
// same sign; ftz() flushes a result below FLT_MIN in magnitude to a zero of the same sign. The product
// of two BF16 numbers is exact in FP32 (8 × 8 significant bits), so a fused multiply-add and a
// multiply followed by an add give the same result: this is the order that AMX's TDPBF16PS documents
// (element 2j of a pair first, then 2j+1, each accumulation rounded, DAZ and FTZ); AVX512-BF16's
// VDPBF16PS documents the odd element first, so its packing swaps the two halves of every pair. The
// emulation runs the FP32 micro-kernel on inputs rounded while packing, with MXCSR's FTZ and DAZ set
// around the K loop. See kernels/README.md, "BF16".
#pragma once

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

namespace ir2l::kernels {

enum class Precision : std::uint8_t { kFp32, kBf16 };

const char* precision_name(Precision p);  // "fp32", "bf16"
// "fp32" / "bf16" -> true and sets *out; anything else -> false
bool parse_precision(const std::string& s, Precision* out);

// the BF16 bits of x, rounded to nearest even (NaN: quiet NaN with x's sign and top payload bits)
inline std::uint16_t bf16_bits(float x) {
  const std::uint32_t u = std::bit_cast<std::uint32_t>(x);
  if ((u & 0x7FFFFFFFu) > 0x7F800000u) return static_cast<std::uint16_t>((u >> 16) | 0x0040u);
  const std::uint32_t r = u + 0x7FFFu + ((u >> 16) & 1u);
  return static_cast<std::uint16_t>(r >> 16);
}
inline float bf16_to_float(std::uint16_t b) { return std::bit_cast<float>(static_cast<std::uint32_t>(b) << 16); }
// x rounded to the nearest BF16 number, as a float (low 16 bits zero)
inline float bf16_round(float x) { return bf16_to_float(bf16_bits(x)); }

inline float bf16_daz(float x) { return std::fabs(x) < FLT_MIN ? std::copysign(0.0f, x) : x; }
inline float bf16_ftz(float x) { return bf16_daz(x); }

// p[i] = bf16_round(p[i]) for i < n (vectorised; the packs of the emulation)
void bf16_round_inplace(float* p, std::size_t n);

// one step of the defined chain (a, b already BF16 values)
inline float bf16_fma_step(float a, float b, float acc) {
  return bf16_ftz(std::fma(bf16_daz(a), bf16_daz(b), bf16_daz(acc)));
}

// Which unit runs the BF16 GEMMs. kEmulated runs everywhere; the others where the CPU (and, for AMX,
// the OS) supports them. All give the same bits (the defined order above).
enum class Bf16Path : std::uint8_t { kEmulated, kAvx512Bf16, kAmx };

const char* bf16_path_name(Bf16Path p);  // "emulated", "avx512bf16", "amx"
bool bf16_path_available(Bf16Path p);    // the CPU has it (AMX: and the OS granted the tile state)
Bf16Path bf16_best_path();               // the fastest available
// the path the BF16 GEMMs take now: the best one unless overridden (tests, bench, IR2L_BF16_PATH)
Bf16Path bf16_active_path();
// overrides the path for the whole process (an unavailable one throws std::invalid_argument)
void set_bf16_path(Bf16Path p);
void reset_bf16_path();  // back to the best one (or IR2L_BF16_PATH)

}  // namespace ir2l::kernels
