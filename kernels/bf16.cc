// BF16 rounding, names, and the choice of the unit that runs the BF16 GEMMs (kernels/bf16.h).
#include "kernels/bf16.h"

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "kernels/bf16_gemm_hw.h"
#include "kernels/simd.h"

namespace ir2l::kernels {

const char* precision_name(Precision p) { return p == Precision::kBf16 ? "bf16" : "fp32"; }

bool parse_precision(const std::string& s, Precision* out) {
  if (s == "fp32") {
    *out = Precision::kFp32;
    return true;
  }
  if (s == "bf16") {
    *out = Precision::kBf16;
    return true;
  }
  return false;
}

void bf16_round_inplace(float* p, std::size_t n) {
  std::size_t i = 0;
#if defined(IR2L_KERNELS_AVX512)
  const __m512i one = _mm512_set1_epi32(1), bias = _mm512_set1_epi32(0x7FFF);
  const __m512i hi = _mm512_set1_epi32(static_cast<int>(0xFFFF0000u)), quiet = _mm512_set1_epi32(0x00400000);
  for (; i + 16 <= n; i += 16) {
    const __m512 x = _mm512_loadu_ps(p + i);
    const __m512i u = _mm512_castps_si512(x);
    __m512i r = _mm512_add_epi32(u, _mm512_add_epi32(bias, _mm512_and_si512(_mm512_srli_epi32(u, 16), one)));
    const __mmask16 nan = _mm512_cmp_ps_mask(x, x, _CMP_UNORD_Q);
    r = _mm512_mask_or_epi32(r, nan, u, quiet);
    _mm512_storeu_ps(p + i, _mm512_castsi512_ps(_mm512_and_si512(r, hi)));
  }
#elif defined(IR2L_KERNELS_AVX2)
  const __m256i one = _mm256_set1_epi32(1), bias = _mm256_set1_epi32(0x7FFF);
  const __m256i hi = _mm256_set1_epi32(static_cast<int>(0xFFFF0000u)), quiet = _mm256_set1_epi32(0x00400000);
  for (; i + 8 <= n; i += 8) {
    const __m256 x = _mm256_loadu_ps(p + i);
    const __m256i u = _mm256_castps_si256(x);
    const __m256i r = _mm256_add_epi32(u, _mm256_add_epi32(bias, _mm256_and_si256(_mm256_srli_epi32(u, 16), one)));
    const __m256i nan = _mm256_castps_si256(_mm256_cmp_ps(x, x, _CMP_UNORD_Q));
    const __m256i v = _mm256_blendv_epi8(r, _mm256_or_si256(u, quiet), nan);
    _mm256_storeu_ps(p + i, _mm256_castsi256_ps(_mm256_and_si256(v, hi)));
  }
#endif
  for (; i < n; ++i) p[i] = bf16_round(p[i]);
}

const char* bf16_path_name(Bf16Path p) {
  switch (p) {
    case Bf16Path::kAmx:
      return "amx";
    case Bf16Path::kAvx512Bf16:
      return "avx512bf16";
    case Bf16Path::kEmulated:
      break;
  }
  return "emulated";
}

bool bf16_path_available(Bf16Path p) {
  switch (p) {
    case Bf16Path::kAmx:
      return bf16_amx_available();
    case Bf16Path::kAvx512Bf16:
      return bf16_avx512bf16_available();
    case Bf16Path::kEmulated:
      break;
  }
  return true;
}

Bf16Path bf16_best_path() {
  if (bf16_path_available(Bf16Path::kAmx)) return Bf16Path::kAmx;
  if (bf16_path_available(Bf16Path::kAvx512Bf16)) return Bf16Path::kAvx512Bf16;
  return Bf16Path::kEmulated;
}

namespace {

// IR2L_BF16_PATH=emulated|avx512bf16|amx picks the path for the process (an unavailable or unknown
// one is an error at the first BF16 GEMM); unset: the best one
Bf16Path default_path() {
  const char* env = std::getenv("IR2L_BF16_PATH");
  if (env == nullptr || *env == '\0') return bf16_best_path();
  for (Bf16Path p : {Bf16Path::kEmulated, Bf16Path::kAvx512Bf16, Bf16Path::kAmx})
    if (std::strcmp(env, bf16_path_name(p)) == 0) {
      if (!bf16_path_available(p))
        throw std::invalid_argument(std::string("IR2L_BF16_PATH: ") + env + " is not available on this CPU");
      return p;
    }
  throw std::invalid_argument(std::string("IR2L_BF16_PATH: unknown path '") + env + "' (emulated, avx512bf16 or amx)");
}

struct PathState {
  std::once_flag once;
  Bf16Path path = Bf16Path::kEmulated;
  bool overridden = false;
};
PathState& state() {
  static PathState s;
  return s;
}

}  // namespace

Bf16Path bf16_active_path() {
  PathState& s = state();
  std::call_once(s.once, [&] {
    if (!s.overridden) s.path = default_path();
  });
  return s.path;
}

void set_bf16_path(Bf16Path p) {
  if (!bf16_path_available(p))
    throw std::invalid_argument(std::string("set_bf16_path: ") + bf16_path_name(p) + " is not available on this CPU");
  PathState& s = state();
  std::call_once(s.once, [] {});
  s.overridden = true;
  s.path = p;
}

void reset_bf16_path() {
  PathState& s = state();
  std::call_once(s.once, [] {});
  s.overridden = false;
  s.path = default_path();
}

}  // namespace ir2l::kernels
