// RunningMeanStd against a two-pass computation over all data (with the 1e-4 prior), and the
// return-based reward normalizer against hand values.
#include "rl/running_mean_std.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/philox.h"

namespace ir2l::rl {
namespace {

TEST(RunningMeanStd, MatchesTwoPassOverAllBatches) {
  const int D = 3, n = 24, batches = 7;
  RunningMeanStd rms(D);
  std::vector<std::vector<double>> all(D);
  CounterRng rng(7, 0, 0, 0);
  for (int b = 0; b < batches; ++b) {
    std::vector<float> x(static_cast<std::size_t>(D * n));
    for (int d = 0; d < D; ++d)
      for (int i = 0; i < n; ++i) {
        const float v = (static_cast<float>(d) + 1.0f) * rng.uniform(-1, 1) + 3.0f * static_cast<float>(d);
        x[static_cast<std::size_t>(d * n + i)] = v;
        all[static_cast<std::size_t>(d)].push_back(v);
      }
    rms.update(x.data(), n, n);
  }
  // two-pass over the data merged with the prior (mean 0, var 1, count 1e-4)
  for (int d = 0; d < D; ++d) {
    const auto& v = all[static_cast<std::size_t>(d)];
    double s = 0;
    for (double e : v) s += e;
    const double m = s / static_cast<double>(v.size());
    double q = 0;
    for (double e : v) q += (e - m) * (e - m);
    const double c0 = 1e-4, c1 = static_cast<double>(v.size()), tot = c0 + c1;
    const double mean = m * c1 / tot;
    const double var = (1.0 * c0 + q + m * m * c0 * c1 / tot) / tot;
    EXPECT_NEAR(rms.mean()[static_cast<std::size_t>(d)], mean, 1e-9);
    EXPECT_NEAR(rms.var()[static_cast<std::size_t>(d)], var, 1e-9);
  }
  EXPECT_NEAR(rms.count(), 1e-4 + batches * n, 1e-9);
}

TEST(RunningMeanStd, NormalizesAndClips) {
  RunningMeanStd rms(1);
  rms.mean()[0] = 2.0;
  rms.var()[0] = 4.0;
  const float x[3] = {4.0f, 2.0f, 1000.0f};
  float y[3];
  rms.normalize(x, 3, 3, y, 3, 10.0f);
  EXPECT_NEAR(y[0], 1.0f, 1e-6);
  EXPECT_EQ(y[1], 0.0f);
  EXPECT_EQ(y[2], 10.0f);
}

TEST(ReturnNormalizer, ScalesByReturnStdWithoutMean) {
  ReturnNormalizer rn(2, 0.5f, 10.0f);
  const float r[2] = {1.0f, 3.0f};
  const unsigned char done[2] = {0, 1};
  float out[2];
  rn.step(r, done, out);
  // ret = (1, 3): batch mean 2, var 1; merged with prior: tot = 2.0001,
  // mean = 2*2/2.0001, var = (1e-4 + 2 + 4*1e-4*2/2.0001)/2.0001
  const double tot = 2.0001, var = (1e-4 + 2.0 + 4.0 * 1e-4 * 2.0 / tot) / tot;
  EXPECT_NEAR(out[0], 1.0 / std::sqrt(var + 1e-8), 1e-5);
  EXPECT_NEAR(out[1], 3.0 / std::sqrt(var + 1e-8), 1e-5);
  // world 1 was done: its return restarts; world 0 continues: 0.5*1 + r
  EXPECT_DOUBLE_EQ(rn.returns()[0], 1.0);
  EXPECT_DOUBLE_EQ(rn.returns()[1], 0.0);
  rn.step(r, done, out);
  EXPECT_DOUBLE_EQ(rn.returns()[0], 1.5);
}

}  // namespace
}  // namespace ir2l::rl
