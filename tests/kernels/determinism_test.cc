// Results of the fast kernels are bit-identical for any OpenMP thread count: 1 and 2 at sizes of
// several blocks, then 1, 2, 3, 5 and 8 at batch sizes that are not multiples of the SIMD width
// (1, 7, 13, 37) and a few larger ones that take the other schedules.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/optim.h"
#include "kernels/packed_tower.h"
#include "kernels/ppo_loss.h"
#include "kernels/reduce.h"
#include "kernels/returns.h"
#include "kernels/tower.h"
#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;
using test::with_threads;

TEST(Determinism, DenseForwardAndBackward) {
  const int H = 100, D = 300, N = 700;
  auto W = random_vec(static_cast<std::size_t>(H) * D, 1, -0.1f, 0.1f), b = random_vec(H, 2),
       X = random_vec(static_cast<std::size_t>(D) * N, 3), G = random_vec(static_cast<std::size_t>(H) * N, 4);
  AlignedVector<float> Y[2], dY[2], dW[2], db[2], dX[2];
  for (int t = 1; t <= 2; ++t)
    with_threads(t, [&] {
      const int i = t - 1;
      Y[i].resize(static_cast<std::size_t>(H) * N);
      dense_forward(W.data(), b.data(), DenseShape{D, H, N}, X.data(), N, Y[i].data(), N, Activation::kTanh);
      dY[i] = G;
      dW[i].resize(W.size());
      db[i].resize(b.size());
      dX[i].resize(X.size());
      dense_backward(W.data(), DenseShape{D, H, N}, X.data(), N, Y[i].data(), N, dY[i].data(), N, Activation::kTanh,
                     DenseGrads{dW[i].data(), db[i].data(), dX[i].data(), N, false});
    });
  EXPECT_TRUE(test::bit_equal(Y[0].data(), Y[1].data(), Y[0].size()));
  EXPECT_TRUE(test::bit_equal(dW[0].data(), dW[1].data(), dW[0].size()));
  EXPECT_TRUE(test::bit_equal(db[0].data(), db[1].data(), db[0].size()));
  EXPECT_TRUE(test::bit_equal(dX[0].data(), dX[1].data(), dX[0].size()));
}

TEST(Determinism, TowerInferTrainBackward) {
  Mlp net[2] = {Mlp({30, 40, 40, 3}, Activation::kTanh, Activation::kTanh),
                Mlp({30, 40, 40, 3}, Activation::kTanh, Activation::kTanh)};
  const int N = 1000;
  auto X = random_vec(static_cast<std::size_t>(30) * N, 5), G = random_vec(static_cast<std::size_t>(3) * N, 6);
  AlignedVector<float> Y[2];
  for (int t = 1; t <= 2; ++t)
    with_threads(t, [&] {
      Mlp& m = net[t - 1];
      m.init(1, 1);
      Y[t - 1].resize(3 * static_cast<std::size_t>(N));
      tower_infer(m, X.data(), N, N, Y[t - 1].data(), N);
      TowerActivations acts;
      tower_forward_train(m, X.data(), N, N, acts);
      tower_backward(m, X.data(), N, N, acts, G.data(), N);
    });
  EXPECT_TRUE(test::bit_equal(Y[0].data(), Y[1].data(), Y[0].size()));
  EXPECT_TRUE(test::bit_equal(net[0].grads.data(), net[1].grads.data(), net[0].num_params()));
}

