// A tower of dense layers: sizes, per-layer activation, and one flat parameter buffer (every layer's
// W row-major then b, each block starting on a 64-byte boundary, padding zero) plus `extra`
// trailing parameters (e.g. the Gaussian head's log-std), and a same-shaped gradient buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "kernels/activation.h"
#include "kernels/bf16.h"

namespace ir2l::kernels {

struct LayerLayout {
  int in = 0, out = 0;
  Activation act = Activation::kIdentity;
  std::size_t w = 0;  // offset of W[out][in] in the flat buffer
  std::size_t b = 0;  // offset of b[out]
};

class Mlp {
 public:
  // sizes = {in, h1, ..., out}; hidden layers use `hidden`, the last one `output`
  Mlp(const std::vector<int>& sizes, Activation hidden, Activation output, int extra = 0);

  int num_layers() const { return static_cast<int>(layers_.size()); }
  const LayerLayout& layer(int l) const { return layers_[static_cast<std::size_t>(l)]; }
  int input_dim() const { return layers_.front().in; }
  int output_dim() const { return layers_.back().out; }
  int max_width() const;
  std::size_t num_params() const { return params.size(); }
  std::size_t extra_offset() const { return extra_; }
  int extra_count() const { return extra_count_; }
  double flops_per_sample() const;  // 2·Σ in·out (forward)

  float* W(int l) { return params.data() + layer(l).w; }
  const float* W(int l) const { return params.data() + layer(l).w; }
  float* b(int l) { return params.data() + layer(l).b; }
  const float* b(int l) const { return params.data() + layer(l).b; }
  float* dW(int l) { return grads.data() + layer(l).w; }
  float* db(int l) { return grads.data() + layer(l).b; }
  float* extra() { return params.data() + extra_; }
  const float* extra() const { return params.data() + extra_; }
  float* dextra() { return grads.data() + extra_; }

  // PyTorch-default init of every Linear: W and b ~ U(−1/√in, 1/√in), drawn from
  // CounterRng(seed, net_id, layer, kStreamInit), W row-major first, then b. Extras are left alone.
  void init(std::uint64_t seed, std::uint32_t net_id);
  void zero_grads();

  AlignedVector<float> params, grads;
  // the arithmetic of every product in this tower's forward and backward (kernels/bf16.h); the
  // parameters and gradients themselves are always FP32
  Precision precision = Precision::kFp32;

 private:
  std::vector<LayerLayout> layers_;
  std::size_t extra_ = 0;
  int extra_count_ = 0;
};

}  // namespace ir2l::kernels
