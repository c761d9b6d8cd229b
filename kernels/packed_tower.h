// Tower inference with the weights packed once and kept (small-batch rollouts).
//
// tower_infer packs every layer's W into micro-kernel panels on every call: at a rollout's batch of
// 24 samples that repacking (≈ 2.3 MB per 3×512 tower) costs more than the product itself. A
// PackedTower holds the packed panels and a copy of the biases, taken by pack(net); it does NOT follow
// later changes of net.params: call pack() again (or invalidate(), which makes infer() throw) after
// every parameter change. Frozen networks are packed once; a trained one once per update.
//
// infer() is bit-identical to tower_infer(net, ...) for the parameters of the last pack(), for any
// thread count (same micro-kernel, same K order per element). Batches of N <= kPackedRowSplitMax
// samples are run layer by layer, the weights streamed once per call through all N samples; with
// several threads, from kPackedColumnSplitMin samples per thread each thread takes its own columns
// (samples) through every layer of every job (one fork/join, no barrier); below that, a group of at
// least as many jobs as threads gives each thread whole jobs (one fork/join, no barrier, each thread
// streams only its own towers' weights), and otherwise the layers' output rows are split over the
// threads (a barrier per layer). Larger batches stream tiles of kTowerTile samples through all layers
// as tower_infer does.
// `threads` = 0: the OpenMP default (omp_get_max_threads()); 1: the calling thread only (no parallel
// region: a rollout of 24 samples per step is faster serial than with a fork/join and a barrier per
// layer on a shared 2-core machine, see docs/TRAINING.md).
//
// Sample-major small batches: a micro-kernel block is 12 rows × 32 columns (AVX-512), so a layer
// run feature-major (rows = units, columns = samples) pads N samples to a multiple of 32, and run
// sample-major (Yᵀ = Xᵀ·Wᵀ: rows = samples, columns = units) to a multiple of 12. Where the second is
// less work (N = 24, the paper's rollout: 24 rows instead of 32 columns; N <= 12; 33..36; ...),
// infer() and packed_infer_group (for N <= kPackedRowSplitMax) run the hidden layers sample-major
// from a second packed copy of the weights (Wᵀ as B panels, bias per column; threads split their
// column panels) and the output layer feature-major from the sample-major activations. Every element gets the same FMAs
// in the same K order as feature-major (a·b = b·a exactly), so the result is bit-identical whatever the schedule
// (tests/kernels/packed_tower_test.cc, SampleMajor*).
//
// BF16 towers packed while AVX512-BF16 is the active BF16 path (kernels/bf16.h) run on that unit,
// from W and Wᵀ packed for it; elsewhere (the emulation, AMX) on the emulation from `a` and `bt`.
// Both give the same bits; a tower keeps the form of its last pack().
//
// packed_infer_group runs several towers on the same N samples in one parallel region, layer by
// layer in lockstep (one barrier per layer for all of them): the rollout's policy actor, policy
// critic and instinct actor. Each job's result is the same as its own infer().
// Twin: tower_infer_plain on the source Mlp (tests/kernels/packed_tower_test.cc).
#pragma once

#include <cstdint>
#include <vector>

#include "common/aligned.h"
#include "kernels/activation.h"
#include "kernels/mlp.h"

namespace ir2l::kernels {

inline constexpr int kPackedRowSplitMax = 512;
inline constexpr int kPackedColumnSplitMin = 64;  // per thread

class PackedTower {
 public:
  PackedTower() = default;
  explicit PackedTower(const Mlp& net) { pack(net); }

  void pack(const Mlp& net);  // (re)packs W and copies b from net.params now
  void invalidate() { valid_ = false; }
  bool valid() const { return valid_; }

  int num_layers() const { return static_cast<int>(layers_.size()); }
  int input_dim() const { return layers_.empty() ? 0 : layers_.front().in; }
  int output_dim() const { return layers_.empty() ? 0 : layers_.back().out; }
  int max_width() const { return max_width_; }
  Precision precision() const { return precision_; }  // the source Mlp's at the last pack()

  // Y[out][N] (ldy >= N) of X[in][N] (ldx >= N); throws std::invalid_argument when not valid()
  void infer(const float* X, int ldx, int N, float* Y, int ldy, int threads = 0) const;

  struct Layer {
    int in = 0, out = 0;
    Activation act = Activation::kIdentity;
    AlignedVector<float> a;                  // packed_a_size(out, in) floats, pack_a_matrix layout
    AlignedVector<float> bias;               // out floats
    AlignedVector<float> bt;                 // Wᵀ as B panels (packed_b_size(out, in)), hidden layers; empty: none
    Precision precision = Precision::kFp32;  // of the packed values (BF16: rounded while packing)
    // BF16 where AVX512-BF16 was the active path at pack(): W and Wᵀ packed for that unit
    // (kernels/bf16_gemm_hw.h) instead of `a` and `bt`, which stay empty
    bool hw = false;
    AlignedVector<std::uint32_t> a_hw, bt_hw;
  };
  const Layer& layer(int l) const { return layers_[static_cast<std::size_t>(l)]; }

  // whether infer() over N samples in one thread runs the hidden layers sample-major (see above)
  bool sample_major(int N) const;

 private:
  std::vector<Layer> layers_;
  int max_width_ = 0;
  Precision precision_ = Precision::kFp32;
  bool valid_ = false;
  bool transposable_ = false;  // every hidden layer has bt
};

struct PackedJob {
  const PackedTower* tower = nullptr;
  const float* X = nullptr;
  int ldx = 0;
  float* Y = nullptr;
  int ldy = 0;
};

// every job's Y = its tower(X) over the same N samples; results as each job's own infer()
void packed_infer_group(const PackedJob* jobs, int count, int N, int threads = 0);

}  // namespace ir2l::kernels
