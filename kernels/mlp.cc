#include "kernels/mlp.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/philox.h"
#include "kernels/check.h"

namespace ir2l::kernels {

namespace {
std::size_t pad16(std::size_t n) { return (n + 15) / 16 * 16; }
}  // namespace

Mlp::Mlp(const std::vector<int>& sizes, Activation hidden, Activation output, int extra) {
  require(sizes.size() >= 2, "Mlp", "sizes needs at least {in, out}");
  for (std::size_t i = 0; i < sizes.size(); ++i)
    require(sizes[i] > 0, "Mlp", "sizes[" + std::to_string(i) + "] must be > 0");
  require(extra >= 0, "Mlp", "extra must be >= 0");
  std::size_t off = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
    LayerLayout L;
    L.in = sizes[l];
    L.out = sizes[l + 1];
    L.act = l + 2 == sizes.size() ? output : hidden;
    L.w = off;
    off = pad16(off + static_cast<std::size_t>(L.in) * L.out);
    L.b = off;
    off = pad16(off + static_cast<std::size_t>(L.out));
    layers_.push_back(L);
  }
  extra_ = off;
  extra_count_ = extra;
  off = pad16(off + static_cast<std::size_t>(extra));
  params.assign(off, 0.0f);
  grads.assign(off, 0.0f);
}

int Mlp::max_width() const {
  int w = 0;
  for (const auto& L : layers_) w = std::max({w, L.in, L.out});
  return w;
}

double Mlp::flops_per_sample() const {
  double f = 0;
  for (const auto& L : layers_) f += 2.0 * L.in * L.out;
  return f;
}

void Mlp::init(std::uint64_t seed, std::uint32_t net_id) {
  for (int l = 0; l < num_layers(); ++l) {
    const LayerLayout& L = layer(l);
    CounterRng rng(seed, net_id, static_cast<std::uint32_t>(l), kStreamInit);
    const float bound = 1.0f / std::sqrt(static_cast<float>(L.in));
    float* w = W(l);
    for (std::size_t i = 0; i < static_cast<std::size_t>(L.in) * L.out; ++i) w[i] = rng.uniform(-bound, bound);
    float* bb = b(l);
    for (int i = 0; i < L.out; ++i) bb[i] = rng.uniform(-bound, bound);
  }
}

void Mlp::zero_grads() { std::fill(grads.begin(), grads.end(), 0.0f); }

}  // namespace ir2l::kernels
