// TrainConfig::implementation = "plain" (every kernel's plain twin and the plain env step) against
// the fast path: one PPO update on the same rollout, and the first steps of a rollout, within float
// tolerance; a whole plain training run is finite and learns the same way. This is the twin the
// end-to-end training figures of `ir2l bench` are held to.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rl/ppo_update.h"
#include "rl/rollout.h"
#include "rl/trainer.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

double max_rel_diff(const AlignedVector<float>& a, const AlignedVector<float>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(
        worst, std::fabs(static_cast<double>(a[i]) - b[i]) / std::max(1e-2, std::fabs(static_cast<double>(a[i]))));
  return worst;
}

TEST(PlainTwin, PpoUpdateOnTheSameRollout) {
  TrainConfig c = test::tiny_config();
  Agent agent = build_agent(c);
  RolloutBuffer buf;
  collect_rollout(c, resolve_task_params(c), agent, 0, buf, nullptr);
  RolloutBuffer buf_plain = buf;
  Agent fast = agent, plain = agent;
  AdamState adam_fast, adam_plain;
  adam_fast.reset(*fast.policy);
  adam_plain.reset(*plain.policy);
  const UpdateStats sf = PpoUpdater(false).update(c.ppo, *fast.policy, adam_fast, buf, 7);
  const UpdateStats sp = PpoUpdater(true).update(c.ppo, *plain.policy, adam_plain, buf_plain, 7);
  std::printf("fast vs plain: loss %.9g / %.9g, grad norm %.9g / %.9g\n", sf.loss_total, sp.loss_total, sf.grad_norm,
              sp.grad_norm);
  EXPECT_NEAR(sf.loss_total, sp.loss_total, 1e-5 * std::max(1.0, std::fabs(sf.loss_total)));
  EXPECT_NEAR(sf.grad_norm, sp.grad_norm, 1e-4 * std::max(1.0, sf.grad_norm));
  EXPECT_NEAR(sf.approx_kl, sp.approx_kl, 1e-6);
  // 4 Adam steps of lr 3e-4 move a weight by ~1e-3; the twins agree to float rounding of that
  const double actor = max_rel_diff(fast.policy->actor.params, plain.policy->actor.params);
  const double critic = max_rel_diff(fast.policy->critic.params, plain.policy->critic.params);
  std::printf("max relative parameter difference: actor %.3g, critic %.3g\n", actor, critic);
  EXPECT_LT(actor, 1e-4);
  EXPECT_LT(critic, 1e-4);
  EXPECT_GT(max_rel_diff(agent.policy->actor.params, fast.policy->actor.params), 1e-6);  // the update moved them
}

TEST(PlainTwin, RolloutFirstStepsAgree) {
  TrainConfig c = test::tiny_config();
  // one step (and the bootstrap observation after it): the unsaturated yaw servo (MODEL.md §3.3)
  // amplifies the env twins' 1e-6-level differences from step to step (2.4e-3 after three steps);
  // no observation normalization, whose early statistics (a few samples) would magnify them too
  c.steps_per_update = 1;
  c.normalize.obs = false;
  Agent agent = build_agent(c), agent_plain = agent;  // a rollout updates the agent's normalizers
  RolloutBuffer fast, plain;
  collect_rollout(c, resolve_task_params(c), agent, 0, fast, nullptr);
  TrainConfig cp = c;
  cp.implementation = "plain";
  collect_rollout(cp, resolve_task_params(cp), agent_plain, 0, plain, nullptr);
  // inputs: normalized observations (the env twins differ by <= 1e-5 in the lidar's atan2)
  double worst_in = 0, worst_act = 0, worst_logp = 0, worst_v = 0;
  // the accelerometer (features 0-2) is a finite difference of the servo-driven velocity over one
  // 2 ms substep: it magnifies the twins' velocity differences some 500 times (seen after one step:
  // 3.8e-5 relative; after two already 1.7e-3); it gets a relative bound, every other feature an
  // absolute one (seen 5e-6)
  double worst_acc = 0;
  for (std::size_t i = 0; i < fast.inputs.size(); ++i) {
    const double d = std::fabs(double(fast.inputs[i]) - plain.inputs[i]);
    if (i / fast.ld() < 3)
      worst_acc = std::max(worst_acc, d / std::max(1.0, std::fabs(double(fast.inputs[i]))));
    else
      worst_in = std::max(worst_in, d);
  }
  for (std::size_t i = 0; i < fast.actions.size(); ++i)
    worst_act = std::max(worst_act, std::fabs(double(fast.actions[i]) - plain.actions[i]));
  for (std::size_t i = 0; i < fast.logp.size(); ++i)
    worst_logp = std::max(worst_logp, std::fabs(double(fast.logp[i]) - plain.logp[i]));
  for (std::size_t i = 0; i < fast.values.size(); ++i)
    worst_v = std::max(worst_v, std::fabs(double(fast.values[i]) - plain.values[i]));
  std::printf(
      "fast vs plain rollout, 1 step x 4 worlds: inputs %.3g (accelerometer %.3g relative), actions %.3g, "
      "logp %.3g, values %.3g\n",
      worst_in, worst_acc, worst_act, worst_logp, worst_v);
  EXPECT_LT(worst_in, 1e-4);
  EXPECT_LT(worst_acc, 1e-3);
  EXPECT_LT(worst_act, 1e-4);
  EXPECT_LT(worst_logp, 1e-4);
  EXPECT_LT(worst_v, 1e-4);
}

TEST(PlainTwin, WholeRunIsFinite) {
  TrainConfig c = test::tiny_config();
  c.updates = 2;
  c.final_eval_episodes = 0;
  TrainConfig cp = c;
  cp.implementation = "plain";
  Agent fast = build_agent(c), plain = build_agent(cp);
  RunState sf, sp;
  sf.adam.reset(*fast.policy);
  sp.adam.reset(*plain.policy);
  const RunCounters a = train_in_memory(c, fast, sf, 2);
  const RunCounters b = train_in_memory(cp, plain, sp, 2);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.update, b.update);
  EXPECT_TRUE(plain.policy->all_finite());
  // the trajectories part after a few steps (above), so the parameters are not compared here
  EXPECT_GT(max_rel_diff(build_agent(cp).policy->actor.params, plain.policy->actor.params), 1e-6);
}

}  // namespace
}  // namespace ir2l::rl
