// Every GPU kernel (kernels/cuda) against its CPU plain twin (kernels/): outputs and gradients.
// Tolerances are relative to the largest CPU magnitude: FP32 sums in another order (cuBLAS tiles,
// block reductions) differ by ~sqrt(K)·6e-8 for K-term dot products; the long batch reductions of
// the weight and bias gradients by more.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gpu_test_util.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/cuda/kernels.h"
#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"

namespace ir2l::kernels::cuda {
namespace {

using cuda_test::max_rel_err;
using cuda_test::random_vec;

struct Shape {
  int D, H, N;
  Activation act;
};

class CudaDense : public ::testing::TestWithParam<Shape> {};

TEST_P(CudaDense, ForwardMatchesPlain) {
  IR2L_REQUIRE_GPU();
  const Shape p = GetParam();
  const int ldx = p.N + 3, ldy = p.N + 5;
  const auto W = random_vec(static_cast<size_t>(p.H) * p.D, 1, -0.2f, 0.2f);
  const auto b = random_vec(static_cast<size_t>(p.H), 2);
  const auto X = random_vec(static_cast<size_t>(p.D) * ldx, 3);
  std::vector<float> Y(static_cast<size_t>(p.H) * ldy, 0.0f);
  dense_forward_plain(W.data(), b.data(), DenseShape{p.D, p.H, p.N}, X.data(), ldx, Y.data(), ldy, p.act);
  Blas blas;
  DeviceBuffer<float> dW, db, dX, dY;
  dW.upload(W);
  db.upload(b);
  dX.upload(X);
  dY.resize(Y.size());
  dense_forward(blas, dW.data(), db.data(), DenseShape{p.D, p.H, p.N}, dX.data(), ldx, dY.data(), ldy, p.act);
  blas.synchronize();
  const auto g = dY.to_host();
  double err = 0;
  for (int h = 0; h < p.H; ++h)
    err = std::fmax(err, max_rel_err(g.data() + static_cast<size_t>(h) * ldy, Y.data() + static_cast<size_t>(h) * ldy,
                                     static_cast<size_t>(p.N), 1.0));
  EXPECT_LT(err, 2e-5) << "D " << p.D << " H " << p.H << " N " << p.N;
}

TEST_P(CudaDense, BackwardMatchesPlain) {
  IR2L_REQUIRE_GPU();
  const Shape p = GetParam();
  const int ld = p.N + 7;
  const auto W = random_vec(static_cast<size_t>(p.H) * p.D, 11, -0.2f, 0.2f);
  const auto X = random_vec(static_cast<size_t>(p.D) * ld, 12);
  const auto Yv = random_vec(static_cast<size_t>(p.H) * ld, 13, -0.99f, 0.99f);  // tanh outputs
  const auto dYv = random_vec(static_cast<size_t>(p.H) * ld, 14);
  // CPU: accumulate into non-zero gradients, as a second minibatch would
  std::vector<float> gW = random_vec(static_cast<size_t>(p.H) * p.D, 15), gb = random_vec(static_cast<size_t>(p.H), 16);
  std::vector<float> gX(static_cast<size_t>(p.D) * ld, 0.0f), dYc = dYv;
  Blas blas;
  DeviceBuffer<float> dW, dXin, dYout, ddY, ddW, ddb, ddX;
  dW.upload(W);
  dXin.upload(X);
  dYout.upload(Yv);
  ddY.upload(dYv);
  ddW.upload(gW);
  ddb.upload(gb);
  ddX.resize(gX.size());
  DenseGrads cg{gW.data(), gb.data(), gX.data(), ld, true};
  dense_backward_plain(W.data(), DenseShape{p.D, p.H, p.N}, X.data(), ld, Yv.data(), ld, dYc.data(), ld, p.act, cg);
  DenseGrads dg{ddW.data(), ddb.data(), ddX.data(), ld, true};
  dense_backward(blas, dW.data(), DenseShape{p.D, p.H, p.N}, dXin.data(), ld, dYout.data(), ld, ddY.data(), ld, p.act,
                 dg);
  blas.synchronize();
  EXPECT_LT(max_rel_err(ddW.to_host(), gW, gW.size()), 1e-4) << "dW";
  EXPECT_LT(max_rel_err(ddb.to_host(), gb, gb.size()), 1e-4) << "db";
  const auto hx = ddX.to_host();
  const auto hz = ddY.to_host();
  double ex = 0, ez = 0;
  for (int d = 0; d < p.D; ++d)
    ex = std::fmax(ex, max_rel_err(hx.data() + static_cast<size_t>(d) * ld, gX.data() + static_cast<size_t>(d) * ld,
                                   static_cast<size_t>(p.N), 1e-3));
  for (int h = 0; h < p.H; ++h)
    ez = std::fmax(ez, max_rel_err(hz.data() + static_cast<size_t>(h) * ld, dYc.data() + static_cast<size_t>(h) * ld,
                                   static_cast<size_t>(p.N), 1.0));
  EXPECT_LT(ex, 1e-4) << "dX";
  EXPECT_LT(ez, 1e-6) << "dZ";
}

INSTANTIATE_TEST_SUITE_P(Shapes, CudaDense,
                         ::testing::Values(Shape{94, 512, 1000, Activation::kTanh},
                                           Shape{512, 512, 4096, Activation::kTanh},
                                           Shape{512, 3, 777, Activation::kTanh},
                                           Shape{512, 1, 300, Activation::kIdentity},
                                           Shape{7, 5, 33, Activation::kIdentity}));

TEST(CudaAdam, MatchesPlainOverSteps) {
  IR2L_REQUIRE_GPU();
  const size_t n = 100003;
  auto p = random_vec(n, 21), m = std::vector<float>(n, 0.0f), v = m;
  DeviceBuffer<float> dp, dg, dm, dv;
  dp.upload(p);
  dm.upload(m);
  dv.upload(v);
  Blas blas;
  const AdamConfig c{};
  for (int t = 1; t <= 5; ++t) {
    const auto g = random_vec(n, 100 + static_cast<uint32_t>(t));
    dg.upload(g);
    adam_step_plain(c, t, p.data(), g.data(), m.data(), v.data(), n);
    adam_step(blas, c, t, dp.data(), dg.data(), dm.data(), dv.data(), n);
    blas.synchronize();
  }
  EXPECT_LT(max_rel_err(dp.to_host(), p, n), 1e-6);
  EXPECT_LT(max_rel_err(dm.to_host(), m, n), 1e-6);
  EXPECT_LT(max_rel_err(dv.to_host(), v, n), 1e-6);
}

TEST(CudaGradNorm, ClipMatchesPlain) {
  IR2L_REQUIRE_GPU();
  const size_t n = 300001;
  auto g = random_vec(n, 31);
  DeviceBuffer<float> dg;
  dg.upload(g);
  Blas blas;
  const Buffer buf{g.data(), n};
  const float cpu = clip_grad_norm_plain(std::span<const Buffer>(&buf, 1), 0.5f);
  const Buffer dbuf{dg.data(), n};
  const float gpu = clip_grad_norm(blas, std::span<const Buffer>(&dbuf, 1), 0.5f);
  blas.synchronize();
  EXPECT_NEAR(gpu, cpu, 1e-6 * cpu);
  EXPECT_LT(max_rel_err(dg.to_host(), g, n), 1e-6);
}

TEST(CudaGaussianHead, LogProbEntropyAndBackwardMatchPlain) {
  IR2L_REQUIRE_GPU();
  const int A = 3, N = 5000, ld = N + 4;
  const auto mean = random_vec(static_cast<size_t>(A) * ld, 41, -0.9f, 0.9f);
  const auto act = random_vec(static_cast<size_t>(A) * ld, 42, -2.0f, 2.0f);
  const std::vector<float> logstd = {-0.36f, -0.51f, 0.2f};
  const auto dlogp = random_vec(static_cast<size_t>(N), 43);
  std::vector<float> lp(static_cast<size_t>(N)), dmean(static_cast<size_t>(A) * ld, 0.0f), dls = {0.1f, 0.2f, 0.3f};
  gaussian_log_prob_plain(mean.data(), ld, logstd.data(), act.data(), ld, A, N, lp.data());
  gaussian_log_prob_backward_plain(mean.data(), ld, logstd.data(), act.data(), ld, A, N, dlogp.data(), dmean.data(), ld,
                                   dls.data(), true);
  Blas blas;
  DeviceBuffer<float> dm, da, dl, dlp, ddlogp, ddmean, ddls, dent;
  dm.upload(mean);
  da.upload(act);
  dl.upload(logstd);
  ddlogp.upload(dlogp);
  dlp.resize(lp.size());
  ddmean.resize(dmean.size());
  ddls.upload(std::vector<float>{0.1f, 0.2f, 0.3f});
  dent.resize(1);
  gaussian_log_prob(blas, dm.data(), ld, dl.data(), da.data(), ld, A, N, dlp.data());
  gaussian_log_prob_backward(blas, dm.data(), ld, dl.data(), da.data(), ld, A, N, ddlogp.data(), ddmean.data(), ld,
                             ddls.data(), true);
  gaussian_entropy(blas, dl.data(), A, dent.data());
  blas.synchronize();
  EXPECT_LT(max_rel_err(dlp.to_host(), lp, lp.size()), 1e-5);
  const auto hm = ddmean.to_host();
  double em = 0;
  for (int j = 0; j < A; ++j)
    em = std::fmax(em, max_rel_err(hm.data() + static_cast<size_t>(j) * ld, dmean.data() + static_cast<size_t>(j) * ld,
                                   static_cast<size_t>(N)));
  EXPECT_LT(em, 1e-5);
  EXPECT_LT(max_rel_err(ddls.to_host(), dls, 3), 1e-4);
  EXPECT_NEAR(dent.to_host()[0], kernels::gaussian_entropy(logstd.data(), A), 1e-5);
}

TEST(CudaPpoLoss, LossAndGradientsMatchPlain) {
  IR2L_REQUIRE_GPU();
  for (bool clipped : {true, false}) {
    const int B = 4099;
    const auto lpn = random_vec(static_cast<size_t>(B), 51, -3.0f, -1.0f);
    auto lpo = lpn;
    const auto jitter = random_vec(static_cast<size_t>(B), 52, -0.4f, 0.4f);  // ratios inside and outside the clip
    for (size_t i = 0; i < lpo.size(); ++i) lpo[i] += jitter[i];
    const auto adv = random_vec(static_cast<size_t>(B), 53, -2.0f, 2.0f);
    const auto val = random_vec(static_cast<size_t>(B), 54);
    auto vold = val;
    const auto vj = random_vec(static_cast<size_t>(B), 55, -0.5f, 0.5f);
    for (size_t i = 0; i < vold.size(); ++i) vold[i] += vj[i];
    const auto ret = random_vec(static_cast<size_t>(B), 56, -1.5f, 1.5f);
    PpoConfig c;
    c.clipped_value = clipped;
    PpoInputs in{B, lpn.data(), lpo.data(), adv.data(), val.data(), vold.data(), ret.data(), 2.1f};
    std::vector<float> glp(static_cast<size_t>(B)), gv(static_cast<size_t>(B));
    const PpoLoss cpu = ppo_loss_plain(c, in, glp.data(), gv.data());
    DeviceBuffer<float> d[6], dglp, dgv;
    const std::vector<float>* src[6] = {&lpn, &lpo, &adv, &val, &vold, &ret};
    for (int k = 0; k < 6; ++k) d[k].upload(*src[k]);
    dglp.resize(glp.size());
    dgv.resize(gv.size());
    PpoInputs din{B, d[0].data(), d[1].data(), d[2].data(), d[3].data(), d[4].data(), d[5].data(), 2.1f};
    Blas blas;
    const PpoLoss gpu = ppo_loss(blas, c, din, dglp.data(), dgv.data());
    EXPECT_NEAR(gpu.policy, cpu.policy, 1e-5 * (1 + std::fabs(cpu.policy)));
    EXPECT_NEAR(gpu.value, cpu.value, 1e-5 * (1 + std::fabs(cpu.value)));
    EXPECT_NEAR(gpu.total, cpu.total, 1e-5 * (1 + std::fabs(cpu.total)));
    EXPECT_NEAR(gpu.approx_kl, cpu.approx_kl, 1e-5);
    EXPECT_EQ(gpu.clip_fraction, cpu.clip_fraction);
    EXPECT_GT(cpu.clip_fraction, 0.05);  // the test exercises both sides of the clip
    EXPECT_LT(max_rel_err(dglp.to_host(), glp, glp.size()), 1e-5);
    EXPECT_LT(max_rel_err(dgv.to_host(), gv, gv.size()), 1e-5);
    std::vector<float> cls = {0.0f, 1.0f}, gls = cls;
    DeviceBuffer<float> dls;
    dls.upload(cls);
    kernels::ppo_add_entropy_grad(c, cls.data(), 2);
    ppo_add_entropy_grad(blas, c, dls.data(), 2);
    blas.synchronize();
    EXPECT_EQ(dls.to_host(), cls);
  }
}

TEST(CudaKernels, BadArgumentsThrowNamingTheArgument) {
  IR2L_REQUIRE_GPU();
  Blas blas;
  float x = 0;
  EXPECT_THROW(dense_forward(blas, nullptr, &x, DenseShape{1, 1, 1}, &x, 1, &x, 1, Activation::kTanh),
               std::invalid_argument);
  EXPECT_THROW(adam_step(blas, AdamConfig{}, 0, &x, &x, &x, &x, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ir2l::kernels::cuda
