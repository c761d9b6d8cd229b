#include "kernels/dense.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <tuple>

#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;

struct Case {
  int H, D, N, pad;
  Activation act;
};

class DenseForward : public ::testing::TestWithParam<Case> {};

// fast vs plain twin and vs double reference; error is relative to the largest |output|
TEST_P(DenseForward, FastMatchesPlainAndDouble) {
  const Case c = GetParam();
  const int ldx = c.N + c.pad, ldy = c.N + 2 * c.pad;
  auto W = random_vec(static_cast<std::size_t>(c.H) * c.D, 1, -0.5f, 0.5f);
  auto b = random_vec(static_cast<std::size_t>(c.H), 2, -0.5f, 0.5f);
  auto X = random_vec(static_cast<std::size_t>(c.D) * ldx, 3);
  AlignedVector<float> Yf(static_cast<std::size_t>(c.H) * ldy, 7.0f), Yp = Yf;
  const DenseShape s{c.D, c.H, c.N};
  dense_forward(W.data(), b.data(), s, X.data(), ldx, Yf.data(), ldy, c.act);
  dense_forward_plain(W.data(), b.data(), s, X.data(), ldx, Yp.data(), ldy, c.act);
  // compact copies for the reference
  std::vector<double> Xd(static_cast<std::size_t>(c.D) * c.N);
  for (int k = 0; k < c.D; ++k)
    for (int n = 0; n < c.N; ++n) Xd[static_cast<std::size_t>(k) * c.N + n] = X[static_cast<std::size_t>(k) * ldx + n];
  const auto Wd = test::to_double(W.data(), W.size()), bd = test::to_double(b.data(), b.size());
  const auto ref = test::ref_dense(Wd.data(), bd.data(), c.H, c.D, c.N, Xd.data(), c.act == Activation::kTanh);
  AlignedVector<float> f(ref.size()), p(ref.size());
  for (int i = 0; i < c.H; ++i)
    for (int n = 0; n < c.N; ++n) {
      f[static_cast<std::size_t>(i) * c.N + n] = Yf[static_cast<std::size_t>(i) * ldy + n];
      p[static_cast<std::size_t>(i) * c.N + n] = Yp[static_cast<std::size_t>(i) * ldy + n];
    }
  const double e_fd = test::max_rel_err(f.data(), ref.data(), ref.size());
  const double e_pd = test::max_rel_err(p.data(), ref.data(), ref.size());
  const double e_fp = test::max_rel_err(f.data(), p.data(), ref.size());
  std::printf("[ dense %dx%d N=%d %s ] fast-vs-double %.2e  plain-vs-double %.2e  fast-vs-plain %.2e\n", c.H, c.D, c.N,
              activation_name(c.act), e_fd, e_pd, e_fp);
  // float accumulation over D terms: bound grows with D (about D·ε/8 relative to the largest output)
  const double tol = 1e-6 + 1e-8 * c.D;
  EXPECT_LT(e_fd, tol);
  EXPECT_LT(e_fp, 2 * tol);
  // padding past N untouched
  for (int i = 0; i < c.H; ++i)
    for (int n = c.N; n < ldy; ++n) ASSERT_EQ(Yf[static_cast<std::size_t>(i) * ldy + n], 7.0f);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, DenseForward,
    ::testing::Values(Case{1, 1, 1, 0, Activation::kIdentity}, Case{2, 3, 5, 1, Activation::kTanh},
                      Case{13, 7, 33, 3, Activation::kTanh}, Case{12, 16, 32, 0, Activation::kIdentity},
                      Case{37, 94, 150, 5, Activation::kTanh}, Case{25, 300, 130, 0, Activation::kTanh},
                      Case{5, 1100, 300, 0, Activation::kTanh},  // K > 1024: K blocks, staged C
                      Case{3, 512, 70, 2, Activation::kTanh}, Case{64, 64, 257, 0, Activation::kIdentity}));

TEST(DenseForward, HandWorked2x2) {
  // W = [[1,2],[3,4]], b = [0.5,-1], X (features x samples) = [[1,-1],[0.5,2]]
  const float W[4] = {1, 2, 3, 4}, b[2] = {0.5f, -1.0f}, X[4] = {1, -1, 0.5f, 2};
  float Y[4];
  dense_forward(W, b, DenseShape{2, 2, 2}, X, 2, Y, 2, Activation::kIdentity);
  EXPECT_FLOAT_EQ(Y[0], 2.5f);  // 1*1 + 2*0.5 + 0.5
  EXPECT_FLOAT_EQ(Y[1], 3.5f);  // 1*-1 + 2*2 + 0.5
  EXPECT_FLOAT_EQ(Y[2], 4.0f);  // 3*1 + 4*0.5 - 1
  EXPECT_FLOAT_EQ(Y[3], 4.0f);  // 3*-1 + 4*2 - 1
  dense_forward(W, b, DenseShape{2, 2, 2}, X, 2, Y, 2, Activation::kTanh);
  EXPECT_NEAR(Y[0], 0.98661429815, 2e-7);
  EXPECT_NEAR(Y[1], 0.99817789761, 2e-7);
  EXPECT_NEAR(Y[2], 0.99932929973, 2e-7);
  // backward, identity, dY = I: dW = dY·Xᵀ = [[1,0.5],[-1,2]], db = [1,1], dX = Wᵀ·dY = [[1,3],[2,4]]
  float dY[4] = {1, 0, 0, 1}, dW[4], db[2], dX[4];
  DenseGrads g{dW, db, dX, 2, false};
  dense_backward(W, DenseShape{2, 2, 2}, X, 2, nullptr, 2, dY, 2, Activation::kIdentity, g);
  const float eW[4] = {1, 0.5f, -1, 2}, eX[4] = {1, 3, 2, 4};
  for (int i = 0; i < 4; ++i) {
    EXPECT_FLOAT_EQ(dW[i], eW[i]);
    EXPECT_FLOAT_EQ(dX[i], eX[i]);
  }
  EXPECT_FLOAT_EQ(db[0], 1.0f);
  EXPECT_FLOAT_EQ(db[1], 1.0f);
}

