#include "kernels/packed_tower.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "kernels/gemm.h"
#include "kernels/tower.h"
#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::random_vec;

// PackedTower::infer is bit-identical to tower_infer (which repacks per call) for batches of one
// tile (row-split path) and of several tiles (tiled path), on 1 and 2 threads; within 5e-6 of plain.
TEST(PackedTower, BitIdenticalToTowerInferAndCloseToPlain) {
  Mlp net({92, 512, 512, 512, 2}, Activation::kTanh, Activation::kTanh, 2);
  net.init(4, 2);
  PackedTower packed(net);
  for (int N : {1, 7, 24, 128, 200}) {
    const int ldx = N + 5;
    auto X = random_vec(static_cast<std::size_t>(92) * ldx, 10 + N);
    AlignedVector<float> Yr(2 * static_cast<std::size_t>(N)), Yp(Yr.size()), Y1(Yr.size()), Y2(Yr.size());
    tower_infer(net, X.data(), ldx, N, Yr.data(), N);
    tower_infer_plain(net, X.data(), ldx, N, Yp.data(), N);
    test::with_threads(1, [&] { packed.infer(X.data(), ldx, N, Y1.data(), N); });
    test::with_threads(2, [&] { packed.infer(X.data(), ldx, N, Y2.data(), N); });
    EXPECT_TRUE(test::bit_equal(Y1.data(), Yr.data(), Yr.size())) << "N=" << N;
    EXPECT_TRUE(test::bit_equal(Y2.data(), Yr.data(), Yr.size())) << "N=" << N;
    const double e = test::max_rel_err(Y2.data(), Yp.data(), Yp.size());
    std::printf("[ packed tower vs plain ] N=%d max rel err %.2e\n", N, e);
    EXPECT_LT(e, 5e-6);
  }
}

// the rollout's three towers in one group (different input and output sizes, an identity head);
// 2 threads take whole jobs each (count >= threads), 4 threads split the rows of all jobs' layers
TEST(PackedTower, GroupMatchesSeparateCalls) {
  Mlp pa({92, 96, 64, 2}, Activation::kTanh, Activation::kTanh, 2),
      pc({92, 96, 64, 1}, Activation::kTanh, Activation::kIdentity);
  Mlp ia({94, 128, 3}, Activation::kTanh, Activation::kTanh, 3);
  pa.init(1, 0);
  pc.init(1, 1);
  ia.init(2, 2);
  const PackedTower tpa(pa), tpc(pc), tia(ia);
  for (int N : {3, 24, 130}) {
    auto Xp = random_vec(static_cast<std::size_t>(92) * N, 20);
    auto Xi = random_vec(static_cast<std::size_t>(94) * (N + 1), 21);
    AlignedVector<float> ya(2 * static_cast<std::size_t>(N)), yc(static_cast<std::size_t>(N)),
        yi(3 * static_cast<std::size_t>(N));
    AlignedVector<float> ga(ya.size()), gc(yc.size()), gi(yi.size());
    tower_infer(pa, Xp.data(), N, N, ya.data(), N);
    tower_infer(pc, Xp.data(), N, N, yc.data(), N);
    tower_infer(ia, Xi.data(), N + 1, N, yi.data(), N);
    for (int threads : {1, 2, 4}) {
      const PackedJob jobs[] = {{&tpa, Xp.data(), N, ga.data(), N},
                                {&tpc, Xp.data(), N, gc.data(), N},
                                {&tia, Xi.data(), N + 1, gi.data(), N}};
      test::with_threads(threads, [&] { packed_infer_group(jobs, 3, N); });
      EXPECT_TRUE(test::bit_equal(ga.data(), ya.data(), ya.size())) << "N=" << N << " threads=" << threads;
      EXPECT_TRUE(test::bit_equal(gc.data(), yc.data(), yc.size())) << "N=" << N << " threads=" << threads;
      EXPECT_TRUE(test::bit_equal(gi.data(), yi.data(), yi.size())) << "N=" << N << " threads=" << threads;
    }
  }
}

// B packed once (pack_b_matrix) with a per-column bias: bit-identical to gemm packing B itself with
// the bias added the same way, and close to the plain twin (edge sizes: partial panels and blocks)
TEST(PackedTower, GemmPackedBAndColumnBias) {
  for (const int M : {1, 12, 25}) {
    const int N = 45, K = 37;
    auto A = random_vec(static_cast<std::size_t>(K) * M, 40 + M), W = random_vec(static_cast<std::size_t>(N) * K, 41);
    auto bias = random_vec(N, 42);
    AlignedVector<float> pb(packed_b_size(N, K)), c1(static_cast<std::size_t>(M) * 48), c2(c1.size()), cp(c1.size());
    GemmArgs g;  // C[M][N] = tanh(Aᵀ·Wᵀ + bias_cols): A stored [K][M], W stored [N][K]
    g.trans_a = true;
    g.trans_b = true;
    g.M = M;
    g.N = N;
    g.K = K;
    g.A = A.data();
    g.lda = M;
    g.B = W.data();
    g.ldb = K;
    g.bias_cols = bias.data();
    g.act = Activation::kTanh;
    g.ldc = 48;
    g.C = c1.data();
    gemm(g, false);
    g.C = cp.data();
    gemm_plain(g);
    pack_b_matrix(g, pb.data());
    GemmArgs h = g;
    h.B = nullptr;
    h.packed_b = pb.data();
    h.C = c2.data();
    gemm(h, false);
    EXPECT_TRUE(test::bit_equal(c1.data(), c2.data(), c1.size())) << "M=" << M;
    EXPECT_LT(test::max_rel_err(c1.data(), cp.data(), c1.size(), 1e-3), 5e-6) << "M=" << M;
  }
}

