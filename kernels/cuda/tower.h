// Towers (kernels::Mlp) on the GPU: CudaMlp holds a device copy of an Mlp's flat parameter and
// gradient buffers (same offsets, kernels/mlp.h), CudaActivations every layer's output for
// backward; forward / backward mirror kernels::tower_forward_train / tower_backward layer by layer
// with the dense kernels of kernels/cuda/kernels.h. Device pointers throughout.
#pragma once

#include <vector>

#include "kernels/cuda/blas.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/mlp.h"

namespace ir2l::kernels::cuda {

class CudaMlp {
 public:
  explicit CudaMlp(const Mlp& host);  // layout and parameters (gradients zeroed)

  const Mlp& layout() const { return layout_; }
  int num_layers() const { return layout_.num_layers(); }
  std::size_t num_params() const { return params_.size(); }
  float* params() { return params_.data(); }
  const float* params() const { return params_.data(); }
  float* grads() { return grads_.data(); }
  const float* W(int l) const { return params_.data() + layout_.layer(l).w; }
  const float* b(int l) const { return params_.data() + layout_.layer(l).b; }
  float* dW(int l) { return grads_.data() + layout_.layer(l).w; }
  float* db(int l) { return grads_.data() + layout_.layer(l).b; }
  float* extra() { return params_.data() + layout_.extra_offset(); }
  float* dextra() { return grads_.data() + layout_.extra_offset(); }

  // parameters and gradients into a host Mlp of the same layout
  void download(Mlp& host) const;
  void zero_grads() { grads_.zero(); }

 private:
  Mlp layout_;
  DeviceBuffer<float> params_, grads_;
};

class CudaActivations {
 public:
  void resize(const Mlp& net, int N);  // ld = N rounded up to 16, as TowerActivations
  int batch() const { return n_; }
  int ld() const { return ld_; }
  float* out(int l) { return outs_[static_cast<std::size_t>(l)].data(); }
  const float* out(int l) const { return outs_[static_cast<std::size_t>(l)].data(); }
  float* grad(int i) { return grads_[i].data(); }

 private:
  int n_ = 0, ld_ = 0;
  std::vector<DeviceBuffer<float>> outs_;
  DeviceBuffer<float> grads_[2];
};

void tower_forward_train(Blas& blas, const CudaMlp& net, const float* X, int ldx, int N, CudaActivations& acts);
// dOut[out][N] (ldd >= N) is read, not modified; writes (or adds to) net's gradients
void tower_backward(Blas& blas, CudaMlp& net, const float* X, int ldx, int N, CudaActivations& acts, const float* dOut,
                    int ldd, bool accumulate = false);

}  // namespace ir2l::kernels::cuda
