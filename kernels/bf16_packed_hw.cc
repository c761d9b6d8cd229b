// Packed operands for the AVX512-BF16 micro-kernel (kernels/bf16_gemm_hw.h): the same packs and
// blocks as the whole GEMM of bf16_gemm_hw.cc, with one operand packed once and kept by the caller.
#include <stdexcept>

#include "kernels/bf16_gemm_hw.h"
#include "kernels/simd.h"  // defines IR2L_KERNELS_AVX512 where the build targets AVX-512

#if defined(IR2L_KERNELS_AVX512)
#include "common/aligned.h"
#include "kernels/bf16_avx512bf16.h"
#endif

namespace ir2l::kernels {

#if !defined(IR2L_KERNELS_AVX512)

namespace {
[[noreturn]] void not_built() {
  throw std::logic_error("bf16_hw packed operands: this build does not target AVX-512 (bf16_packed_hw() is false)");
}
}  // namespace

bool bf16_packed_hw() { return false; }
std::size_t bf16_hw_packed_a_words(int, int) { not_built(); }
void bf16_hw_pack_a(const GemmArgs&, std::uint32_t*) { not_built(); }
std::size_t bf16_hw_packed_b_words(int, int) { not_built(); }
void bf16_hw_pack_b(const GemmArgs&, std::uint32_t*) { not_built(); }
std::size_t bf16_hw_packed_b_panel(int, int) { not_built(); }
void bf16_hw_gemm_rows(const GemmArgs&, const std::uint32_t*, int, int) { not_built(); }
void bf16_hw_gemm_packed_b(const GemmArgs&, const std::uint32_t*) { not_built(); }

#else

using namespace bf16_hw;

namespace {

int pairs(int K) { return (K + 1) / 2; }  // the last one padded with a zero when K is odd
int blocks(int n, int width) { return (n + width - 1) / width; }

}  // namespace

bool bf16_packed_hw() { return bf16_active_path() == Bf16Path::kAvx512Bf16; }

std::size_t bf16_hw_packed_a_words(int M, int K) {
  return static_cast<std::size_t>(blocks(M, kMr)) * static_cast<std::size_t>(pairs(K)) * kMr;
}

void bf16_hw_pack_a(const GemmArgs& g, std::uint32_t* out) {
  const int kp = pairs(g.K);
  for (int mb = 0; mb < blocks(g.M, kMr); ++mb) pack_a_block(g, mb, out + static_cast<long>(mb) * kp * kMr);
}

std::size_t bf16_hw_packed_b_words(int N, int K) {
  return static_cast<std::size_t>(blocks(N, kNr)) * static_cast<std::size_t>(pairs(K)) * kNr;
}

void bf16_hw_pack_b(const GemmArgs& g, std::uint32_t* out) {
  const int kp = pairs(g.K);
  for (int nb = 0; nb < blocks(g.N, kNr); ++nb) pack_b_panel(g, nb, out + static_cast<long>(nb) * kp * kNr);
}

std::size_t bf16_hw_packed_b_panel(int n0, int K) {
  return static_cast<std::size_t>(n0 / kNr) * static_cast<std::size_t>(pairs(K)) * kNr;
}

void bf16_hw_gemm_rows(const GemmArgs& g, const std::uint32_t* packed_a, int m0, int m1) {
  const int kp = pairs(g.K);
  thread_local AlignedVector<std::uint32_t> panel;
  panel.resize(static_cast<std::size_t>(kp) * kNr);
  for (int nb = 0; nb < blocks(g.N, kNr); ++nb) {
    pack_b_panel(g, nb, panel.data());
    for (int mb = m0 / kMr; mb * kMr < m1; ++mb)
      avx512bf16_block(g, kp, packed_a + static_cast<long>(mb) * kp * kMr, panel.data(), mb * kMr, nb * kNr);
  }
}

void bf16_hw_gemm_packed_b(const GemmArgs& g, const std::uint32_t* packed_b) {
  const int kp = pairs(g.K), n_mb = blocks(g.M, kMr);
  thread_local AlignedVector<std::uint32_t> a;
  a.resize(bf16_hw_packed_a_words(g.M, g.K));
  bf16_hw_pack_a(g, a.data());
  // the kept operand (a layer's Wᵀ) streamed once, each of its panels against every row block
  for (int nb = 0; nb < blocks(g.N, kNr); ++nb)
    for (int mb = 0; mb < n_mb; ++mb)
      avx512bf16_block(g, kp, a.data() + static_cast<long>(mb) * kp * kMr, packed_b + static_cast<long>(nb) * kp * kNr,
                       mb * kMr, nb * kNr);
}

#endif

}  // namespace ir2l::kernels
