#include "kernels/workloads.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "common/aligned.h"
#include "common/philox.h"
#include "kernels/check.h"
#include "kernels/dense.h"
#include "kernels/gaussian_head.h"
#include "kernels/mlp.h"
#include "kernels/optim.h"
#include "kernels/ppo_loss.h"
#include "kernels/tower.h"

namespace ir2l::kernels {
namespace {

void fill_uniform(float* p, std::size_t n, std::uint64_t seed, std::uint32_t id, float lo, float hi) {
  CounterRng rng(seed, id, 0, kStreamActions);
  for (std::size_t i = 0; i < n; ++i) p[i] = rng.uniform(lo, hi);
}

double max_diff(const float* a, const float* b, std::size_t n) {
  double m = 0;
  for (std::size_t i = 0; i < n; ++i) m = std::max(m, static_cast<double>(std::fabs(a[i] - b[i])));
  return m;
}

Mlp tower(int in, int out, Activation head, int extra, std::uint64_t seed, std::uint32_t id, Precision precision) {
  Mlp m({in, 512, 512, 512, out}, Activation::kTanh, head, extra);
  m.init(seed, id);
  m.precision = precision;
  return m;
}

}  // namespace

Timing time_median(const std::function<void()>& fn, int repeats, int warmup) {
  require_positive(repeats, "time_median", "repeats");
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return Timing{t[t.size() / 2], t.front(), repeats};
}

// ---- (a) dense ----------------------------------------------------------------------------------
struct DenseWorkload::State {
  DenseShape s;
  Precision precision = Precision::kFp32;
  AlignedVector<float> W, b, X, Yf, Yp;
};

DenseWorkload::DenseWorkload(int in, int out, int batch, std::uint64_t seed, Precision precision) : s_(new State) {
  require_positive(in, "DenseWorkload", "in");
  require_positive(out, "DenseWorkload", "out");
  require_positive(batch, "DenseWorkload", "batch");
  s_->s = DenseShape{in, out, batch};
  s_->precision = precision;
  const float bound = 1.0f / std::sqrt(static_cast<float>(in));
  s_->W.resize(static_cast<std::size_t>(in) * out);
  s_->b.resize(static_cast<std::size_t>(out));
  s_->X.resize(static_cast<std::size_t>(in) * batch);
  s_->Yf.resize(static_cast<std::size_t>(out) * batch);
  s_->Yp.resize(static_cast<std::size_t>(out) * batch);
  fill_uniform(s_->W.data(), s_->W.size(), seed, 1, -bound, bound);
  fill_uniform(s_->b.data(), s_->b.size(), seed, 2, -bound, bound);
  fill_uniform(s_->X.data(), s_->X.size(), seed, 3, -1.0f, 1.0f);
}
DenseWorkload::~DenseWorkload() = default;
void DenseWorkload::run_fast() {
  dense_forward(s_->W.data(), s_->b.data(), s_->s, s_->X.data(), s_->s.batch, s_->Yf.data(), s_->s.batch,
                Activation::kTanh, s_->precision);
}
void DenseWorkload::run_plain() {
  dense_forward_plain(s_->W.data(), s_->b.data(), s_->s, s_->X.data(), s_->s.batch, s_->Yp.data(), s_->s.batch,
                      Activation::kTanh, s_->precision);
}
double DenseWorkload::flops() const { return 2.0 * s_->s.in * s_->s.out * s_->s.batch; }
int DenseWorkload::batch() const { return s_->s.batch; }
double DenseWorkload::max_abs_diff() {
  run_fast();
  run_plain();
  return max_diff(s_->Yf.data(), s_->Yp.data(), s_->Yf.size());
}

// ---- (b) inference --------------------------------------------------------------------------------
struct InferenceWorkload::State {
  int N = 0;
  std::vector<Mlp> nets;
  AlignedVector<float> obs, inst_obs;  // [92][N], [94][N]
  AlignedVector<float> out_f[4], out_p[4];
  const float* input(int i) const { return i < 2 ? obs.data() : inst_obs.data(); }
};

InferenceWorkload::InferenceWorkload(int batch, std::uint64_t seed, Precision p) : s_(new State) {
  require_positive(batch, "InferenceWorkload", "batch");
  s_->N = batch;
  s_->nets.push_back(tower(92, 2, Activation::kTanh, 2, seed, 1, p));      // policy actor
  s_->nets.push_back(tower(92, 1, Activation::kIdentity, 0, seed, 2, p));  // policy critic
  s_->nets.push_back(tower(94, 3, Activation::kTanh, 3, seed, 3, p));      // instinct actor
  s_->nets.push_back(tower(94, 1, Activation::kIdentity, 0, seed, 4, p));  // instinct critic
  s_->obs.resize(92 * static_cast<std::size_t>(batch));
  s_->inst_obs.resize(94 * static_cast<std::size_t>(batch));
  fill_uniform(s_->obs.data(), s_->obs.size(), seed, 10, -1.0f, 1.0f);
  fill_uniform(s_->inst_obs.data(), s_->inst_obs.size(), seed, 11, -1.0f, 1.0f);
  for (int i = 0; i < 4; ++i) {
    s_->out_f[i].resize(static_cast<std::size_t>(s_->nets[static_cast<std::size_t>(i)].output_dim()) * batch);
    s_->out_p[i].resize(s_->out_f[i].size());
  }
}
InferenceWorkload::~InferenceWorkload() = default;
void InferenceWorkload::run_fast() {
  for (int i = 0; i < 4; ++i)
    tower_infer(s_->nets[static_cast<std::size_t>(i)], s_->input(i), s_->N, s_->N, s_->out_f[i].data(), s_->N);
}
void InferenceWorkload::run_plain() {
  for (int i = 0; i < 4; ++i)
    tower_infer_plain(s_->nets[static_cast<std::size_t>(i)], s_->input(i), s_->N, s_->N, s_->out_p[i].data(), s_->N);
}
double InferenceWorkload::flops() const {
  double f = 0;
  for (const Mlp& m : s_->nets) f += m.flops_per_sample();
  return f * s_->N;
}
int InferenceWorkload::batch() const { return s_->N; }
double InferenceWorkload::max_abs_diff() {
  run_fast();
  run_plain();
  double m = 0;
  for (int i = 0; i < 4; ++i) m = std::max(m, max_diff(s_->out_f[i].data(), s_->out_p[i].data(), s_->out_f[i].size()));
  return m;
}

// ---- (c) PPO update -------------------------------------------------------------------------------
namespace {
struct Learner {
  Mlp actor, critic;
  Adam opt_a, opt_c;
  TowerActivations acts_a, acts_c;
  AlignedVector<float> logp, dlogp, dv, dmean;
  double last_loss = 0;
  Learner(std::uint64_t seed, int N, Precision p)
      : actor(tower(94, 3, Activation::kTanh, 3, seed, 3, p)),
        critic(tower(94, 1, Activation::kIdentity, 0, seed, 4, p)),
        opt_a(actor.num_params()),
        opt_c(critic.num_params()),
        logp(static_cast<std::size_t>(N)),
        dlogp(static_cast<std::size_t>(N)),
        dv(static_cast<std::size_t>(N)),
        dmean(3 * static_cast<std::size_t>(N)) {
    for (int j = 0; j < 3; ++j) actor.extra()[j] = std::log(0.7f);
  }
};
}  // namespace

struct PpoUpdateWorkload::State {
  int N = 0;
  AlignedVector<float> X, actions, logp_old, value_old, ret, adv;
  std::unique_ptr<Learner> fast, plain;
};

PpoUpdateWorkload::PpoUpdateWorkload(int batch, std::uint64_t seed, Precision precision) : s_(new State) {
  require_positive(batch, "PpoUpdateWorkload", "batch");
  const int N = batch;
  s_->N = N;
  s_->fast = std::make_unique<Learner>(seed, N, precision);
  s_->plain = std::make_unique<Learner>(seed, N, precision);
  const std::size_t n = static_cast<std::size_t>(N);
  s_->X.resize(94 * n);
  fill_uniform(s_->X.data(), s_->X.size(), seed, 20, -1.0f, 1.0f);
  // a rollout from the initial networks: sampled actions, their log-probs and values
  Learner& L = *s_->fast;
  AlignedVector<float> mean(3 * n);
  s_->value_old.resize(n);
  tower_infer(L.actor, s_->X.data(), N, N, mean.data(), N);
  tower_infer(L.critic, s_->X.data(), N, N, s_->value_old.data(), N);
  s_->actions.resize(3 * n);
  gaussian_sample(mean.data(), N, L.actor.extra(), 3, N, NoiseKey{seed, 0, kStreamInstinct, 0}, s_->actions.data(), N);
  s_->logp_old.resize(n);
  gaussian_log_prob(mean.data(), N, L.actor.extra(), s_->actions.data(), N, 3, N, s_->logp_old.data());
  s_->ret.resize(n);
  fill_uniform(s_->ret.data(), n, seed, 21, -1.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) s_->ret[i] += s_->value_old[i];
  s_->adv.resize(n);
  compute_advantages(s_->ret.data(), s_->value_old.data(), n, s_->adv.data());
  normalize_advantages(s_->adv.data(), n);
}
PpoUpdateWorkload::~PpoUpdateWorkload() = default;

namespace {
template <bool kPlain>
double ppo_step(Learner& L, int N, const float* X, const float* actions, const float* logp_old, const float* value_old,
                const float* ret, const float* adv) {
  const PpoConfig cfg;
  const int nl_a = L.actor.num_layers(), nl_c = L.critic.num_layers();
  if constexpr (kPlain) {
    tower_forward_train_plain(L.actor, X, N, N, L.acts_a);
    tower_forward_train_plain(L.critic, X, N, N, L.acts_c);
  } else {
    tower_forward_train(L.actor, X, N, N, L.acts_a);
    tower_forward_train(L.critic, X, N, N, L.acts_c);
  }
  const float* mean = L.acts_a.out(nl_a - 1);
  const int ldm = L.acts_a.ld();
  const float* value = L.acts_c.out(nl_c - 1);
  const float* logstd = L.actor.extra();
  PpoInputs in;
  in.B = N;
  in.logp_new = L.logp.data();
  in.logp_old = logp_old;
  in.adv = adv;
  in.value = value;
  in.value_old = value_old;
  in.ret = ret;
  in.entropy = gaussian_entropy(logstd, 3);
  PpoLoss loss;
  if constexpr (kPlain) {
    gaussian_log_prob_plain(mean, ldm, logstd, actions, N, 3, N, L.logp.data());
    loss = ppo_loss_plain(cfg, in, L.dlogp.data(), L.dv.data());
    gaussian_log_prob_backward_plain(mean, ldm, logstd, actions, N, 3, N, L.dlogp.data(), L.dmean.data(), N,
                                     L.actor.dextra());
  } else {
    gaussian_log_prob(mean, ldm, logstd, actions, N, 3, N, L.logp.data());
    loss = ppo_loss(cfg, in, L.dlogp.data(), L.dv.data());
    gaussian_log_prob_backward(mean, ldm, logstd, actions, N, 3, N, L.dlogp.data(), L.dmean.data(), N,
                               L.actor.dextra());
  }
  ppo_add_entropy_grad(cfg, L.actor.dextra(), 3);
  const Buffer bufs[2] = {{L.actor.grads.data(), L.actor.grads.size()}, {L.critic.grads.data(), L.critic.grads.size()}};
  if constexpr (kPlain) {
    tower_backward_plain(L.actor, X, N, N, L.acts_a, L.dmean.data(), N);
    tower_backward_plain(L.critic, X, N, N, L.acts_c, L.dv.data(), N);
    clip_grad_norm_plain(bufs, 0.5f);
    L.opt_a.step_plain(L.actor.params.data(), L.actor.grads.data(), L.actor.num_params());
    L.opt_c.step_plain(L.critic.params.data(), L.critic.grads.data(), L.critic.num_params());
  } else {
    tower_backward(L.actor, X, N, N, L.acts_a, L.dmean.data(), N);
    tower_backward(L.critic, X, N, N, L.acts_c, L.dv.data(), N);
    clip_grad_norm(bufs, 0.5f);
    L.opt_a.step(L.actor.params.data(), L.actor.grads.data(), L.actor.num_params());
    L.opt_c.step(L.critic.params.data(), L.critic.grads.data(), L.critic.num_params());
  }
  return loss.total;
}
}  // namespace

void PpoUpdateWorkload::run_fast() {
  s_->fast->last_loss = ppo_step<false>(*s_->fast, s_->N, s_->X.data(), s_->actions.data(), s_->logp_old.data(),
                                        s_->value_old.data(), s_->ret.data(), s_->adv.data());
}
void PpoUpdateWorkload::run_plain() {
  s_->plain->last_loss = ppo_step<true>(*s_->plain, s_->N, s_->X.data(), s_->actions.data(), s_->logp_old.data(),
                                        s_->value_old.data(), s_->ret.data(), s_->adv.data());
}
double PpoUpdateWorkload::flops() const {
  const Learner& L = *s_->fast;
  // forward + dW for every layer + dX for every layer but the first
  const double fwd = L.actor.flops_per_sample() + L.critic.flops_per_sample();
  const double first = 2.0 * 94 * 512 * 2;
  return (3.0 * fwd - first) * s_->N;
}
int PpoUpdateWorkload::batch() const { return s_->N; }
double PpoUpdateWorkload::last_loss_fast() const { return s_->fast->last_loss; }
double PpoUpdateWorkload::last_loss_plain() const { return s_->plain->last_loss; }

}  // namespace ir2l::kernels
