// The probes behind ir2l bench's limits: a calibrated probe reports its repeats' median, slowest and
// fastest rate, and a limit whose repeats disagree by more than the tolerance gets a warning that
// names it and its range.
#include "kernels/peak.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

namespace {

using ir2l::kernels::calibrated_median;
using ir2l::kernels::calibrated_probe;
using ir2l::kernels::probe_disagreement;
using ir2l::kernels::ProbeRange;

TEST(Peak, CalibratedProbeReportsMedianSlowestAndFastest) {
  // the calibration calls run(iters) until one call takes 20 ms; then five timed calls
  const std::vector<double> rates = {7.0, 3.0, 9.0, 5.0, 4.0};
  std::size_t timed = 0;
  bool calibrated = false;
  auto run = [&](long iters) {
    if (!calibrated) {
      const auto t0 = std::chrono::steady_clock::now();
      while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(25)) {
      }
      calibrated = true;
      EXPECT_GE(iters, 1);
      return 0.0;
    }
    return rates.at(timed++);
  };
  const ProbeRange r = calibrated_probe(run, 1, 0.001, 5);
  EXPECT_EQ(timed, rates.size());
  EXPECT_EQ(r.median, 5.0);
  EXPECT_EQ(r.lowest, 3.0);
  EXPECT_EQ(r.highest, 9.0);
  timed = 0;
  calibrated = false;
  EXPECT_EQ(calibrated_median(run, 1, 0.001, 5), 5.0);
}

TEST(Peak, DisagreeingRepeatsGetAWarningNamingTheLimit) {
  const std::string w = probe_disagreement("FMA peak", 263, 409, "GFLOP/s");
  EXPECT_NE(w.find("the FMA peak's repeats range 263-409 GFLOP/s"), std::string::npos) << w;
  EXPECT_NE(w.find("1.56x"), std::string::npos) << w;
  EXPECT_EQ(probe_disagreement("memory bandwidth", 10.0, 10.9, "GB/s"), "");  // within 10 %
  EXPECT_NE(probe_disagreement("memory bandwidth", 10.0, 11.1, "GB/s"), "");
  EXPECT_NE(probe_disagreement("memory bandwidth", 10.0, 10.9, "GB/s", 0.05), "");
  EXPECT_EQ(probe_disagreement("FMA peak", 0, 0, "GFLOP/s"), "");  // nothing measured
}

}  // namespace
