#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
#include "kernels/returns.h"
#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;

TEST(PpoLoss, HandWorkedTwoSamples) {
  // sample 0: ρ = 1.5, A = 1 → min(1.5, 1.2) = 1.2 (clipped, no gradient)
  //           V = 1, V_old = 0.5, R = 2: (V−R)² = 1, V_clip = 0.7 → 1.69 → max 1.69 (clipped, no grad)
  // sample 1: ρ = 0.9, A = −1 → −0.9 both; dL/dlogp = −½·A·ρ = 0.45
  //           V = 0.1, V_old = 0, R = −0.5: both 0.36; dL/dV = 0.5·0.5·½·2·0.6 = 0.15
  // L_π = −(1.2 − 0.9)/2 = −0.15; L_V = ½·(1.69 + 0.36)/2 = 0.5125; H = 1
  // L = −0.15 + 0.5·0.5125 − 0.01·1 = 0.09625
  const float lpo[2] = {-1.0f, -2.0f};
  const float lpn[2] = {-1.0f + std::log(1.5f), -2.0f + std::log(0.9f)};
  const float adv[2] = {1.0f, -1.0f}, v[2] = {1.0f, 0.1f}, vo[2] = {0.5f, 0.0f}, r[2] = {2.0f, -0.5f};
  const PpoInputs in{2, lpn, lpo, adv, v, vo, r, 1.0f};
  for (int plain = 0; plain < 2; ++plain) {
    float dl[2], dv[2];
    const PpoLoss L = plain ? ppo_loss_plain(PpoConfig{}, in, dl, dv) : ppo_loss(PpoConfig{}, in, dl, dv);
    EXPECT_NEAR(L.policy, -0.15, 1e-6);
    EXPECT_NEAR(L.value, 0.5125, 1e-6);
    EXPECT_NEAR(L.total, 0.09625, 1e-6);
    EXPECT_NEAR(L.clip_fraction, 0.5, 1e-12);
    EXPECT_NEAR(L.approx_kl, 0.5 * (-std::log(1.5) - std::log(0.9)), 1e-6);
    EXPECT_NEAR(dl[0], 0.0f, 1e-7);
    EXPECT_NEAR(dl[1], 0.45f, 1e-6);
    EXPECT_NEAR(dv[0], 0.0f, 1e-7);
    EXPECT_NEAR(dv[1], 0.15f, 1e-6);
  }
}

// the loss as a function of logp_new and V, analytic vs central FD (double, plain twin)
TEST(PpoLoss, GradientsMatchFiniteDifferencesAndPlain) {
  const int B = 64;
  auto lpo = random_vec(B, 1, -3, -1), noise = random_vec(B, 2, -0.4f, 0.4f), adv = random_vec(B, 3, -2, 2),
       v = random_vec(B, 4), vo = random_vec(B, 5), r = random_vec(B, 6, -2, 2);
  AlignedVector<float> lpn(B);
  for (int i = 0; i < B; ++i)
    lpn[static_cast<std::size_t>(i)] = lpo[static_cast<std::size_t>(i)] + noise[static_cast<std::size_t>(i)];
  PpoInputs in{B, lpn.data(), lpo.data(), adv.data(), v.data(), vo.data(), r.data(), 0.7f};
  AlignedVector<float> dl(B), dv(B), dlp(B), dvp(B);
  const PpoLoss Lf = ppo_loss(PpoConfig{}, in, dl.data(), dv.data());
  const PpoLoss Lp = ppo_loss_plain(PpoConfig{}, in, dlp.data(), dvp.data());
  EXPECT_NEAR(Lf.total, Lp.total, 1e-6);
  EXPECT_LT(test::max_rel_err(dl.data(), dlp.data(), B), 1e-6);
  EXPECT_LT(test::max_rel_err(dv.data(), dvp.data(), B), 1e-6);
  // FD in double: evaluate the plain loss with perturbed inputs (double evaluation of each sample)
  auto total = [&](std::size_t i, double dlogp, double dval) {
    // the loss restricted to sample i, in double
    const double eps = 0.2;
    const double ratio = std::exp(lpn[i] + dlogp - lpo[i]);
    const double s1 = ratio * adv[i], s2 = std::clamp(ratio, 1 - eps, 1 + eps) * adv[i];
    const double V = v[i] + dval;
    const double e1 = (V - r[i]) * (V - r[i]);
    const double vc = vo[i] + std::clamp(V - vo[i], -eps, eps);
    const double e2 = (vc - r[i]) * (vc - r[i]);
    return -std::min(s1, s2) / B + 0.5 * 0.5 * std::max(e1, e2) / B;
  };
  const double h = 1e-7;
  double el = 0, ev = 0, sl = 1e-30, sv = 1e-30;
  for (std::size_t i = 0; i < static_cast<std::size_t>(B); ++i) {
    const double gl = (total(i, h, 0) - total(i, -h, 0)) / (2 * h);
    const double gv = (total(i, 0, h) - total(i, 0, -h)) / (2 * h);
    el = std::max(el, std::fabs(gl - dl[i]));
    ev = std::max(ev, std::fabs(gv - dv[i]));
    sl = std::max(sl, std::fabs(gl));
    sv = std::max(sv, std::fabs(gv));
  }
  std::printf("[ ppo loss grads vs FD ] dlogp %.2e dV %.2e (clip fraction %.2f)\n", el / sl, ev / sv, Lf.clip_fraction);
  EXPECT_LT(el / sl, 1e-5);
  EXPECT_LT(ev / sv, 1e-5);
  EXPECT_GT(Lf.clip_fraction, 0.1);  // both branches exercised
}

