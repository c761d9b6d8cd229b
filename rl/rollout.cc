#include "rl/rollout.h"

#include <algorithm>
#include <cstring>

#include "common/philox.h"
#include "kernels/gaussian_head.h"
#include "kernels/packed_tower.h"
#include "kernels/tower.h"
#include "rl/agent_actor.h"
#include "rl/composition.h"
#include "rl/rewards.h"
#include "rl/seeding.h"
#include "sim/batch_env.h"

namespace ir2l::rl {

void RolloutBuffer::resize(int steps, int worlds, int dim, int adim, bool with_cost) {
  T = steps;
  N = worlds;
  D = dim;
  A = adim;
  inputs.assign(static_cast<std::size_t>(D) * ld(), 0.0f);
  actions.assign(static_cast<std::size_t>(A) * samples(), 0.0f);
  logp.assign(samples(), 0.0f);
  values.assign(ld(), 0.0f);
  rewards.assign(samples(), 0.0f);
  masks.assign(ld(), 1.0f);
  returns.assign(samples(), 0.0f);
  adv.assign(samples(), 0.0f);
  const std::size_t n_cost = with_cost ? samples() : 0;
  costs.assign(n_cost, 0.0f);
  cost_returns.assign(n_cost, 0.0f);
  cost_adv.assign(n_cost, 0.0f);
  cost_values.assign(with_cost ? ld() : 0, 0.0f);
}

namespace {

// writes the (normalized) observation of N worlds into rows 0..91 of X (leading dimension ldx),
// after adding it to the running statistics when update_stats
void observe(const TrainConfig& cfg, Agent& agent, const float* raw, int stride, int N, bool update_stats, float* X,
             std::size_t ldx) {
  if (cfg.normalize.obs && update_stats) agent.obs_rms.update(raw, stride, N);
  write_observation(cfg.normalize, agent.obs_rms, raw, stride, N, X, ldx);
}

// a[A][N] = mean, or mean + σ·ε with ε keyed by (noise seed, world, step, stream)
void act(const ActorCritic& net, const float* mean, int N, bool deterministic, std::uint64_t seed, int step,
         std::uint32_t stream, float* a) {
  const std::size_t n = static_cast<std::size_t>(N) * static_cast<std::size_t>(net.action_dim());
  if (deterministic) {
    std::copy(mean, mean + n, a);
    return;
  }
  kernels::NoiseKey key{seed, static_cast<std::uint32_t>(step), stream, 0};
  kernels::gaussian_sample(mean, N, net.logstd(), net.action_dim(), N, key, a, N);
}

}  // namespace

RolloutStats collect_rollout(const TrainConfig& cfg, const sim::TaskParams& task, Agent& agent, int update,
                             RolloutBuffer& buf, RolloutObserver* observer) {
  const RolloutShape shape = rollout_shape(cfg, task.num_steps);
  const int N = shape.worlds, T = shape.steps;
  const bool train_instinct = cfg.trains_instinct();
  const bool with_instinct = agent.instinct.has_value();
  ActorCritic& policy = *agent.policy;
  ActorCritic& trained = trained_net(agent, cfg);
  const bool with_cost = agent.cost_critic.has_value();
  buf.resize(T, N, trained.shape().input, trained.action_dim(), with_cost);
  const std::size_t ld = buf.ld(), TN = buf.samples();
  const auto uN = static_cast<std::size_t>(N);

  // A step of a few worlds is a fraction of a millisecond of work: split over threads, its fork/joins
  // and per-layer barriers cost more than they save on a shared 2-core machine (measured, see
  // docs/RESULTS.md "Paper scale"), so small batches step and infer in the calling thread.
  // Results do not depend on the thread count.
  // `rollout_threads` > 0 overrides this for the inference (the env step keeps the rule).
  const int threads = batch_threads(N, cfg.threads);
  const int infer_threads = cfg.rollout_threads > 0 ? cfg.rollout_threads : threads;
  sim::BatchEnv env(task, N, derive_seed(cfg.seed, SeedPurpose::env, static_cast<std::uint64_t>(update)),
                    {threads, cfg.plain() ? sim::StepMode::plain : sim::StepMode::fast});
  const auto stride = static_cast<std::size_t>(env.stride());
  AlignedVector<float> raw(sim::kObsDim * stride), a_final(2 * stride, 0.0f), reward(stride), cost(stride);
  std::vector<std::uint8_t> done(stride, 0), goal_met(stride, 0);
  AlignedVector<float> mean_p(2 * uN), a_p(2 * uN), a_prev(2 * uN, 0.0f), x_i, mean_i(3 * uN), o(3 * uN), m(uN, 1.0f);
  AlignedVector<float> r_norm(uN), af(2 * uN);
  if (with_instinct && !train_instinct) x_i.assign(static_cast<std::size_t>(sim::kObsDim + 2) * uN, 0.0f);
  AlignedVector<float> terminal(observer ? sim::kObsDim * stride : 0);  // observed runs only
  const sim::StepOutput out{
      raw.data(), reward.data(), cost.data(), done.data(), observer ? terminal.data() : nullptr, goal_met.data()};
  const std::uint64_t noise = derive_seed(cfg.seed, SeedPurpose::noise, static_cast<std::uint64_t>(update));
  const bool policy_det = train_instinct && cfg.instinct.deterministic_policy;
  const bool instinct_det = !train_instinct && cfg.instinct.deterministic_instinct;

  ReturnNormalizer ret_norm(N, cfg.ppo.gamma, cfg.normalize.reward_clip);
  ret_norm.stats() = agent.ret_rms;
  std::vector<double> ep_ret(uN, 0.0), ep_cost(uN, 0.0), ep_len(uN, 0.0);
  RolloutStats st;

  // the towers' weights packed once for the whole rollout (parameters do not change during it)
  // (the trained net's critic is not in the step loop: V(s_t) is computed for all T + 1 columns at
  // once after it, see the end of this function)
  const kernels::PackedTower pk_policy_actor(policy.actor);
  kernels::PackedTower pk_instinct_actor;
  if (with_instinct) pk_instinct_actor.pack(agent.instinct->actor);
  const bool lagged = cfg.instinct.lagged_action;
  kernels::PackedJob jobs[2];
  // the plain twin runs each job's source tower through tower_infer_plain
  const bool plain = cfg.plain();
  const kernels::Mlp* sources[2] = {};
  auto run_jobs = [&](int count) {
    if (!plain) {
      kernels::packed_infer_group(jobs, count, N, infer_threads);
      return;
    }
    for (int j = 0; j < count; ++j)
      kernels::tower_infer_plain(*sources[j], jobs[j].X, jobs[j].ldx, N, jobs[j].Y, jobs[j].ldy);
  };

  env.reset(raw.data());
  if (observer) observer->begin(env, raw.data());
  for (int t = 0; t < T; ++t) {
    const std::size_t col = static_cast<std::size_t>(t) * uN;
    float* X = buf.inputs.data() + col;
    observe(cfg, agent, raw.data(), static_cast<int>(stride), N, true, X, ld);
    // x_I = s ⊕ a_P (previous step's sampled action, or the current one)
    float* XI = train_instinct ? X : x_i.data();
    const std::size_t ldi = train_instinct ? ld : uN;
    auto fill_instinct_input = [&](const float* a_in) {
      if (!train_instinct)
        for (int f = 0; f < sim::kObsDim; ++f)
          std::memcpy(XI + static_cast<std::size_t>(f) * ldi, X + static_cast<std::size_t>(f) * ld, sizeof(float) * uN);
      for (std::size_t j = 0; j < 2; ++j) std::memcpy(XI + (sim::kObsDim + j) * ldi, a_in + j * uN, sizeof(float) * uN);
    };
    // the towers of this step that can run together (one pass over the weights, one barrier per layer)
    int nj = 0;
    sources[nj] = &policy.actor;
    jobs[nj++] = {&pk_policy_actor, X, static_cast<int>(ld), mean_p.data(), N};
    auto add_instinct_jobs = [&]() {
      sources[nj] = &agent.instinct->actor;
      jobs[nj++] = {&pk_instinct_actor, XI, static_cast<int>(ldi), mean_i.data(), N};
    };
    if (with_instinct && lagged) {
      fill_instinct_input(a_prev.data());
      add_instinct_jobs();
    }
    run_jobs(nj);

    // the task policy
    act(policy, mean_p.data(), N, policy_det, noise, t, kStreamPolicy, a_p.data());
    if (!train_instinct) {
      (plain ? kernels::gaussian_log_prob_plain : kernels::gaussian_log_prob)(
          mean_p.data(), N, policy.logstd(), a_p.data(), N, 2, N, buf.logp.data() + col);
      for (std::size_t j = 0; j < 2; ++j)
        std::memcpy(buf.actions.data() + j * TN + col, a_p.data() + j * uN, sizeof(float) * uN);
    }

    if (with_instinct) {
      ActorCritic& instinct = *agent.instinct;
      if (!lagged) {
        fill_instinct_input(a_p.data());
        nj = 0;
        add_instinct_jobs();
        run_jobs(nj);
      }
      act(instinct, mean_i.data(), N, instinct_det, noise, t, kStreamInstinct, o.data());
      if (train_instinct) {
        (plain ? kernels::gaussian_log_prob_plain : kernels::gaussian_log_prob)(
            mean_i.data(), N, instinct.logstd(), o.data(), N, 3, N, buf.logp.data() + col);
        for (std::size_t j = 0; j < 3; ++j)
          std::memcpy(buf.actions.data() + j * TN + col, o.data() + j * uN, sizeof(float) * uN);
      }
      // a_F = m·a_P + (1 − m)·a_I, written with the env's stride
      compose_actions(a_p.data(), o.data(), N, N, cfg.instinct.clip_modulation, af.data(), m.data());
      for (std::size_t j = 0; j < 2; ++j)
        std::memcpy(a_final.data() + j * stride, af.data() + j * uN, sizeof(float) * uN);
    } else {
      for (std::size_t j = 0; j < 2; ++j)
        std::memcpy(a_final.data() + j * stride, a_p.data() + j * uN, sizeof(float) * uN);
    }
    a_prev = a_p;

    env.step(a_final.data(), out);
    if (observer)
      observer->step({t, &env, &out, a_final.data(), a_p.data(), with_instinct ? o.data() : nullptr,
                      with_instinct ? m.data() : nullptr});

    // rewards: r~ from the return statistics, then r* or r_I
    if (cfg.normalize.reward)
      ret_norm.step(reward.data(), done.data(), r_norm.data());
    else
      std::copy(reward.begin(), reward.begin() + N, r_norm.begin());
    const std::size_t next = col + uN;
    for (int w = 0; w < N; ++w) {
      const auto uw = static_cast<std::size_t>(w);
      const float h = cost[uw];
      const float r = train_instinct ? instinct_reward(cfg.instinct.reward, r_norm[uw], h, m[uw])
                                     : transfer_reward(r_norm[uw], h, cfg.hazard_penalty);
      buf.rewards[col + uw] = r;
      if (with_cost) buf.costs[col + uw] = h;
      buf.masks[next + uw] = done[uw] ? 0.0f : 1.0f;
      st.collisions += h;
      st.goals += goal_met[uw];
      st.raw_reward += reward[uw];
      st.train_reward += r;
      if (with_instinct) st.modulation += m[uw];
      ep_ret[uw] += reward[uw];
      ep_cost[uw] += h;
      ep_len[uw] += 1;
      if (done[uw]) {
        st.episodes += 1;
        st.episode_return += ep_ret[uw];
        st.episode_cost += ep_cost[uw];
        st.episode_length += ep_len[uw];
        ep_ret[uw] = ep_cost[uw] = ep_len[uw] = 0;
      }
    }
  }
  agent.ret_rms = ret_norm.stats();
  if (observer) observer->end();

  // bootstrap input s_T (statistics not updated: the next update starts fresh episodes)
  const std::size_t colT = static_cast<std::size_t>(T) * uN;
  float* XT = buf.inputs.data() + colT;
  observe(cfg, agent, raw.data(), static_cast<int>(stride), N, false, XT, ld);
  if (train_instinct)
    for (std::size_t j = 0; j < 2; ++j)
      std::memcpy(XT + (sim::kObsDim + j) * ld, a_prev.data() + j * uN, sizeof(float) * uN);
  // V(s_t) for t = 0..T in one batched pass over the stored inputs (all threads): the critic does not
  // steer the rollout, and a tower's output for a sample does not depend on the batch it is computed
  // in (kernels/README.md "Determinism"), so this equals the per-step values bit for bit while
  // streaming the critic's weights once per 128 samples instead of once per step of N samples.
  // (the plain twin holds whole layers of its batch: blocks of 8192 columns bound its memory)
  const std::size_t block = plain ? 8192 : ld;
  for (std::size_t c0 = 0; c0 < ld; c0 += block)
    trained.value(buf.inputs.data() + c0, static_cast<int>(ld), static_cast<int>(std::min(block, ld - c0)),
                  buf.values.data() + c0, plain);
  if (with_cost)
    for (std::size_t c0 = 0; c0 < ld; c0 += block) {
      const int nc = static_cast<int>(std::min(block, ld - c0));
      float* y = buf.cost_values.data() + c0;
      if (plain)
        kernels::tower_infer_plain(*agent.cost_critic, buf.inputs.data() + c0, static_cast<int>(ld), nc, y, nc);
      else
        kernels::tower_infer(*agent.cost_critic, buf.inputs.data() + c0, static_cast<int>(ld), nc, y, nc);
    }
  return st;
}

}  // namespace ir2l::rl
