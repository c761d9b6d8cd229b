// Running mean and variance per component (OpenAI baselines RunningMeanStd, MODEL.md §2 and §6):
// initial mean 0, var 1, count 1e-4; each batch is merged with the parallel-variance formula
// (Chan et al.). Statistics in double; batches are read feature-major, summed in world order, so
// the result never depends on the thread count.
#pragma once

#include <cstddef>
#include <vector>

namespace ir2l::rl {

class RunningMeanStd {
 public:
  explicit RunningMeanStd(int dim = 1);

  int dim() const { return static_cast<int>(mean_.size()); }
  // batch: x[d * ld + i], i < n
  void update(const float* x, int ld, int n);
  // y = clip((x - mean) / sqrt(var + eps), -clip, clip) for the same layout (y may alias x)
  void normalize(const float* x, int ldx, int n, float* y, int ldy, float clip, double eps = 1e-8) const;

  const std::vector<double>& mean() const { return mean_; }
  const std::vector<double>& var() const { return var_; }
  double count() const { return count_; }
  std::vector<double>& mean() { return mean_; }
  std::vector<double>& var() { return var_; }
  void set_count(double c) { count_ = c; }

 private:
  std::vector<double> mean_, var_;
  double count_ = 1e-4;
};

// VecNormalize's reward scaling (MODEL.md §6): per world ret <- gamma * ret + r, the variance of ret
// tracked by a RunningMeanStd(1) updated with all worlds' ret each step,
// r~ = clip(r / sqrt(var + 1e-8), -clip, clip) (no mean subtraction), then ret <- 0 where done.
class ReturnNormalizer {
 public:
  ReturnNormalizer(int worlds = 0, float gamma = 0.99f, float clip = 10.0f);
  void reset_returns();  // ret <- 0 (a fresh batch of episodes)
  // r[n] raw rewards -> out[n] normalized; done[n] ends the world's return afterwards
  void step(const float* r, const unsigned char* done, float* out);

  RunningMeanStd& stats() { return rms_; }
  const RunningMeanStd& stats() const { return rms_; }
  std::vector<double>& returns() { return ret_; }

 private:
  std::vector<double> ret_;
  std::vector<float> ret_f_;
  float gamma_, clip_;
  RunningMeanStd rms_;
};

}  // namespace ir2l::rl
