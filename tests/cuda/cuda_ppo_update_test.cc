// One PPO-style update on the GPU against the CPU plain twins: an instinct-shaped actor (94 → 64 →
// 64 → 3, Tanh, log-std extras) and critic (94 → 64 → 64 → 1), forward, Gaussian log-prob, PPO loss,
// backward, gradient clipping and Adam, three gradient steps; parameters compared after each.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "gpu_test_util.h"
#include "kernels/cuda/device_buffer.h"
#include "kernels/cuda/kernels.h"
#include "kernels/cuda/tower.h"
#include "kernels/gaussian_head.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
#include "kernels/tower.h"

namespace ir2l::kernels::cuda {
namespace {

using cuda_test::max_rel_err;
using cuda_test::random_vec;

constexpr int kIn = 94, kA = 3, kN = 1024;

struct Batch {
  std::vector<float> obs, actions, logp_old, value_old, ret, adv;
};

Batch make_batch() {
  Batch b;
  b.obs = random_vec(static_cast<size_t>(kIn) * kN, 61);
  b.actions = random_vec(static_cast<size_t>(kA) * kN, 62, -1.5f, 1.5f);
  b.logp_old = random_vec(kN, 63, -3.5f, -2.0f);
  b.value_old = random_vec(kN, 64, -0.3f, 0.3f);
  b.ret = random_vec(kN, 65, -1.0f, 1.0f);
  b.adv.resize(kN);
  compute_advantages(b.ret.data(), b.value_old.data(), kN, b.adv.data());
  normalize_advantages_plain(b.adv.data(), kN);
  return b;
}

// the CPU update of one gradient step (plain twins); returns the total loss
double cpu_step(Mlp& actor, Mlp& critic, Adam& opt_a, Adam& opt_c, const Batch& b) {
  const PpoConfig c;
  TowerActivations aa, ac;
  tower_forward_train_plain(actor, b.obs.data(), kN, kN, aa);
  tower_forward_train_plain(critic, b.obs.data(), kN, kN, ac);
  const float* mean = aa.out(actor.num_layers() - 1);
  const float* value = ac.out(critic.num_layers() - 1);
  std::vector<float> logp(kN), dlogp(kN), dvalue(kN), dmean(static_cast<size_t>(kA) * aa.ld());
  gaussian_log_prob_plain(mean, aa.ld(), actor.extra(), b.actions.data(), kN, kA, kN, logp.data());
  const PpoInputs in{kN,    logp.data(),        b.logp_old.data(), b.adv.data(),
                     value, b.value_old.data(), b.ret.data(),      kernels::gaussian_entropy(actor.extra(), kA)};
  const PpoLoss L = ppo_loss_plain(c, in, dlogp.data(), dvalue.data());
  actor.zero_grads();
  critic.zero_grads();
  gaussian_log_prob_backward_plain(mean, aa.ld(), actor.extra(), b.actions.data(), kN, kA, kN, dlogp.data(),
                                   dmean.data(), aa.ld(), actor.dextra());
  kernels::ppo_add_entropy_grad(c, actor.dextra(), kA);
  tower_backward_plain(actor, b.obs.data(), kN, kN, aa, dmean.data(), aa.ld());
  tower_backward_plain(critic, b.obs.data(), kN, kN, ac, dvalue.data(), kN);
  const Buffer ga{actor.grads.data(), actor.grads.size()}, gc{critic.grads.data(), critic.grads.size()};
  const Buffer both[2] = {ga, gc};
  clip_grad_norm_plain(std::span<const Buffer>(both, 2), 0.5f);
  opt_a.step_plain(actor.params.data(), actor.grads.data(), actor.num_params());
  opt_c.step_plain(critic.params.data(), critic.grads.data(), critic.num_params());
  return L.total;
}

TEST(CudaPpoUpdate, ThreeGradientStepsMatchTheCpuTwins) {
  IR2L_REQUIRE_GPU();
  Mlp actor({kIn, 64, 64, kA}, Activation::kTanh, Activation::kTanh, kA);
  Mlp critic({kIn, 64, 64, 1}, Activation::kTanh, Activation::kIdentity);
  actor.init(9, 1);
  critic.init(9, 2);
  for (int j = 0; j < kA; ++j) actor.extra()[j] = std::log(0.7f);
  const Batch b = make_batch();

  Blas blas;
  CudaMlp g_actor(actor), g_critic(critic);
  DeviceBuffer<float> obs, actions, logp_old, value_old, ret, adv, logp, dlogp, dvalue, dmean, entropy;
  obs.upload(b.obs);
  actions.upload(b.actions);
  logp_old.upload(b.logp_old);
  value_old.upload(b.value_old);
  ret.upload(b.ret);
  adv.upload(b.adv);
  logp.resize(kN);
  dlogp.resize(kN);
  dvalue.resize(kN);
  entropy.resize(1);
  DeviceBuffer<float> ma(g_actor.num_params()), va(g_actor.num_params()), mc(g_critic.num_params()),
      vc(g_critic.num_params());
  CudaActivations aa, ac;
  Adam opt_a(actor.num_params()), opt_c(critic.num_params());
  const PpoConfig c;

  for (int step = 1; step <= 3; ++step) {
    const double cpu_loss = cpu_step(actor, critic, opt_a, opt_c, b);

    tower_forward_train(blas, g_actor, obs.data(), kN, kN, aa);
    tower_forward_train(blas, g_critic, obs.data(), kN, kN, ac);
    const float* mean = aa.out(g_actor.num_layers() - 1);
    const float* value = ac.out(g_critic.num_layers() - 1);
    dmean.resize(static_cast<size_t>(kA) * aa.ld());
    gaussian_log_prob(blas, mean, aa.ld(), g_actor.extra(), actions.data(), kN, kA, kN, logp.data());
    blas.synchronize();
    std::vector<float> all(g_actor.num_params());  // the log-std values, for the entropy
    cuda_check(cudaMemcpy(all.data(), g_actor.params(), all.size() * sizeof(float), cudaMemcpyDeviceToHost), "copy");
    const float H = kernels::gaussian_entropy(all.data() + actor.extra_offset(), kA);
    const PpoInputs in{kN, logp.data(), logp_old.data(), adv.data(), value, value_old.data(), ret.data(), H};
    const PpoLoss L = ppo_loss(blas, c, in, dlogp.data(), dvalue.data());
    g_actor.zero_grads();
    g_critic.zero_grads();
    gaussian_log_prob_backward(blas, mean, aa.ld(), g_actor.extra(), actions.data(), kN, kA, kN, dlogp.data(),
                               dmean.data(), aa.ld(), g_actor.dextra());
    ppo_add_entropy_grad(blas, c, g_actor.dextra(), kA);
    tower_backward(blas, g_actor, obs.data(), kN, kN, aa, dmean.data(), aa.ld());
    tower_backward(blas, g_critic, obs.data(), kN, kN, ac, dvalue.data(), kN);
    const Buffer both[2] = {{g_actor.grads(), g_actor.num_params()}, {g_critic.grads(), g_critic.num_params()}};
    clip_grad_norm(blas, std::span<const Buffer>(both, 2), 0.5f);
    adam_step(blas, AdamConfig{}, step, g_actor.params(), g_actor.grads(), ma.data(), va.data(), g_actor.num_params());
    adam_step(blas, AdamConfig{}, step, g_critic.params(), g_critic.grads(), mc.data(), vc.data(),
              g_critic.num_params());
    blas.synchronize();

    EXPECT_NEAR(L.total, cpu_loss, 1e-4 * (1 + std::fabs(cpu_loss))) << "step " << step;
    Mlp ha = actor, hc = critic;
    g_actor.download(ha);
    g_critic.download(hc);
    // Adam moves a parameter by ~lr = 1e-3 per step; eps = 1e-5 keeps near-zero gradients (whose
    // sign may differ between the twins) from moving it by more than ~lr·|g|/eps
    EXPECT_LT(max_rel_err(ha.params, actor.params, actor.num_params()), 1e-4) << "actor, step " << step;
    EXPECT_LT(max_rel_err(hc.params, critic.params, critic.num_params()), 1e-4) << "critic, step " << step;
  }
}

}  // namespace
}  // namespace ir2l::kernels::cuda