TEST(Determinism, ReductionsLossOptimizer) {
  const int B = 50000;  // several reduction blocks
  auto lpo = random_vec(B, 1, -3, -1), noise = random_vec(B, 2, -0.4f, 0.4f), v = random_vec(B, 4),
       vo = random_vec(B, 5), r = random_vec(B, 6, -2, 2), mean = random_vec(3 * static_cast<std::size_t>(B), 7),
       act = random_vec(3 * static_cast<std::size_t>(B), 8);
  AlignedVector<float> lpn(B);
  for (int i = 0; i < B; ++i)
    lpn[static_cast<std::size_t>(i)] = lpo[static_cast<std::size_t>(i)] + noise[static_cast<std::size_t>(i)];
  const float logstd[3] = {-0.3f, 0.1f, 0.2f};
  PpoLoss L[2];
  AlignedVector<float> adv[2], dl[2], dv[2], dm[2], g[2], p[2], smp[2];
  float dls[2][3];
  float norm[2];
  for (int t = 1; t <= 2; ++t)
    with_threads(t, [&] {
      const int i = t - 1;
      adv[i].resize(B);
      compute_advantages(r.data(), vo.data(), B, adv[i].data());
      normalize_advantages(adv[i].data(), B);
      dl[i].resize(B);
      dv[i].resize(B);
      L[i] = ppo_loss(PpoConfig{},
                      PpoInputs{B, lpn.data(), lpo.data(), adv[i].data(), v.data(), vo.data(), r.data(), 1.0f},
                      dl[i].data(), dv[i].data());
      dm[i].resize(3 * static_cast<std::size_t>(B));
      gaussian_log_prob_backward(mean.data(), B, logstd, act.data(), B, 3, B, dl[i].data(), dm[i].data(), B, dls[i]);
      smp[i].resize(3 * static_cast<std::size_t>(B));
      gaussian_sample(mean.data(), B, logstd, 3, B, NoiseKey{1, 2, 3, 0}, smp[i].data(), B);
      g[i] = random_vec(300000, 9);
      const Buffer bb[1] = {{g[i].data(), g[i].size()}};
      norm[i] = clip_grad_norm(bb, 0.5f);
      p[i] = random_vec(300000, 10);
      Adam opt(p[i].size());
      opt.step(p[i].data(), g[i].data(), p[i].size());
    });
  EXPECT_TRUE(test::bit_equal(adv[0].data(), adv[1].data(), B));
  EXPECT_EQ(L[0].total, L[1].total);
  EXPECT_EQ(L[0].value, L[1].value);
  EXPECT_TRUE(test::bit_equal(dl[0].data(), dl[1].data(), B));
  EXPECT_TRUE(test::bit_equal(dm[0].data(), dm[1].data(), dm[0].size()));
  EXPECT_TRUE(test::bit_equal(dls[0], dls[1], 3));
  EXPECT_TRUE(test::bit_equal(smp[0].data(), smp[1].data(), smp[0].size()));
  EXPECT_EQ(norm[0], norm[1]);
  EXPECT_TRUE(test::bit_equal(g[0].data(), g[1].data(), g[0].size()));
  EXPECT_TRUE(test::bit_equal(p[0].data(), p[1].data(), p[0].size()));
}

TEST(Determinism, Returns) {
  const int T = 50, N = 2000;
  auto r = random_vec(static_cast<std::size_t>(T) * N, 1), v = random_vec(static_cast<std::size_t>(T + 1) * N, 2);
  AlignedVector<float> m(v.size(), 1.0f), R[2];
  for (int t = 1; t <= 2; ++t)
    with_threads(t, [&] {
      R[t - 1].resize(r.size());
      ReturnsConfig c;
      c.use_gae = true;
      compute_returns(c, T, N, r.data(), m.data(), v.data(), R[t - 1].data());
    });
  EXPECT_TRUE(test::bit_equal(R[0].data(), R[1].data(), R[0].size()));
}

// ---- thread counts 1, 2, 3, 5, 8 at odd batch sizes -------------------------------------------------

constexpr int kThreadCounts[] = {1, 2, 3, 5, 8};

// everything a run produced, as doubles (exact for floats), compared bit for bit
using Results = std::vector<double>;
void add(Results& r, const float* x, std::size_t n) { r.insert(r.end(), x, x + n); }

// f() under every thread count against its result with one thread
template <class F>
void expect_same_for_every_thread_count(const std::string& what, F&& f) {
  Results one;
  with_threads(1, [&] { one = f(1); });
  ASSERT_FALSE(one.empty());
  for (int t : kThreadCounts) {
    Results got;
    with_threads(t, [&] { got = f(t); });
    ASSERT_EQ(got.size(), one.size());
    EXPECT_EQ(std::memcmp(got.data(), one.data(), one.size() * sizeof(double)), 0) << what << ", " << t << " threads";
  }
}

TEST(DeterminismThreads, DenseForwardAndBackwardOddBatches) {
  const int H = 19, D = 23;
  auto W = random_vec(static_cast<std::size_t>(H) * D, 21, -0.3f, 0.3f), b = random_vec(H, 22);
  for (int N : {1, 7, 13, 37, 301}) {
    auto X = random_vec(static_cast<std::size_t>(D) * N, 23), G = random_vec(static_cast<std::size_t>(H) * N, 24);
    expect_same_for_every_thread_count("dense N=" + std::to_string(N), [&](int) {
      AlignedVector<float> Y(static_cast<std::size_t>(H) * N), dY = G, dW(W.size()), db(b.size()), dX(X.size());
      dense_forward(W.data(), b.data(), DenseShape{D, H, N}, X.data(), N, Y.data(), N, Activation::kTanh);
      dense_backward(W.data(), DenseShape{D, H, N}, X.data(), N, Y.data(), N, dY.data(), N, Activation::kTanh,
                     DenseGrads{dW.data(), db.data(), dX.data(), N, false});
      Results r;
      for (const auto* v : {&Y, &dY, &dW, &db, &dX}) add(r, v->data(), v->size());
      return r;
    });
  }
}

