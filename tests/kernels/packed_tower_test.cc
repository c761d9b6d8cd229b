#include "kernels/packed_tower.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>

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
