#include "kernels/ppo_loss.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/check.h"
#include "kernels/reduce.h"

namespace ir2l::kernels {

void check_ppo_inputs(const char* fn, const PpoConfig& c, const PpoInputs& in) {
  require_positive(in.B, fn, "B (batch)");
  require_ptr(in.logp_new, fn, "logp_new");
  require_ptr(in.logp_old, fn, "logp_old");
  require_ptr(in.adv, fn, "adv");
  require_ptr(in.value, fn, "value");
  require_ptr(in.value_old, fn, "value_old");
  require_ptr(in.ret, fn, "ret");
  require(c.clip > 0.0f, fn, "clip must be > 0");
}

namespace {

// per-sample terms; shared by both twins (float math in the fast one, double in the plain one)
template <class T>
struct Terms {
  T surr, vloss, dlogp, dv, clipped, kl;
};

template <class T>
Terms<T> sample_terms(const PpoConfig& c, const PpoInputs& in, std::size_t n, T invB) {
  const T eps = static_cast<T>(c.clip);
  const T lpn = static_cast<T>(in.logp_new[n]), lpo = static_cast<T>(in.logp_old[n]);
  const T A = static_cast<T>(in.adv[n]);
  const T ratio = std::exp(lpn - lpo);
  const T lo = T(1) - eps, hi = T(1) + eps;
  const T rc = std::min(std::max(ratio, lo), hi);
  const T s1 = ratio * A, s2 = rc * A;
  const bool take1 = s1 <= s2;
  const bool inside = ratio >= lo && ratio <= hi;
  Terms<T> t;
  t.surr = take1 ? s1 : s2;
  t.dlogp = (take1 || inside) ? -invB * A * ratio : T(0);
  const T V = static_cast<T>(in.value[n]), Vo = static_cast<T>(in.value_old[n]);
  const T R = static_cast<T>(in.ret[n]);
  const T e1 = V - R;
  const T vc = T(0.5) * static_cast<T>(c.value_coef);  // d(c_V · ½·mean(·))
  if (c.clipped_value) {
    const T dv = V - Vo;
    const T dvc = std::min(std::max(dv, -eps), eps);
    const T e2 = Vo + dvc - R;
    const bool first = e1 * e1 >= e2 * e2;
    const bool vin = dv >= -eps && dv <= eps;
    t.vloss = first ? e1 * e1 : e2 * e2;
    t.dv = first ? vc * invB * T(2) * e1 : (vin ? vc * invB * T(2) * e2 : T(0));
  } else {
    t.vloss = e1 * e1;
    t.dv = vc * invB * T(2) * e1;
  }
  t.clipped = inside ? T(0) : T(1);
  t.kl = lpo - lpn;
  return t;
}

PpoLoss finish(const PpoConfig& c, const PpoInputs& in, double surr, double vl, double clipped, double kl) {
  PpoLoss L;
  const double B = in.B;
  L.policy = -surr / B;
  L.value = 0.5 * vl / B;
  L.entropy = in.entropy;
  L.total = L.policy + c.value_coef * L.value - c.entropy_coef * L.entropy;
  L.clip_fraction = clipped / B;
  L.approx_kl = kl / B;
  return L;
}

}  // namespace

PpoLoss ppo_loss(const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue) {
  check_ppo_inputs("ppo_loss", c, in);
  const std::size_t n = static_cast<std::size_t>(in.B);
  const float invB = 1.0f / static_cast<float>(in.B);
  double sums[4] = {0, 0, 0, 0};
  const std::size_t blocks = (n + kReduceBlock - 1) / kReduceBlock;
  std::vector<double> part(blocks * 4, 0.0);
  const long nb = static_cast<long>(blocks);
#pragma omp parallel for schedule(static) if (blocks > 1)
  for (long bi = 0; bi < nb; ++bi) {
    const std::size_t b = static_cast<std::size_t>(bi) * kReduceBlock;
    const std::size_t e = std::min(n, b + kReduceBlock);
    float s[4] = {0, 0, 0, 0};
    for (std::size_t i = b; i < e; ++i) {
      const Terms<float> t = sample_terms<float>(c, in, i, invB);
      if (dlogp != nullptr) dlogp[i] = t.dlogp;
      if (dvalue != nullptr) dvalue[i] = t.dv;
      s[0] += t.surr;
      s[1] += t.vloss;
      s[2] += t.clipped;
      s[3] += t.kl;
    }
    for (int q = 0; q < 4; ++q) part[static_cast<std::size_t>(bi) * 4 + q] = s[q];
  }
  for (std::size_t bi = 0; bi < blocks; ++bi)
    for (int q = 0; q < 4; ++q) sums[q] += part[bi * 4 + q];
  return finish(c, in, sums[0], sums[1], sums[2], sums[3]);
}

PpoLoss ppo_loss_plain(const PpoConfig& c, const PpoInputs& in, float* dlogp, float* dvalue) {
  check_ppo_inputs("ppo_loss_plain", c, in);
  const double invB = 1.0 / in.B;
  double surr = 0, vl = 0, clipped = 0, kl = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(in.B); ++i) {
    const Terms<double> t = sample_terms<double>(c, in, i, invB);
    if (dlogp != nullptr) dlogp[i] = static_cast<float>(t.dlogp);
    if (dvalue != nullptr) dvalue[i] = static_cast<float>(t.dv);
    surr += t.surr;
    vl += t.vloss;
    clipped += t.clipped;
    kl += t.kl;
  }
  return finish(c, in, surr, vl, clipped, kl);
}

