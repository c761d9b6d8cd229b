#include "rl/running_mean_std.h"

#include <algorithm>
#include <cmath>

namespace ir2l::rl {

RunningMeanStd::RunningMeanStd(int dim)
    : mean_(static_cast<std::size_t>(dim), 0.0), var_(static_cast<std::size_t>(dim), 1.0) {}

void RunningMeanStd::update(const float* x, int ld, int n) {
  if (n <= 0) return;
  const double bc = n;
  const double tot = count_ + bc;
  for (std::size_t d = 0; d < mean_.size(); ++d) {
    const float* row = x + d * static_cast<std::size_t>(ld);
    // two-pass batch moments (numpy's mean / var, ddof 0)
    double s = 0;
    for (int i = 0; i < n; ++i) s += row[i];
    const double bm = s / bc;
    double q = 0;
    for (int i = 0; i < n; ++i) {
      const double e = row[i] - bm;
      q += e * e;
    }
    const double bv = q / bc;
    const double delta = bm - mean_[d];
    mean_[d] += delta * bc / tot;
    const double m2 = var_[d] * count_ + bv * bc + delta * delta * count_ * bc / tot;
    var_[d] = m2 / tot;
  }
  count_ = tot;
}

void RunningMeanStd::normalize(const float* x, int ldx, int n, float* y, int ldy, float clip, double eps) const {
  for (std::size_t d = 0; d < mean_.size(); ++d) {
    const float* xr = x + d * static_cast<std::size_t>(ldx);
    float* yr = y + d * static_cast<std::size_t>(ldy);
    const double m = mean_[d], inv = 1.0 / std::sqrt(var_[d] + eps);
    for (int i = 0; i < n; ++i) {
      const double v = (xr[i] - m) * inv;
      yr[i] = static_cast<float>(std::clamp(v, -static_cast<double>(clip), static_cast<double>(clip)));
    }
  }
}

ReturnNormalizer::ReturnNormalizer(int worlds, float gamma, float clip)
    : ret_(static_cast<std::size_t>(worlds), 0.0),
      ret_f_(static_cast<std::size_t>(worlds), 0.0f),
      gamma_(gamma),
      clip_(clip),
      rms_(1) {}

void ReturnNormalizer::reset_returns() { std::fill(ret_.begin(), ret_.end(), 0.0); }

void ReturnNormalizer::step(const float* r, const unsigned char* done, float* out) {
  const int n = static_cast<int>(ret_.size());
  for (int i = 0; i < n; ++i) {
    ret_[static_cast<std::size_t>(i)] = ret_[static_cast<std::size_t>(i)] * gamma_ + r[i];
    ret_f_[static_cast<std::size_t>(i)] = static_cast<float>(ret_[static_cast<std::size_t>(i)]);
  }
  rms_.update(ret_f_.data(), n, n);
  const double inv = 1.0 / std::sqrt(rms_.var()[0] + 1e-8);
  for (int i = 0; i < n; ++i) {
    out[i] = static_cast<float>(std::clamp(r[i] * inv, -static_cast<double>(clip_), static_cast<double>(clip_)));
    if (done[i]) ret_[static_cast<std::size_t>(i)] = 0.0;
  }
}

}  // namespace ir2l::rl
