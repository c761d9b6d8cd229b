// Bad arguments throw std::invalid_argument whose message names the argument.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/gemm.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
#include "kernels/returns.h"
#include "kernels/tower.h"

namespace ir2l::kernels {
namespace {

using ::testing::HasSubstr;

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument thrown>";
}

TEST(BadInput, Dense) {
  float W[6] = {}, b[3] = {}, X[8] = {}, Y[12] = {};
  const DenseShape s{2, 3, 4};
  EXPECT_THAT(message_of([&] { dense_forward(nullptr, b, s, X, 4, Y, 4, Activation::kTanh); }), HasSubstr("W is null"));
  EXPECT_THAT(message_of([&] { dense_forward(W, nullptr, s, X, 4, Y, 4, Activation::kTanh); }), HasSubstr("b is null"));
  EXPECT_THAT(message_of([&] { dense_forward(W, b, s, nullptr, 4, Y, 4, Activation::kTanh); }), HasSubstr("X is null"));
  EXPECT_THAT(message_of([&] { dense_forward(W, b, s, X, 4, nullptr, 4, Activation::kTanh); }), HasSubstr("Y is null"));
  EXPECT_THAT(message_of([&] {
                dense_forward(W, b, DenseShape{2, 3, 0}, X, 4, Y, 4, Activation::kTanh);
              }),
              HasSubstr("shape.batch"));
  EXPECT_THAT(message_of([&] {
                dense_forward(W, b, DenseShape{0, 3, 4}, X, 4, Y, 4, Activation::kTanh);
              }),
              HasSubstr("shape.in"));
  EXPECT_THAT(message_of([&] { dense_forward(W, b, s, X, 3, Y, 4, Activation::kTanh); }),
              HasSubstr("X leading dimension 3 < columns 4"));
  EXPECT_THAT(message_of([&] { dense_forward_plain(W, b, s, X, 4, Y, 2, Activation::kTanh); }),
              HasSubstr("dense_forward_plain: Y leading dimension"));
  float dY[12] = {}, dW[6], db[3];
  EXPECT_THAT(message_of([&] {
                dense_backward(W, s, X, 4, nullptr, 4, dY, 4, Activation::kTanh, DenseGrads{dW, db, nullptr, 0, false});
              }),
              HasSubstr("Y is null"));
  EXPECT_THAT(message_of([&] {
                dense_backward(W, s, X, 4, Y, 4, dY, 4, Activation::kTanh, DenseGrads{nullptr, db, nullptr, 0, false});
              }),
              HasSubstr("dW is null"));
  EXPECT_THAT(message_of([&] {
                dense_backward(W, s, X, 4, Y, 4, dY, 4, Activation::kTanh, DenseGrads{dW, db, X, 2, false});
              }),
              HasSubstr("dX leading dimension"));
  GemmArgs g;
  g.M = 1;
  g.N = 1;
  g.K = 1;
  g.A = W;
  g.lda = 1;
  g.B = X;
  g.ldb = 1;
  g.C = Y;
  g.ldc = 1;
  g.bias = b;
  g.accumulate = true;
  EXPECT_THAT(message_of([&] { gemm(g); }), HasSubstr("bias must be null when accumulating"));
  g.accumulate = false;
  g.bias_cols = b;
  EXPECT_THAT(message_of([&] { gemm(g); }), HasSubstr("bias and bias_cols are exclusive"));
  g.bias = nullptr;
  g.K = gemm_max_packed_b_k() + 1;
  g.lda = g.K;
  g.packed_b = b;
  EXPECT_THAT(message_of([&] { gemm(g); }), HasSubstr("packed_b needs K <= gemm_max_packed_b_k()"));
  EXPECT_THAT(message_of([&] { pack_b_matrix(g, Y); }), HasSubstr("one K block"));
}

TEST(BadInput, TowerAndMlp) {
  EXPECT_THAT(message_of([] { Mlp m({5}, Activation::kTanh, Activation::kTanh); }), HasSubstr("sizes"));
  EXPECT_THAT(message_of([] { Mlp m({5, 0, 3}, Activation::kTanh, Activation::kTanh); }), HasSubstr("sizes[1]"));
  Mlp m({4, 5, 2}, Activation::kTanh, Activation::kTanh);
  float X[40] = {}, Y[20] = {};
  EXPECT_THAT(message_of([&] { tower_infer(m, X, 10, 0, Y, 10); }), HasSubstr("N must be > 0"));
  EXPECT_THAT(message_of([&] { tower_infer(m, nullptr, 10, 10, Y, 10); }), HasSubstr("X is null"));
  EXPECT_THAT(message_of([&] { tower_infer(m, X, 10, 10, Y, 5); }), HasSubstr("Y leading dimension"));
  TowerActivations acts;
  tower_forward_train(m, X, 10, 10, acts);
  EXPECT_THAT(message_of([&] { tower_backward(m, X, 10, 5, acts, Y, 10); }), HasSubstr("acts were not produced"));
  EXPECT_THAT(message_of([&] { tower_backward(m, X, 10, 10, acts, nullptr, 10); }), HasSubstr("dOut is null"));
}

TEST(BadInput, HeadLossOptimReturns) {
  float a[4] = {}, ls[2] = {}, lp[2];
  EXPECT_THAT(message_of([&] { gaussian_log_prob(a, 2, nullptr, a, 2, 2, 2, lp); }), HasSubstr("logstd is null"));
  EXPECT_THAT(message_of([&] { gaussian_log_prob(a, 2, ls, a, 2, 0, 2, lp); }), HasSubstr("A (action dims)"));
  EXPECT_THAT(message_of([&] { gaussian_log_prob(a, 2, ls, a, 2, 2, 2, nullptr); }), HasSubstr("logp is null"));
  EXPECT_THAT(message_of([&] { gaussian_sample(a, 2, ls, 2, 2, NoiseKey{}, nullptr, 2); }),
              HasSubstr("actions is null"));
  PpoInputs in{2, a, a, a, a, nullptr, a, 0.0f};
  EXPECT_THAT(message_of([&] { ppo_loss(PpoConfig{}, in, nullptr, nullptr); }), HasSubstr("value_old is null"));
  in.value_old = a;
  in.B = 0;
  EXPECT_THAT(message_of([&] { ppo_loss_plain(PpoConfig{}, in, nullptr, nullptr); }), HasSubstr("B (batch)"));
  EXPECT_THAT(message_of([&] { normalize_advantages(a, 1); }), HasSubstr("n must be >= 2"));
  EXPECT_THAT(message_of([&] { adam_step(AdamConfig{}, 0, a, a, a, a, 4); }), HasSubstr("step t"));
  EXPECT_THAT(message_of([&] { adam_step(AdamConfig{}, 1, a, nullptr, a, a, 4); }), HasSubstr("grads is null"));
  Adam opt(4);
  EXPECT_THAT(message_of([&] { opt.step(a, a, 3); }), HasSubstr("n does not match"));
  const Buffer none[1] = {{nullptr, 3}};
  EXPECT_THAT(message_of([&] { clip_grad_norm(none); }), HasSubstr("grads[i].data is null"));
  EXPECT_THAT(message_of([&] { compute_returns(ReturnsConfig{}, 0, 1, a, a, a, a); }), HasSubstr("T (steps)"));
  EXPECT_THAT(message_of([&] { compute_returns(ReturnsConfig{}, 1, 1, a, nullptr, a, a); }),
              HasSubstr("masks is null"));
}

}  // namespace
}  // namespace ir2l::kernels
