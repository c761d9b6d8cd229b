// The Mann–Whitney U test against textbook values (exact tables, scipy's documented example), its
// plain twin (every split of the pooled sample enumerated) with and without ties, and Cliff's delta.
#include "rl/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace ir2l::rl {
namespace {

TEST(MannWhitney, TextbookValuesWithoutTies) {
  // complete separation of 3 and 3: P = 2 / C(6,3) = 0.1 (the smallest two-sided exact p)
  MannWhitney m = mann_whitney_u({1, 2, 3}, {4, 5, 6});
  EXPECT_EQ(m.u, 0);
  EXPECT_NEAR(m.p_value, 0.1, 1e-12);
  EXPECT_EQ(m.cliffs_delta, -1);
  EXPECT_TRUE(m.exact);
  // 4 and 4: 2 / 70
  m = mann_whitney_u({5, 6, 7, 8}, {1, 2, 3, 4});
  EXPECT_EQ(m.u, 16);
  EXPECT_NEAR(m.p_value, 2.0 / 70.0, 1e-12);
  EXPECT_EQ(m.cliffs_delta, 1);
  // scipy.stats.mannwhitneyu's documented example (method="exact"): U = 17, p = 0.1111...
  m = mann_whitney_u({19, 22, 16, 29, 24}, {20, 11, 17, 12});
  EXPECT_EQ(m.u, 17);
  EXPECT_NEAR(m.p_value, 1.0 / 9.0, 1e-12);
  EXPECT_NEAR(m.cliffs_delta, 2 * 17.0 / 20 - 1, 1e-12);
  // 10 and 10 seeds, separated: 2 / C(20,10)
  std::vector<double> a, b;
  for (int i = 0; i < 10; ++i) a.push_back(i), b.push_back(100 + i);
  EXPECT_NEAR(mann_whitney_u(a, b).p_value, 2.0 / 184756.0, 1e-15);
  // identical samples: p = 1, delta 0
  m = mann_whitney_u({1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(m.p_value, 1);
  EXPECT_EQ(m.cliffs_delta, 0);
}

TEST(MannWhitney, TiesByHand) {
  // x = {1, 2, 2}, y = {2, 3, 3}: mid-ranks 1, 3, 3 | 3, 5.5, 5.5; U_x = 0.5 + 0.5 = 1 (the 2s tie the 2), rank
  // sum 7 against E = 10.5. Of the C(6,3) = 20 splits, |sum − 10.5| >= 3.5 for {1, 3, 3} (3 ways: two
  // of the three 3s) and {3, 5.5, 5.5} (3 ways): p = 6 / 20
  const MannWhitney m = mann_whitney_u({1, 2, 2}, {2, 3, 3});
  EXPECT_EQ(m.u, 1);
  EXPECT_NEAR(m.p_value, 0.3, 1e-12);
  EXPECT_NEAR(m.cliffs_delta, 2 * 1.0 / 9 - 1, 1e-12);
  // every value tied: p = 1
  EXPECT_EQ(mann_whitney_u({0, 0, 0}, {0, 0}).p_value, 1);
}

TEST(MannWhitney, MatchesThePlainTwin) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 8), m = 1 + static_cast<int>(rng() % 8);
    const int levels = 2 + static_cast<int>(rng() % 6);  // few levels: many ties
    std::vector<double> x, y;
    for (int i = 0; i < n; ++i) x.push_back(static_cast<double>(rng() % levels) * 0.5);
    for (int i = 0; i < m; ++i) y.push_back(static_cast<double>(rng() % levels) * 0.5 + (trial % 3 == 0 ? 1 : 0));
    const MannWhitney fast = mann_whitney_u(x, y), plain = mann_whitney_u_enumerated(x, y);
    SCOPED_TRACE(trial);
    EXPECT_EQ(fast.u, plain.u);
    EXPECT_NEAR(fast.p_value, plain.p_value, 1e-12);
    EXPECT_EQ(fast.cliffs_delta, plain.cliffs_delta);
  }
}

TEST(MannWhitney, LargeSamplesUseTheNormalApproximation) {
  std::vector<double> x, y;
  for (int i = 0; i < 250; ++i) x.push_back(i), y.push_back(i + 0.5);
  const MannWhitney m = mann_whitney_u(x, y);
  EXPECT_FALSE(m.exact);
  EXPECT_GT(m.p_value, 0.5);
  EXPECT_LE(m.p_value, 1);
}

TEST(MannWhitney, EmptyAndNaN) {
  const MannWhitney m = mann_whitney_u({}, {1, 2});
  EXPECT_EQ(m.p_value, 1);
  EXPECT_EQ(m.cliffs_delta, 0);
  EXPECT_THROW(mann_whitney_u({1, std::nan("")}, {2}), std::invalid_argument);
}

}  // namespace
}  // namespace ir2l::rl