TEST(Advantages, NormalizeByHandAndVsPlain) {
  float a[3] = {1, 2, 3};
  normalize_advantages(a, 3);
  EXPECT_NEAR(a[0], -1.0 / (1 + 1e-5), 1e-7);
  EXPECT_NEAR(a[1], 0.0, 1e-7);
  EXPECT_NEAR(a[2], 1.0 / (1 + 1e-5), 1e-7);
  auto x = random_vec(10000, 7, -3, 5), y = x;
  normalize_advantages(x.data(), x.size());
  normalize_advantages_plain(y.data(), y.size());
  EXPECT_LT(test::max_rel_err(x.data(), y.data(), x.size()), 1e-6);
  float r[2] = {3, 1}, vo[2] = {1, 2}, adv[2];
  compute_advantages(r, vo, 2, adv);
  EXPECT_EQ(adv[0], 2.0f);
  EXPECT_EQ(adv[1], -1.0f);
}

TEST(Returns, HandWorkedDiscounted) {
  // T = 3, N = 1, γ = 0.5, r = [1,2,3], masks[t] = [1,1,0,1], V(s_3) = 10
  // R2 = 3 + 0.5·1·10 = 8; R1 = 2 + 0.5·0·8 = 2; R0 = 1 + 0.5·1·2 = 2
  const float r[3] = {1, 2, 3}, m[4] = {1, 1, 0, 1}, v[4] = {0, 0, 0, 10};
  float R[3];
  ReturnsConfig c;
  c.gamma = 0.5f;
  compute_returns(c, 3, 1, r, m, v, R);
  EXPECT_FLOAT_EQ(R[0], 2.0f);
  EXPECT_FLOAT_EQ(R[1], 2.0f);
  EXPECT_FLOAT_EQ(R[2], 8.0f);
}

TEST(Returns, FastMatchesPlainAndGaeLambdaOneIsDiscounted) {
  const int T = 37, N = 300;
  auto r = random_vec(static_cast<std::size_t>(T) * N, 8);
  auto v = random_vec(static_cast<std::size_t>(T + 1) * N, 9);
  auto u = random_vec(static_cast<std::size_t>(T + 1) * N, 10, 0, 1);
  AlignedVector<float> m(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) m[i] = u[i] < 0.05f ? 0.0f : 1.0f;
  AlignedVector<float> Rf(r.size()), Rp(r.size()), G1(r.size());
  for (bool gae : {false, true}) {
    ReturnsConfig c;
    c.use_gae = gae;
    compute_returns(c, T, N, r.data(), m.data(), v.data(), Rf.data());
    compute_returns_plain(c, T, N, r.data(), m.data(), v.data(), Rp.data());
    EXPECT_TRUE(test::bit_equal(Rf.data(), Rp.data(), Rf.size())) << "gae " << gae;
  }
  ReturnsConfig disc, g1;
  g1.use_gae = true;
  g1.gae_lambda = 1.0f;
  compute_returns(disc, T, N, r.data(), m.data(), v.data(), Rf.data());
  compute_returns(g1, T, N, r.data(), m.data(), v.data(), G1.data());
  EXPECT_LT(test::max_rel_err(G1.data(), Rf.data(), Rf.size()), 1e-5);
}

TEST(Optim, AdamFirstStepByHandAndVsPlain) {
  // step 1: m̂ = g, sqrt(v̂) = |g| → Δp = −lr·g/(|g| + eps)
  float p[2] = {1.0f, -1.0f}, g[2] = {2.0f, -0.5f}, m[2] = {0, 0}, v[2] = {0, 0};
  adam_step(AdamConfig{}, 1, p, g, m, v, 2);
  EXPECT_NEAR(p[0], 1.0 - 1e-3 * 2 / (2 + 1e-5), 1e-7);
  EXPECT_NEAR(p[1], -1.0 + 1e-3 * 0.5 / (0.5 + 1e-5), 1e-7);
  const std::size_t n = 10007;
  auto p1 = random_vec(n, 11), p2 = p1;
  Adam a(n), b(n);
  for (int t = 0; t < 5; ++t) {
    auto gg = random_vec(n, 20 + static_cast<std::uint32_t>(t));
    a.step(p1.data(), gg.data(), n);
    b.step_plain(p2.data(), gg.data(), n);
  }
  const double e = test::max_rel_err(p1.data(), p2.data(), n);
  std::printf("[ adam fast vs plain, 5 steps ] max rel err %.2e\n", e);
  EXPECT_LT(e, 1e-6);
  EXPECT_EQ(a.steps(), 5);
}

TEST(Optim, ClipGradNormByHandAndVsPlain) {
  float g1[1] = {3.0f}, g2[1] = {4.0f};
  const Buffer bufs[2] = {{g1, 1}, {g2, 1}};
  EXPECT_FLOAT_EQ(clip_grad_norm(bufs, 0.5f), 5.0f);
  EXPECT_NEAR(g1[0], 0.3f, 1e-6);
  EXPECT_NEAR(g2[0], 0.4f, 1e-6);
  float s[2] = {0.1f, 0.1f};
  const Buffer small[1] = {{s, 2}};
  clip_grad_norm(small, 0.5f);
  EXPECT_EQ(s[0], 0.1f);  // under the max norm: untouched
  auto a = random_vec(100000, 12), b = a;
  const Buffer ba[1] = {{a.data(), a.size()}}, bb[1] = {{b.data(), b.size()}};
  const float na = clip_grad_norm(ba, 0.5f), nb = clip_grad_norm_plain(bb, 0.5f);
  EXPECT_NEAR(na, nb, 1e-5 * nb);
  EXPECT_LT(test::max_rel_err(a.data(), b.data(), a.size()), 1e-6);
}

}  // namespace
}  // namespace ir2l::kernels