// L = Σ G ⊙ Y; analytic (float, fast) vs central finite differences of the double reference
void check_backward_fd(Activation act, int H, int D, int N) {
  auto W = random_vec(static_cast<std::size_t>(H) * D, 11, -0.6f, 0.6f);
  auto b = random_vec(static_cast<std::size_t>(H), 12, -0.6f, 0.6f);
  auto X = random_vec(static_cast<std::size_t>(D) * N, 13);
  auto G = random_vec(static_cast<std::size_t>(H) * N, 14);
  AlignedVector<float> Y(static_cast<std::size_t>(H) * N);
  dense_forward(W.data(), b.data(), DenseShape{D, H, N}, X.data(), N, Y.data(), N, act);
  AlignedVector<float> dY = G, dW(W.size()), db(b.size()), dX(X.size());
  dense_backward(W.data(), DenseShape{D, H, N}, X.data(), N, Y.data(), N, dY.data(), N, act,
                 DenseGrads{dW.data(), db.data(), dX.data(), N, false});
  auto Wd = test::to_double(W.data(), W.size()), bd = test::to_double(b.data(), b.size()),
       Xd = test::to_double(X.data(), X.size());
  const bool th = act == Activation::kTanh;
  auto loss = [&]() {
    const auto y = test::ref_dense(Wd.data(), bd.data(), H, D, N, Xd.data(), th);
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i) s += G[i] * y[i];
    return s;
  };
  auto fd = [&](std::vector<double>& v) { return test::central_difference(v, loss); };
  const auto gW = fd(Wd), gb = fd(bd), gX = fd(Xd);
  const double eW = test::max_rel_err(dW.data(), gW.data(), gW.size());
  const double eb = test::max_rel_err(db.data(), gb.data(), gb.size());
  const double eX = test::max_rel_err(dX.data(), gX.data(), gX.size());
  std::printf("[ dense backward %s %dx%d N=%d vs FD ] dW %.2e db %.2e dX %.2e\n", activation_name(act), H, D, N, eW, eb,
              eX);
  EXPECT_LT(eW, 1e-5);
  EXPECT_LT(eb, 1e-5);
  EXPECT_LT(eX, 1e-5);
}

TEST(DenseBackward, TanhMatchesFiniteDifferences) { check_backward_fd(Activation::kTanh, 5, 4, 7); }
TEST(DenseBackward, IdentityMatchesFiniteDifferences) { check_backward_fd(Activation::kIdentity, 3, 6, 5); }
TEST(DenseBackward, EdgeSizesMatchFiniteDifferences) { check_backward_fd(Activation::kTanh, 13, 17, 35); }

void check_backward_vs_plain(int H, int D, int N, int ld) {
  auto W = random_vec(static_cast<std::size_t>(H) * D, 21, -0.1f, 0.1f);
  auto X = random_vec(static_cast<std::size_t>(D) * ld, 22);
  auto Y = random_vec(static_cast<std::size_t>(H) * ld, 23, -0.99f, 0.99f);
  auto G = random_vec(static_cast<std::size_t>(H) * ld, 24);
  for (bool acc : {false, true}) {
    AlignedVector<float> dYf = G, dYp = G;
    AlignedVector<float> dWf(W.size(), 0.25f), dWp = dWf, dbf(static_cast<std::size_t>(H), 0.5f), dbp = dbf;
    AlignedVector<float> dXf(static_cast<std::size_t>(D) * ld), dXp(dXf.size());
    dense_backward(W.data(), DenseShape{D, H, N}, X.data(), ld, Y.data(), ld, dYf.data(), ld, Activation::kTanh,
                   DenseGrads{dWf.data(), dbf.data(), dXf.data(), ld, acc});
    dense_backward_plain(W.data(), DenseShape{D, H, N}, X.data(), ld, Y.data(), ld, dYp.data(), ld, Activation::kTanh,
                         DenseGrads{dWp.data(), dbp.data(), dXp.data(), ld, acc});
    const double eW = test::max_rel_err(dWf.data(), dWp.data(), dWf.size());
    const double eb = test::max_rel_err(dbf.data(), dbp.data(), dbf.size());
    double eX = 0, sX = 0;
    for (int k = 0; k < D; ++k)
      for (int n = 0; n < N; ++n) {
        const std::size_t i = static_cast<std::size_t>(k) * ld + n;
        eX = std::max(eX, static_cast<double>(std::fabs(dXf[i] - dXp[i])));
        sX = std::max(sX, static_cast<double>(std::fabs(dXp[i])));
      }
    std::printf("[ dense backward fast vs plain, accumulate=%d ] dW %.2e db %.2e dX %.2e\n", acc, eW, eb, eX / sX);
    EXPECT_LT(eW, 1e-5);
    EXPECT_LT(eb, 1e-5);
    EXPECT_LT(eX / sX, 1e-5);
  }
}

TEST(DenseBackward, FastMatchesPlain) { check_backward_vs_plain(37, 300, 150, 160); }
// dW's reduction over N = 2100 > 1024 runs in K blocks of 512 (plus a tail of 52) with the C block
// staged (ldc = D = 200 is wide); the transposing packs take their 16 x 16 vector path and scalar tails
TEST(DenseBackward, LongReductionFastMatchesPlain) { check_backward_vs_plain(29, 200, 2100, 2110); }

}  // namespace
}  // namespace ir2l::kernels