void ppo_add_entropy_grad(const PpoConfig& c, float* dlogstd, int A) {
  require_ptr(dlogstd, "ppo_add_entropy_grad", "dlogstd");
  require_positive(A, "ppo_add_entropy_grad", "A");
  for (int j = 0; j < A; ++j) dlogstd[j] -= c.entropy_coef;
}

void compute_advantages(const float* ret, const float* value_old, std::size_t n, float* adv) {
  require_ptr(ret, "compute_advantages", "ret");
  require_ptr(value_old, "compute_advantages", "value_old");
  require_ptr(adv, "compute_advantages", "adv");
  require_positive(static_cast<std::int64_t>(n), "compute_advantages", "n");
  const long nn = static_cast<long>(n);
#pragma omp parallel for simd schedule(static) if (nn > 65536)
  for (long i = 0; i < nn; ++i) adv[i] = ret[i] - value_old[i];
}

void normalize_advantages(float* adv, std::size_t n, float eps) {
  require_ptr(adv, "normalize_advantages", "adv");
  require(n >= 2, "normalize_advantages", "n must be >= 2 (unbiased std)");
  const double mean = block_reduce(n,
                                   [adv](std::size_t b, std::size_t e) {
                                     double s = 0;
                                     for (std::size_t i = b; i < e; ++i) s += adv[i];
                                     return s;
                                   }) /
                      static_cast<double>(n);
  const double ss = block_reduce(n, [adv, mean](std::size_t b, std::size_t e) {
    double s = 0;
    for (std::size_t i = b; i < e; ++i) {
      const double d = adv[i] - mean;
      s += d * d;
    }
    return s;
  });
  const float m = static_cast<float>(mean);
  const float inv = static_cast<float>(1.0 / (std::sqrt(ss / static_cast<double>(n - 1)) + eps));
  const long nn = static_cast<long>(n);
#pragma omp parallel for simd schedule(static) if (nn > 65536)
  for (long i = 0; i < nn; ++i) adv[i] = (adv[i] - m) * inv;
}

void normalize_advantages_plain(float* adv, std::size_t n, float eps) {
  require_ptr(adv, "normalize_advantages_plain", "adv");
  require(n >= 2, "normalize_advantages_plain", "n must be >= 2 (unbiased std)");
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) s += adv[i];
  const double mean = s / static_cast<double>(n);
  double ss = 0;
  for (std::size_t i = 0; i < n; ++i) ss += (adv[i] - mean) * (adv[i] - mean);
  const double sd = std::sqrt(ss / static_cast<double>(n - 1));
  for (std::size_t i = 0; i < n; ++i) adv[i] = static_cast<float>((adv[i] - mean) / (sd + eps));
}

}  // namespace ir2l::kernels
