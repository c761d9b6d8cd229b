// ir2l_gpu_bench: the CUDA backend's throughput, printed as one JSON object (docs/CUDA.md).
//   env:        Task Goal, --worlds worlds (default 1M), random actions (16 precomputed sets on the
//               device, cycled), every observation written; world-steps/s (CPU fast step beside it)
//   inference:  the four IR²L towers (policy actor / critic on 92 inputs, instinct actor / critic on
//               94, each 3×512 Tanh) over one batch; samples/s through all four, FP32 and TF32
//   ppo:        one gradient step of the instinct actor + critic (forward, Gaussian log-prob, PPO
//               loss, backward, global grad-norm clip, Adam) on a 4096 minibatch: sample-epochs/s
//   paper:      MODEL.md §7's update: 216,000 samples, 4 epochs of 1 minibatch (4 gradient steps)
// Usage: ir2l_gpu_bench [--worlds N] [--steps S] [--quick]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "common/philox.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/tower.h"
#include "kernels/mlp.h"
#include "kernels/tower.h"
#include "sim/batch_env.h"
#include "sim/cuda/cuda_batch_env.h"

namespace {

using namespace ir2l;
using kernels::Activation;
using kernels::Mlp;
using kernels::cuda::Blas;
using kernels::cuda::CudaActivations;
using kernels::cuda::CudaMlp;
using kernels::cuda::DeviceBuffer;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::vector<float> uniform_vec(size_t n, uint32_t id, float lo, float hi) {
  CounterRng rng(77, id, 0, kStreamActions);
  std::vector<float> v(n);
  for (auto& x : v) x = rng.uniform(lo, hi);
  return v;
}

Mlp tower(int in, int out, Activation head, int extra = 0) {
  Mlp m({in, 512, 512, 512, out}, Activation::kTanh, head, extra);
  m.init(1, static_cast<uint32_t>(in * 10 + out));
  return m;
}

struct EnvFigures {
  double gpu_steps_per_s = 0, cpu_steps_per_s = 0;
  int cpu_worlds = 0;
};

EnvFigures bench_env(int worlds, int steps) {
  EnvFigures f;
  const sim::TaskParams params = sim::default_task_params(sim::Task::goal);
  sim::cuda::CudaBatchEnv env(params, worlds, 2024);
  const int stride = env.stride();
  const auto n = static_cast<size_t>(stride);
  constexpr int kSets = 16;
  DeviceBuffer<float> actions;
  actions.upload(uniform_vec(kSets * 2 * n, 1, -1.0f, 1.0f));
  DeviceBuffer<float> obs(static_cast<size_t>(sim::kObsDim) * n), reward(n), cost(n);
  DeviceBuffer<uint8_t> done(n);
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr};
  env.reset(obs.data());
  for (int t = 0; t < 3; ++t) env.step(actions.data() + static_cast<size_t>(t % kSets) * 2 * n, out);  // warm-up
  env.synchronize();
  const auto t0 = Clock::now();
  for (int t = 0; t < steps; ++t) env.step(actions.data() + static_cast<size_t>(t % kSets) * 2 * n, out);
  env.synchronize();
  f.gpu_steps_per_s = static_cast<double>(worlds) * steps / seconds_since(t0);
  // the CPU fast step (all cores) on a smaller batch, as the CPU twin's figure
  f.cpu_worlds = 16384;
  sim::BatchEnv cpu(params, f.cpu_worlds, 2024);
  const auto cn = static_cast<size_t>(cpu.stride());
  std::vector<float> cobs(static_cast<size_t>(sim::kObsDim) * cn), cr(cn), cc(cn);
  std::vector<uint8_t> cd(cn);
  const std::vector<float> ca = uniform_vec(2 * cn, 2, -1.0f, 1.0f);
  cpu.reset(cobs.data());
  const sim::StepOutput co{cobs.data(), cr.data(), cc.data(), cd.data(), nullptr, nullptr};
  cpu.step(ca.data(), co);
  const auto t1 = Clock::now();
  const int cpu_steps = 10;
  for (int t = 0; t < cpu_steps; ++t) cpu.step(ca.data(), co);
  f.cpu_steps_per_s = static_cast<double>(f.cpu_worlds) * cpu_steps / seconds_since(t1);
  return f;
}