TEST(DeterminismThreads, TowerInferTrainBackwardOddBatches) {
  Mlp net({29, 40, 40, 3}, Activation::kTanh, Activation::kTanh);
  net.init(3, 1);
  for (int N : {1, 7, 13, 37, 300}) {
    auto X = random_vec(static_cast<std::size_t>(29) * N, 25), G = random_vec(static_cast<std::size_t>(3) * N, 26);
    expect_same_for_every_thread_count("tower N=" + std::to_string(N), [&](int) {
      Mlp m = net;
      AlignedVector<float> Y(3 * static_cast<std::size_t>(N));
      tower_infer(m, X.data(), N, N, Y.data(), N);
      TowerActivations acts;
      tower_forward_train(m, X.data(), N, N, acts);
      tower_backward(m, X.data(), N, N, acts, G.data(), N);
      Results r;
      add(r, Y.data(), Y.size());
      add(r, acts.out(m.num_layers() - 1), 3 * static_cast<std::size_t>(acts.ld()));
      add(r, m.grads.data(), m.grads.size());
      return r;
    });
  }
}

// the packed tower by both thread options (OpenMP default and the explicit `threads` argument),
// across its schedules: layer by layer (sample- or feature-major), column split, job split (a group
// of towers), tiles above kPackedRowSplitMax
TEST(DeterminismThreads, PackedTowerAndGroupOddBatches) {
  Mlp a({31, 48, 48, 3}, Activation::kTanh, Activation::kTanh),
      c({31, 48, 48, 1}, Activation::kTanh, Activation::kIdentity);
  a.init(4, 1);
  c.init(4, 2);
  const PackedTower pa(a), pc(c);
  for (int N : {1, 7, 13, 24, 37, 200, 517}) {
    auto X = random_vec(static_cast<std::size_t>(31) * N, 27);
    expect_same_for_every_thread_count("packed N=" + std::to_string(N), [&](int t) {
      const auto uN = static_cast<std::size_t>(N);
      AlignedVector<float> y0(3 * uN), y1(3 * uN), ga(3 * uN), gc(uN), ref(3 * uN);
      pa.infer(X.data(), N, N, y0.data(), N);     // OpenMP default (omp_set_num_threads)
      pa.infer(X.data(), N, N, y1.data(), N, t);  // the explicit option
      const PackedJob jobs[2] = {{&pa, X.data(), N, ga.data(), N}, {&pc, X.data(), N, gc.data(), N}};
      packed_infer_group(jobs, 2, N, t);
      tower_infer(a, X.data(), N, N, ref.data(), N);  // what infer() promises to equal
      EXPECT_TRUE(test::bit_equal(y0.data(), ref.data(), ref.size())) << "N=" << N << ", " << t << " threads";
      Results r;
      for (const auto* v : {&y0, &y1, &ga, &gc}) add(r, v->data(), v->size());
      return r;
    });
  }
}

// the PPO loss and its gradient, the Gaussian head (log-prob, backward, sampling), the advantage
// normalization: odd batches and one of several reduction blocks
TEST(DeterminismThreads, PpoLossAndGaussianHeadOddBatches) {
  for (int B : {1, 7, 13, 37, 3 * static_cast<int>(kReduceBlock) + 5}) {
    const auto uB = static_cast<std::size_t>(B);
    auto lpo = random_vec(uB, 31, -3, -1), noise = random_vec(uB, 32, -0.4f, 0.4f), v = random_vec(uB, 33),
         vo = random_vec(uB, 34), r = random_vec(uB, 35, -2, 2), mean = random_vec(3 * uB, 36),
         act = random_vec(3 * uB, 37);
    AlignedVector<float> lpn(uB);
    for (std::size_t i = 0; i < uB; ++i) lpn[i] = lpo[i] + noise[i];
    const float logstd[3] = {-0.3f, 0.1f, 0.2f};
    expect_same_for_every_thread_count("ppo B=" + std::to_string(B), [&](int) {
      AlignedVector<float> adv(uB), dl(uB), dv(uB), dm(3 * uB), smp(3 * uB), logp(uB);
      compute_advantages(r.data(), vo.data(), uB, adv.data());
      if (B >= 2) normalize_advantages(adv.data(), uB);
      const PpoLoss L =
          ppo_loss(PpoConfig{}, PpoInputs{B, lpn.data(), lpo.data(), adv.data(), v.data(), vo.data(), r.data(), 1.0f},
                   dl.data(), dv.data());
      gaussian_log_prob(mean.data(), B, logstd, act.data(), B, 3, B, logp.data());
      float dls[3];
      gaussian_log_prob_backward(mean.data(), B, logstd, act.data(), B, 3, B, dl.data(), dm.data(), B, dls);
      gaussian_sample(mean.data(), B, logstd, 3, B, NoiseKey{1, 2, 3, 0}, smp.data(), B);
      Results res{L.policy, L.value, L.entropy, L.total, L.clip_fraction, L.approx_kl};
      for (const auto* x : {&adv, &dl, &dv, &dm, &smp, &logp}) add(res, x->data(), x->size());
      add(res, dls, 3);
      return res;
    });
  }
}

}  // namespace
}  // namespace ir2l::kernels
