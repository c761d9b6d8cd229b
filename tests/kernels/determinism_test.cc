// Results of the fast kernels are bit-identical for 1 and 2 OpenMP threads.
#include <gtest/gtest.h>

#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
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

}  // namespace
}  // namespace ir2l::kernels