// samples/s through the four towers at batch N
double bench_inference(bool tf32, int N, int reps) {
  Blas blas(tf32);
  const Mlp towers_h[4] = {tower(92, 2, Activation::kTanh, 2), tower(92, 1, Activation::kIdentity),
                           tower(94, 3, Activation::kTanh, 3), tower(94, 1, Activation::kIdentity)};
  std::vector<CudaMlp> towers;
  towers.reserve(4);
  for (const Mlp& m : towers_h) towers.emplace_back(m);
  DeviceBuffer<float> x;
  x.upload(uniform_vec(static_cast<size_t>(94) * static_cast<size_t>(N), 3, -1.0f, 1.0f));
  CudaActivations acts[4];
  auto pass = [&] {
    for (int k = 0; k < 4; ++k)
      kernels::cuda::tower_forward_train(blas, towers[static_cast<size_t>(k)], x.data(), N, N, acts[k]);
  };
  pass();
  blas.synchronize();
  const auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) pass();
  blas.synchronize();
  return static_cast<double>(N) * reps / seconds_since(t0);
}

// one PPO gradient step of the instinct actor + critic over a batch of N samples on the GPU
struct PpoBench {
  explicit PpoBench(int N)
      : n(N),
        actor_h(tower(94, 3, Activation::kTanh, 3)),
        critic_h(tower(94, 1, Activation::kIdentity)),
        actor(actor_h),
        critic(critic_h) {
    const auto sn = static_cast<size_t>(N);
    obs.upload(uniform_vec(94 * sn, 4, -1.0f, 1.0f));
    act.upload(uniform_vec(3 * sn, 5, -1.0f, 1.0f));
    logp_old.upload(uniform_vec(sn, 6, -3.0f, -2.0f));
    value_old.upload(uniform_vec(sn, 7, -0.5f, 0.5f));
    ret.upload(uniform_vec(sn, 8, -1.0f, 1.0f));
    adv.upload(uniform_vec(sn, 9, -1.5f, 1.5f));
    logp.resize(sn);
    dlogp.resize(sn);
    dvalue.resize(sn);
    ma.resize(actor.num_params());
    va.resize(actor.num_params());
    mc.resize(critic.num_params());
    vc.resize(critic.num_params());
  }
  void step(Blas& blas, long t) {
    const kernels::PpoConfig c;
    kernels::cuda::tower_forward_train(blas, actor, obs.data(), n, n, aa);
    kernels::cuda::tower_forward_train(blas, critic, obs.data(), n, n, ac);
    const float* mean = aa.out(actor.num_layers() - 1);
    const float* value = ac.out(critic.num_layers() - 1);
    dmean.resize(3 * static_cast<size_t>(aa.ld()));
    kernels::cuda::gaussian_log_prob(blas, mean, aa.ld(), actor.extra(), act.data(), n, 3, n, logp.data());
    const kernels::PpoInputs in{n, logp.data(), logp_old.data(), adv.data(), value, value_old.data(), ret.data(), 2.0f};
    kernels::cuda::ppo_loss(blas, c, in, dlogp.data(), dvalue.data());
    kernels::cuda::gaussian_log_prob_backward(blas, mean, aa.ld(), actor.extra(), act.data(), n, 3, n, dlogp.data(),
                                              dmean.data(), aa.ld(), actor.dextra());
    kernels::cuda::ppo_add_entropy_grad(blas, c, actor.dextra(), 3);
    kernels::cuda::tower_backward(blas, actor, obs.data(), n, n, aa, dmean.data(), aa.ld());
    kernels::cuda::tower_backward(blas, critic, obs.data(), n, n, ac, dvalue.data(), n);
    const kernels::Buffer both[2] = {{actor.grads(), actor.num_params()}, {critic.grads(), critic.num_params()}};
    kernels::cuda::clip_grad_norm(blas, std::span<const kernels::Buffer>(both, 2), 0.5f);
    kernels::cuda::adam_step(blas, kernels::AdamConfig{}, t, actor.params(), actor.grads(), ma.data(), va.data(),
                             actor.num_params());
    kernels::cuda::adam_step(blas, kernels::AdamConfig{}, t, critic.params(), critic.grads(), mc.data(), vc.data(),
                             critic.num_params());
  }
  int n;
  Mlp actor_h, critic_h;
  CudaMlp actor, critic;
  CudaActivations aa, ac;
  DeviceBuffer<float> obs, act, logp_old, value_old, ret, adv, logp, dlogp, dvalue, dmean, ma, va, mc, vc;
};

// seconds per gradient step
double bench_ppo(bool tf32, int N, int reps) {
  Blas blas(tf32);
  PpoBench b(N);
  b.step(blas, 1);
  blas.synchronize();
  const auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) b.step(blas, 2 + r);
  blas.synchronize();
  return seconds_since(t0) / reps;
}

