// The three reference workloads, fast and plain, callable from benchmarks and from `ir2l bench`:
//  (a) DenseWorkload: one dense layer 512→512 with fused Tanh over a batch of 4096;
//  (b) InferenceWorkload: the four IR²L towers (3×512 Tanh trunks): policy actor 92→2, policy critic
//      92→1, instinct actor 94→3, instinct critic 94→1, over a batch of 4096 (tower_infer);
//  (c) PpoUpdateWorkload: one PPO gradient step of the instinct actor (+ log-std) and critic on a
//      minibatch of 4096: training forward, Gaussian log-prob, PPO loss, backward, global-norm clip,
//      Adam. One run = `batch` sample-epochs.
// Inputs are synthetic and fixed by the seed. Threads: whatever OpenMP is set to (callers set 2).
// `precision`: the towers' GEMM arithmetic (kernels/bf16.h); the plain twins follow it too.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "kernels/bf16.h"

namespace ir2l::kernels {

struct Timing {
  double median_s = 0, min_s = 0;
  int repeats = 0;
};
// median wall time of `repeats` calls after `warmup` calls
Timing time_median(const std::function<void()>& fn, int repeats, int warmup = 1);

class DenseWorkload {
 public:
  explicit DenseWorkload(int in = 512, int out = 512, int batch = 4096, std::uint64_t seed = 1,
                         Precision precision = Precision::kFp32);
  ~DenseWorkload();
  void run_fast();
  void run_plain();
  double flops() const;  // per run
  int batch() const;
  double max_abs_diff();  // runs both, max |fast − plain|

 private:
  struct State;
  std::unique_ptr<State> s_;
};

class InferenceWorkload {
 public:
  explicit InferenceWorkload(int batch = 4096, std::uint64_t seed = 1, Precision precision = Precision::kFp32);
  ~InferenceWorkload();
  void run_fast();
  void run_plain();
  double flops() const;
  int batch() const;
  double max_abs_diff();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

class PpoUpdateWorkload {
 public:
  explicit PpoUpdateWorkload(int batch = 4096, std::uint64_t seed = 1, Precision precision = Precision::kFp32);
  ~PpoUpdateWorkload();
  void run_fast();       // one gradient step on the fast networks
  void run_plain();      // one gradient step on the plain twin's own copy of the networks
  double flops() const;  // forward + backward GEMM flops per run (3x forward, minus the input dX)
  int batch() const;
  double last_loss_fast() const;
  double last_loss_plain() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace ir2l::kernels
