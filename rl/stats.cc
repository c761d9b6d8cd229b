#include "rl/stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace ir2l::rl {
namespace {

// doubled mid-ranks (integers) of the pooled sample x ++ y
std::vector<long> doubled_midranks(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> pooled(x);
  pooled.insert(pooled.end(), y.begin(), y.end());
  for (double v : pooled)
    if (std::isnan(v)) throw std::invalid_argument("mann_whitney_u: NaN in a sample");
  std::vector<std::size_t> order(pooled.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pooled[a] < pooled[b]; });
  std::vector<long> r(pooled.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j < order.size() && pooled[order[j]] == pooled[order[i]]) ++j;
    const long twice = static_cast<long>(i + 1 + j);  // 2 x the mean of the ranks i+1 ... j
    for (std::size_t k = i; k < j; ++k) r[order[k]] = twice;
    i = j;
  }
  return r;
}

double u_of(const std::vector<double>& x, const std::vector<double>& y) {
  double u = 0;
  for (double a : x)
    for (double b : y) u += a > b ? 1.0 : (a == b ? 0.5 : 0.0);
  return u;
}

MannWhitney trivial(const std::vector<double>& x, const std::vector<double>& y) {
  MannWhitney m;
  m.u = u_of(x, y);
  return m;
}

}  // namespace

MannWhitney mann_whitney_u(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size(), m = y.size(), total = n + m;
  if (n == 0 || m == 0) return trivial(x, y);
  const std::vector<long> r = doubled_midranks(x, y);
  MannWhitney out;
  out.u = u_of(x, y);
  out.cliffs_delta = 2 * out.u / static_cast<double>(n * m) - 1;
  long observed = 0;
  for (std::size_t i = 0; i < n; ++i) observed += r[i];
  const long expected2 = static_cast<long>(n * (total + 1));  // E[doubled rank sum] = 2 E[S]
  const long dev_obs = std::labs(observed - expected2);       // 2 |S − E[S]|
  if (total > 400) {
    // normal approximation with the tie correction
    out.exact = false;
    double ties = 0;
    std::vector<long> s = r;
    std::sort(s.begin(), s.end());
    for (std::size_t i = 0; i < s.size();) {
      std::size_t j = i;
      while (j < s.size() && s[j] == s[i]) ++j;
      const double t = static_cast<double>(j - i);
      ties += t * t * t - t;
      i = j;
    }
    const double N = static_cast<double>(total), nn = static_cast<double>(n), mm = static_cast<double>(m);
    const double var = nn * mm / 12.0 * ((N + 1) - ties / (N * (N - 1)));
    const double z = var > 0 ? std::abs(out.u - nn * mm / 2) / std::sqrt(var) : 0.0;
    out.p_value = var > 0 ? std::erfc(z / std::sqrt(2.0)) : 1.0;
    return out;
  }
  // exact: the number of n-subsets of the pooled ranks per doubled rank sum (dynamic programming)
  long max_sum = 0;
  for (long v : r) max_sum += v;
  std::vector<std::vector<long double>> ways(n + 1, std::vector<long double>(static_cast<std::size_t>(max_sum) + 1, 0));
  ways[0][0] = 1;
  for (std::size_t i = 0; i < total; ++i)
    for (std::size_t k = std::min(i + 1, n); k >= 1; --k)
      for (long s = max_sum; s >= r[i]; --s)
        ways[k][static_cast<std::size_t>(s)] += ways[k - 1][static_cast<std::size_t>(s - r[i])];
  long double hit = 0, all = 0;
  for (long s = 0; s <= max_sum; ++s) {
    const long double w = ways[n][static_cast<std::size_t>(s)];
    if (w == 0) continue;
    all += w;
    if (std::labs(s - expected2) >= dev_obs) hit += w;
  }
  out.p_value = std::min(1.0, static_cast<double>(hit / all));
  return out;
}

MannWhitney mann_whitney_u_enumerated(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size(), m = y.size(), total = n + m;
  if (n == 0 || m == 0) return trivial(x, y);
  if (total > 20) throw std::invalid_argument("mann_whitney_u_enumerated: at most 20 values");
  std::vector<double> pooled(x);
  pooled.insert(pooled.end(), y.begin(), y.end());
  MannWhitney out;
  out.u = u_of(x, y);
  out.cliffs_delta = 2 * out.u / static_cast<double>(n * m) - 1;
  const double centre = static_cast<double>(n * m) / 2, dev = std::abs(out.u - centre);
  long hit = 0, all = 0;
  for (unsigned mask = 0; mask < (1u << total); ++mask) {
    if (static_cast<std::size_t>(__builtin_popcount(mask)) != n) continue;
    std::vector<double> a, b;
    for (std::size_t i = 0; i < total; ++i) ((mask >> i) & 1u ? a : b).push_back(pooled[i]);
    ++all;
    if (std::abs(u_of(a, b) - centre) >= dev - 1e-9) ++hit;
  }
  out.p_value = std::min(1.0, static_cast<double>(hit) / static_cast<double>(all));
  return out;
}

}  // namespace ir2l::rl