// the CPU fast kernels' forward + backward of the same two towers (no loss, no Adam): seconds
double bench_ppo_cpu(int N) {
  Mlp actor = tower(94, 3, Activation::kTanh, 3), critic = tower(94, 1, Activation::kIdentity);
  const std::vector<float> x = uniform_vec(94 * static_cast<size_t>(N), 10, -1.0f, 1.0f);
  const std::vector<float> d = uniform_vec(3 * static_cast<size_t>(N), 11, -0.01f, 0.01f);
  kernels::TowerActivations aa, ac;
  auto once = [&] {
    kernels::tower_forward_train(actor, x.data(), N, N, aa);
    kernels::tower_forward_train(critic, x.data(), N, N, ac);
    kernels::tower_backward(actor, x.data(), N, N, aa, d.data(), N);
    kernels::tower_backward(critic, x.data(), N, N, ac, d.data(), N);
  };
  once();
  const auto t0 = Clock::now();
  once();
  return seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  int worlds = 1 << 20, steps = 50;
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--worlds" || a == "--steps") && i + 1 < argc) {
      const int v = std::atoi(argv[++i]);
      if (v <= 0) {
        std::fprintf(stderr, "ir2l_gpu_bench: %s must be a positive integer (got '%s')\n", a.c_str(), argv[i]);
        return 2;
      }
      (a == "--worlds" ? worlds : steps) = v;
    } else if (a == "--quick") {
      quick = true;
    } else {
      std::fprintf(stderr, "ir2l_gpu_bench: unknown argument '%s' (usage: [--worlds N] [--steps S] [--quick])\n",
                   a.c_str());
      return 2;
    }
  }
  std::string why;
  if (!kernels::cuda::cuda_device_available(&why)) {
    std::fprintf(stderr, "ir2l_gpu_bench: no CUDA device (%s)\n", why.c_str());
    return 1;
  }
  try {
    cudaDeviceProp prop{};
    kernels::cuda::cuda_check(cudaGetDeviceProperties(&prop, 0), "cudaGetDeviceProperties");
    if (quick) {
      worlds = worlds < 65536 ? worlds : 65536;
      steps = steps < 10 ? steps : 10;
    }
    const EnvFigures env = bench_env(worlds, steps);
    const int inf_n = 65536, inf_small = 4096;
    const double inf32 = bench_inference(false, inf_n, quick ? 3 : 20);
    const double inf_tf32 = bench_inference(true, inf_n, quick ? 3 : 20);
    const double inf32_small = bench_inference(false, inf_small, quick ? 3 : 50);
    const double ppo32 = bench_ppo(false, 4096, quick ? 3 : 20);
    const double ppo_tf32 = bench_ppo(true, 4096, quick ? 3 : 20);
    const double ppo_cpu = bench_ppo_cpu(4096);
    const int paper_n = 216000, paper_epochs = 4;
    double paper32 = 0, paper_tf32 = 0;
    for (bool tf32 : {false, true}) {
      Blas blas(tf32);
      PpoBench b(paper_n);
      b.step(blas, 1);  // warm-up (allocations)
      blas.synchronize();
      const auto t0 = Clock::now();
      for (int e = 0; e < paper_epochs; ++e) b.step(blas, 2 + e);
      blas.synchronize();
      (tf32 ? paper_tf32 : paper32) = seconds_since(t0);
    }
    std::printf("{\n");
    std::printf("  \"device\": \"%s\", \"sm_count\": %d,\n", prop.name, prop.multiProcessorCount);
    std::printf(
        "  \"env\": {\"task\": \"goal\", \"worlds\": %d, \"steps\": %d, \"gpu_world_steps_per_s\": %.4g, "
        "\"cpu_fast_worlds\": %d, \"cpu_fast_world_steps_per_s\": %.4g},\n",
        worlds, steps, env.gpu_steps_per_s, env.cpu_worlds, env.cpu_steps_per_s);
    std::printf(
        "  \"inference\": {\"towers\": \"policy actor+critic (92), instinct actor+critic (94), 3x512 tanh\", "
        "\"batch\": %d, \"fp32_samples_per_s\": %.4g, \"tf32_samples_per_s\": %.4g, "
        "\"batch_small\": %d, \"fp32_small_samples_per_s\": %.4g},\n",
        inf_n, inf32, inf_tf32, inf_small, inf32_small);
    std::printf(
        "  \"ppo\": {\"towers\": \"instinct actor+critic\", \"minibatch\": 4096, "
        "\"fp32_sample_epochs_per_s\": %.4g, \"tf32_sample_epochs_per_s\": %.4g, "
        "\"cpu_fast_fwd_bwd_sample_epochs_per_s\": %.4g},\n",
        4096 / ppo32, 4096 / ppo_tf32, 4096 / ppo_cpu);
    std::printf(
        "  \"paper_update\": {\"samples\": %d, \"epochs\": %d, \"minibatches\": 1, \"fp32_s\": %.4g, "
        "\"tf32_s\": %.4g}\n",
        paper_n, paper_epochs, paper32, paper_tf32);
    std::printf("}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ir2l_gpu_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
