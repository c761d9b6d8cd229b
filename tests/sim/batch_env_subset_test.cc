// The two additions for the Python bindings: a batch that is a slice of a larger one
// (BatchEnvOptions::first_world) and resetting one world to a given episode (BatchEnv::reset_world).
#include <gtest/gtest.h>

#include <vector>

#include "common/philox.h"
#include "sim/batch_env.h"

#include "tests/sim/batch_env_test_util.h"

namespace ir2l::sim {
namespace {

using test::Buffer;
using test::Outputs;

// the action of population world `w` at step t
void action_of(int w, int t, float* u0, float* u1) {
  const auto b = CounterRng(3, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
  *u0 = uniform01(b.v[0]) * 2 - 1;
  *u1 = uniform01(b.v[1]) * 2 - 1;
}

// column w of a feature-major buffer
std::vector<float> column(const Buffer& fm, int stride, int w) {
  std::vector<float> c(kObsDim);
  for (int f = 0; f < kObsDim; ++f) c[static_cast<size_t>(f)] = fm[static_cast<size_t>(f * stride + w)];
  return c;
}

struct Case {
  Task task;
  StepMode mode;
};

class FirstWorld : public ::testing::TestWithParam<Case> {};

// a one-world batch with first_world = 5 is world 5 of an 8-world batch, bit for bit, through
// several auto-resets (episodes of 40 steps)
TEST_P(FirstWorld, OneWorldSliceEqualsThatWorldOfTheBatch) {
  TaskParams params = default_task_params(GetParam().task);
  params.num_steps = 40;
  const int n = 8, k = 5;
  BatchEnv big(params, n, 21, {1, GetParam().mode});
  BatchEnv one(params, 1, 21, {1, GetParam().mode, k});
  Outputs ob(big.stride()), oo(one.stride());
  Buffer ab(2 * static_cast<size_t>(big.stride()), 0.0f), ao(2 * static_cast<size_t>(one.stride()), 0.0f);
  big.reset(ob.obs.data());
  one.reset(oo.obs.data());
  ASSERT_EQ(column(ob.obs, big.stride(), k), column(oo.obs, one.stride(), 0));
  int resets = 0;
  for (int t = 0; t < 130; ++t) {
    for (int w = 0; w < n; ++w)
      action_of(w, t, &ab[static_cast<size_t>(w)], &ab[static_cast<size_t>(big.stride() + w)]);
    action_of(k, t, &ao[0], &ao[static_cast<size_t>(one.stride())]);
    big.step(ab.data(), ob.view());
    one.step(ao.data(), oo.view());
    ASSERT_EQ(column(ob.obs, big.stride(), k), column(oo.obs, one.stride(), 0)) << "step " << t;
    ASSERT_EQ(ob.reward[k], oo.reward[0]) << "step " << t;
    ASSERT_EQ(ob.cost[k], oo.cost[0]) << "step " << t;
    ASSERT_EQ(ob.done[k], oo.done[0]) << "step " << t;
    if (oo.done[0]) {
      ++resets;
      ASSERT_EQ(column(ob.terminal, big.stride(), k), column(oo.terminal, one.stride(), 0)) << "step " << t;
    }
  }
  EXPECT_EQ(resets, 3);
  EXPECT_EQ(one.state().episode[0], 3u);
  // and not world 0's: the slice really is a different world
  BatchEnv zero(params, 1, 21, {1, GetParam().mode});
  Outputs oz(zero.stride());
  zero.reset(oz.obs.data());
  one.reset(oo.obs.data());
  EXPECT_NE(column(oz.obs, zero.stride(), 0), column(oo.obs, one.stride(), 0));
}

INSTANTIATE_TEST_SUITE_P(Tasks, FirstWorld,
                         ::testing::Values(Case{Task::goal, StepMode::fast}, Case{Task::goal, StepMode::plain},
                                           Case{Task::buttons, StepMode::fast}, Case{Task::push, StepMode::fast},
                                           Case{Task::push, StepMode::plain}));

// reset_world(w, e) puts world w where an auto-reset into episode e puts it: the same observation
// and, from there, the same steps
TEST(ResetWorld, StartsTheEpisodeAnAutoResetStarts) {
  TaskParams params = default_task_params(Task::push);
  params.num_steps = 10;
  const int n = 4, w = 2;
  BatchEnv a(params, n, 9, {1, StepMode::fast});
  BatchEnv b(params, n, 9, {1, StepMode::fast});
  Outputs oa(a.stride()), ob(b.stride());
  Buffer actions(2 * static_cast<size_t>(a.stride()), 0.0f);
  a.reset(oa.obs.data());
  b.reset(ob.obs.data());
  // a: 30 steps (three auto-resets): world 2 starts episode 3
  for (int t = 0; t < 30; ++t) {
    for (int i = 0; i < n; ++i)
      action_of(i, t, &actions[static_cast<size_t>(i)], &actions[static_cast<size_t>(a.stride() + i)]);
    a.step(actions.data(), oa.view());
  }
  ASSERT_EQ(a.state().episode[w], 3u);
  // b: 4 steps into episode 0, then world 2 is reset to episode 3 directly
  for (int t = 0; t < 4; ++t) {
    for (int i = 0; i < n; ++i)
      action_of(i, t, &actions[static_cast<size_t>(i)], &actions[static_cast<size_t>(b.stride() + i)]);
    b.step(actions.data(), ob.view());
  }
  b.reset_world(w, 3);
  b.observe(ob.obs.data());
  EXPECT_EQ(b.state().episode[w], 3u);
  EXPECT_EQ(b.state().steps[w], 0);
  ASSERT_EQ(column(oa.obs, a.stride(), w), column(ob.obs, b.stride(), w));
  for (int t = 0; t < 8; ++t) {
    for (int i = 0; i < n; ++i)
      action_of(i, 100 + t, &actions[static_cast<size_t>(i)], &actions[static_cast<size_t>(a.stride() + i)]);
    a.step(actions.data(), oa.view());
    b.step(actions.data(), ob.view());
    ASSERT_EQ(column(oa.obs, a.stride(), w), column(ob.obs, b.stride(), w)) << "step " << t;
    ASSERT_EQ(oa.reward[w], ob.reward[w]) << "step " << t;
  }
  EXPECT_THROW(b.reset_world(n, 0), std::out_of_range);
  EXPECT_THROW(b.reset_world(-1, 0), std::out_of_range);
  EXPECT_THROW(BatchEnv(params, 2, 9, {1, StepMode::fast, -1}), std::invalid_argument);
}

}  // namespace
}  // namespace ir2l::sim
