// OverallProgress: runs and samples done, the ETA from the rate of the runs this process trained.
#include "rl/overall_progress.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace ir2l::rl {
namespace {

TEST(OverallProgress, FormatDuration) {
  EXPECT_EQ(format_duration(42), "42s");
  EXPECT_EQ(format_duration(187), "3m07s");
  EXPECT_EQ(format_duration(7500), "2h05m");
  EXPECT_EQ(format_duration(100 * 3600 + 59), "100h00m");
}

TEST(OverallProgress, EtaFromTheTrainedRunsRate) {
  OverallProgress p({100, 300, 600});
  EXPECT_DOUBLE_EQ(p.total_samples(), 1000);
  // 100 samples in 10 s -> 10 samples/s; 900 left -> 90 s
  EXPECT_EQ(p.done(0, "phase1", true, 10),
            "run 1/3 done (phase1) | 100 of 1e+03 env samples (10.0 %) | elapsed 10s | ETA 1m30s");
  // 400 samples in 20 s -> 20 samples/s; 600 left -> 30 s
  EXPECT_EQ(p.done(1, "phase2", true, 20),
            "run 2/3 done (phase2) | 400 of 1e+03 env samples (40.0 %) | elapsed 20s | ETA 30s");
  EXPECT_EQ(p.done(2, "t", true, 50),
            "run 3/3 done (t) | 1e+03 of 1e+03 env samples (100.0 %) | elapsed 50s | all done");
}

TEST(OverallProgress, ReusedRunsCountAsDoneButNotInTheRate) {
  OverallProgress p({500, 100, 400});
  EXPECT_EQ(p.done(0, "a", false, 0),
            "run 1/3 done (a) | 500 of 1e+03 env samples (50.0 %) | elapsed 0s | ETA after the first trained run");
  // only run 1 was trained: 100 samples in 5 s -> 20 samples/s; 400 left -> 20 s
  EXPECT_EQ(p.done(1, "b", true, 5), "run 2/3 done (b) | 600 of 1e+03 env samples (60.0 %) | elapsed 5s | ETA 20s");
}

TEST(OverallProgress, UnknownOrRepeatedRunIsALogicError) {
  OverallProgress p({1, 2});
  EXPECT_THROW(p.done(2, "x", true, 1), std::logic_error);
  EXPECT_THROW(p.done(-1, "x", true, 1), std::logic_error);
  p.done(0, "x", true, 1);
  EXPECT_THROW(p.done(0, "x", true, 1), std::logic_error);
}

}  // namespace
}  // namespace ir2l::rl
