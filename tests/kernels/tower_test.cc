#include "kernels/tower.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;

TEST(Mlp, LayoutAndPyTorchDefaultInit) {
  Mlp m({5, 7, 3}, Activation::kTanh, Activation::kIdentity, 3);
  ASSERT_EQ(m.num_layers(), 2);
  EXPECT_EQ(m.layer(0).w % 16, 0u);
  EXPECT_EQ(m.layer(0).b % 16, 0u);
  EXPECT_EQ(m.layer(1).w % 16, 0u);
  EXPECT_EQ(m.layer(0).act, Activation::kTanh);
  EXPECT_EQ(m.layer(1).act, Activation::kIdentity);
  EXPECT_EQ(m.grads.size(), m.params.size());
  m.init(3, 1);
  const float b0 = 1.0f / std::sqrt(5.0f), b1 = 1.0f / std::sqrt(7.0f);
  for (int i = 0; i < 35; ++i) EXPECT_LE(std::fabs(m.W(0)[i]), b0);
  for (int i = 0; i < 21; ++i) EXPECT_LE(std::fabs(m.W(1)[i]), b1);
  for (int i = 0; i < 3; ++i) EXPECT_LE(std::fabs(m.b(1)[i]), b1);
  // padding stays zero; same seed, same weights; another net id, other weights
  for (std::size_t i = 35; i < m.layer(0).b; ++i) EXPECT_EQ(m.params[i], 0.0f);
  Mlp m2({5, 7, 3}, Activation::kTanh, Activation::kIdentity, 3), m3 = m2;
  m2.init(3, 1);
  m3.init(3, 2);
  EXPECT_TRUE(test::bit_equal(m.params.data(), m2.params.data(), m.num_params()));
  EXPECT_FALSE(test::bit_equal(m.params.data(), m3.params.data(), m.num_params()));
  // a large layer's weights fill the interval (variance of U(-a, a) = a²/3)
  Mlp big({512, 512}, Activation::kTanh, Activation::kTanh);
  big.init(9, 0);
  double s2 = 0;
  for (int i = 0; i < 512 * 512; ++i) s2 += static_cast<double>(big.W(0)[i]) * big.W(0)[i];
  EXPECT_NEAR(s2 / (512 * 512), 1.0 / 512 / 3, 0.02 / 512);
}

TEST(Tower, InferMatchesPlainAndTrainingForward) {
  Mlp net({94, 64, 48, 3}, Activation::kTanh, Activation::kTanh);
  net.init(1, 1);
  const int N = 300, ldx = 310;  // 3 tiles, the last partial
  auto X = random_vec(static_cast<std::size_t>(94) * ldx, 1);
  AlignedVector<float> Yf(3 * static_cast<std::size_t>(N)), Yp(Yf.size());
  tower_infer(net, X.data(), ldx, N, Yf.data(), N);
  tower_infer_plain(net, X.data(), ldx, N, Yp.data(), N);
  const double e = test::max_rel_err(Yf.data(), Yp.data(), Yf.size());
  std::printf("[ tower infer fast vs plain ] max rel err %.2e\n", e);
  EXPECT_LT(e, 5e-6);
  // the streamed (tiled) inference and the training forward run the same per-sample arithmetic
  TowerActivations acts;
  tower_forward_train(net, X.data(), ldx, N, acts);
  for (int j = 0; j < 3; ++j)
    EXPECT_TRUE(test::bit_equal(Yf.data() + j * N, acts.out(2) + static_cast<long>(j) * acts.ld(), N));
}

// L = Σ G ⊙ out; tower_backward (fast, float) vs central FD of the double reference
TEST(Tower, BackwardMatchesFiniteDifferences) {
  Mlp net({6, 8, 8, 3}, Activation::kTanh, Activation::kTanh);
  net.init(5, 1);
  const int N = 9;
  auto X = random_vec(static_cast<std::size_t>(6) * N, 2);
  auto G = random_vec(static_cast<std::size_t>(3) * N, 3);
  TowerActivations acts;
  tower_forward_train(net, X.data(), N, N, acts);
  tower_backward(net, X.data(), N, N, acts, G.data(), N);
  std::vector<double> p = test::to_double(net.params.data(), net.num_params());
  const std::vector<double> Xd = test::to_double(X.data(), X.size());
  auto loss = [&]() {
    const auto y = test::ref_tower(net, p, Xd, N);
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i) s += G[i] * y[i];
    return s;
  };
  const std::vector<double> fd = test::central_difference(p, loss);
  const double e = test::max_rel_err(net.grads.data(), fd.data(), fd.size());
  std::printf("[ tower backward vs FD ] max rel err %.2e over %zu params\n", e, fd.size());
  EXPECT_LT(e, 1e-5);
}

TEST(Tower, BackwardFastMatchesPlain) {
  Mlp a({40, 50, 30, 2}, Activation::kTanh, Activation::kIdentity), b = a;
  a.init(2, 2);
  b.init(2, 2);
  const int N = 200;
  auto X = random_vec(static_cast<std::size_t>(40) * N, 4);
  auto G = random_vec(static_cast<std::size_t>(2) * N, 5);
  TowerActivations aa, ab;
  tower_forward_train(a, X.data(), N, N, aa);
  tower_forward_train_plain(b, X.data(), N, N, ab);
  tower_backward(a, X.data(), N, N, aa, G.data(), N);
  tower_backward_plain(b, X.data(), N, N, ab, G.data(), N);
  const double e = test::max_rel_err(a.grads.data(), b.grads.data(), a.num_params());
  std::printf("[ tower backward fast vs plain ] max rel err %.2e\n", e);
  EXPECT_LT(e, 1e-5);
  // accumulate doubles the gradient
  AlignedVector<float> g1 = a.grads;
  tower_forward_train(a, X.data(), N, N, aa);
  tower_backward(a, X.data(), N, N, aa, G.data(), N, true);
  for (std::size_t i = 0; i < g1.size(); ++i) ASSERT_NEAR(a.grads[i], 2 * g1[i], 1e-6f + 1e-5f * std::fabs(g1[i]));
}

}  // namespace
}  // namespace ir2l::kernels