// every batch size up to 72 (sample-major where it pads less: N <= 12, 13..24, 33..36, 37..48, 65..72)
// and odd widths (partial panels, row blocks, leading dimensions), on 1, 2 and 4 threads: bit-identical
// to tower_infer, alone and in a group
TEST(PackedTower, SampleMajorSmallBatchesBitIdentical) {
  Mlp a({29, 40, 53, 3}, Activation::kTanh, Activation::kTanh),
      c({29, 40, 1}, Activation::kTanh, Activation::kIdentity);
  a.init(5, 0);
  c.init(5, 1);
  const PackedTower ta(a), tc(c);
  int sample_major = 0;
  for (int N = 1; N <= 72; ++N) {
    sample_major += ta.sample_major(N);
    const int ldx = N + 3;
    auto X = random_vec(static_cast<std::size_t>(29) * ldx, 50 + N);
    AlignedVector<float> ra(3 * static_cast<std::size_t>(N)), rc(static_cast<std::size_t>(N)), ya(ra.size()),
        yc(rc.size());
    tower_infer(a, X.data(), ldx, N, ra.data(), N);
    tower_infer(c, X.data(), ldx, N, rc.data(), N);
    ta.infer(X.data(), ldx, N, ya.data(), N, 1);
    EXPECT_TRUE(test::bit_equal(ya.data(), ra.data(), ra.size())) << "N=" << N;
    std::fill(ya.begin(), ya.end(), 0.0f);
    const PackedJob jobs[] = {{&ta, X.data(), ldx, ya.data(), N}, {&tc, X.data(), ldx, yc.data(), N}};
    packed_infer_group(jobs, 2, N, 1);
    EXPECT_TRUE(test::bit_equal(ya.data(), ra.data(), ra.size())) << "group N=" << N;
    EXPECT_TRUE(test::bit_equal(yc.data(), rc.data(), rc.size())) << "group N=" << N;
  }
  if (gemm_row_block() < gemm_col_block()) {
    EXPECT_GT(sample_major, 30);  // SIMD builds take that path
  }
  // split over 2 and 4 threads (column panels of the sample-major layers, row blocks of the output)
  Mlp big({29, 200, 150, 3}, Activation::kTanh, Activation::kTanh);
  big.init(5, 3);
  const PackedTower tb(big);
  for (int N : {1, 5, 12, 13, 24, 33, 36, 48, 70}) {
    auto X = random_vec(static_cast<std::size_t>(29) * N, 60 + N);
    AlignedVector<float> r(3 * static_cast<std::size_t>(N)), y(r.size());
    tower_infer(big, X.data(), N, N, r.data(), N);
    for (int threads : {1, 2, 4}) {
      std::fill(y.begin(), y.end(), 0.0f);
      tb.infer(X.data(), N, N, y.data(), N, threads);
      EXPECT_TRUE(test::bit_equal(y.data(), r.data(), r.size())) << "N=" << N << " threads=" << threads;
    }
  }
  // a one-layer tower has no hidden layer to run sample-major
  Mlp one({29, 3}, Activation::kTanh, Activation::kIdentity);
  one.init(5, 2);
  EXPECT_FALSE(PackedTower(one).sample_major(8));
}

// the packed copy does not follow the Mlp: stale until pack() again; invalidate() makes infer throw
TEST(PackedTower, RepackAfterParameterChangeAndInvalidate) {
  Mlp net({10, 32, 4}, Activation::kTanh, Activation::kIdentity);
  net.init(7, 0);
  PackedTower t(net);
  const int N = 5;
  auto X = random_vec(10 * N, 30);
  AlignedVector<float> y0(4 * N), y1(4 * N), r(4 * N);
  t.infer(X.data(), N, N, y0.data(), N);
  for (auto& p : net.params) p *= 0.5f;
  t.infer(X.data(), N, N, y1.data(), N);
  EXPECT_TRUE(test::bit_equal(y0.data(), y1.data(), y0.size()));  // still the old weights
  t.pack(net);
  t.infer(X.data(), N, N, y1.data(), N);
  tower_infer(net, X.data(), N, N, r.data(), N);
  EXPECT_TRUE(test::bit_equal(y1.data(), r.data(), r.size()));
  t.invalidate();
  EXPECT_FALSE(t.valid());
  EXPECT_THROW(t.infer(X.data(), N, N, y1.data(), N), std::invalid_argument);
  PackedTower empty;
  EXPECT_THROW(empty.infer(X.data(), N, N, y1.data(), N), std::invalid_argument);
  t.pack(net);
  EXPECT_THROW(t.infer(X.data(), N - 1, N, y1.data(), N), std::invalid_argument);  // ldx < N
}

}  // namespace
}  // namespace ir2l::kernels
