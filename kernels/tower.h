// Whole towers (Mlp) over a batch in the [feature][sample] layout.
//
// Inference (tower_infer): streams the batch in tiles of kTowerTile samples; each thread pushes its
// tile through every layer with two ping-pong buffers of max_width x tile (in L2), so no full-batch
// activation is ever stored. Output Y[out][N] (ldy >= N). Twin: tower_infer_plain (Eigen, layer by
// layer over the whole batch).
//
// Training: tower_forward_train keeps each layer's output in TowerActivations for backward;
// tower_backward writes (or adds, accumulate) dL/dparams into net.grads from dL/d(output).
// Twins: *_plain (Eigen).
#pragma once

#include <vector>

#include "common/aligned.h"
#include "kernels/mlp.h"

namespace ir2l::kernels {

inline constexpr int kTowerTile = 128;

void tower_infer(const Mlp& net, const float* X, int ldx, int N, float* Y, int ldy);
void tower_infer_plain(const Mlp& net, const float* X, int ldx, int N, float* Y, int ldy);

class TowerActivations {
 public:
  void resize(const Mlp& net, int N);
  int batch() const { return n_; }
  int ld() const { return ld_; }
  float* out(int l) { return outs_[static_cast<std::size_t>(l)].data(); }
  const float* out(int l) const { return outs_[static_cast<std::size_t>(l)].data(); }
  float* grad(int i) { return grads_[static_cast<std::size_t>(i)].data(); }

 private:
  int n_ = 0, ld_ = 0;
  std::vector<AlignedVector<float>> outs_;
  AlignedVector<float> grads_[2];
};

void tower_forward_train(const Mlp& net, const float* X, int ldx, int N, TowerActivations& acts);
void tower_forward_train_plain(const Mlp& net, const float* X, int ldx, int N, TowerActivations& acts);

// dOut[out][N] (ldd >= N) is read, not modified. X must be the input of the matching forward.
void tower_backward(Mlp& net, const float* X, int ldx, int N, TowerActivations& acts, const float* dOut, int ldd,
                    bool accumulate = false);
void tower_backward_plain(Mlp& net, const float* X, int ldx, int N, TowerActivations& acts, const float* dOut, int ldd,
                          bool accumulate = false);

}  // namespace ir2l::kernels
