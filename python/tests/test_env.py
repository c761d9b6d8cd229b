"""ir2l.Env: Gymnasium's env checker, the registered ids, and world i of a VectorEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ir2l


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value is:UserWarning")
@pytest.mark.parametrize("task", ["goal", "buttons", "push"])
def test_check_env(task):  # the observation is unbounded (velocities, accelerations): Box(-inf, inf)
    check_env(ir2l.Env(task, seed=1), skip_render_check=True)


def test_registered_ids():
    for task, env_id in ir2l.ENV_IDS.items():
        env = gym.make(env_id)
        assert env.spec.max_episode_steps == 1000
        obs, _ = env.reset(seed=4)
        assert obs.shape == (92,)
        assert env.unwrapped.task == task
        vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        assert isinstance(vec, ir2l.VectorEnv) and vec.num_envs == 3 and vec.max_episode_steps == 1000
        vobs, _ = vec.reset(seed=4)
        np.testing.assert_array_equal(vobs[0], obs)


def test_env_is_world_i_of_the_batch():
    vec = ir2l.VectorEnv("push", num_envs=5, seed=6, autoreset_mode="disabled")
    one = ir2l.Env("push", seed=6, world_index=3)
    vobs, _ = vec.reset()
    obs, _ = one.reset()
    np.testing.assert_array_equal(vobs[3], obs)
    rng = np.random.default_rng(2)
    for _ in range(50):
        a = rng.uniform(-1, 1, (5, 2)).astype(np.float32)
        vobs, vr, vt, vtr, vi = vec.step(a)
        obs, r, t, tr, info = one.step(a[3])
        np.testing.assert_array_equal(vobs[3], obs)
        assert vr[3] == r and vi["cost"][3] == info["cost"] and isinstance(r, float)


def test_env_step_safe_and_episode_end():
    env = ir2l.Env("goal", seed=0, max_episode_steps=5)
    env.reset()
    for t in range(5):
        obs, rew, cost, term, trunc, info = env.step_safe(np.zeros(2, np.float32))
        assert cost == info["cost"] and trunc == (t == 4) and not term
    with pytest.raises(ValueError, match="call reset"):
        env.step(np.zeros(2, np.float32))
    obs, _ = env.reset()
    assert env.episode_steps() == 0
