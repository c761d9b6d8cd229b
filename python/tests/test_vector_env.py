"""ir2l.VectorEnv: the Gymnasium vector contract, bit-identity with `ir2l rollout`, thread-count
independence, and a differential test against gymnasium's SyncVectorEnv of ir2l.Env."""

from __future__ import annotations

import gymnasium as gym
import h5py
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import ir2l

TASKS = ["goal", "buttons", "push"]
MODES = ["next_step", "same_step", "disabled"]


def test_contract():
    env = ir2l.VectorEnv("goal", num_envs=5, seed=3)
    assert isinstance(env, gym.vector.VectorEnv)
    assert env.num_envs == 5
    assert env.single_observation_space == gym.spaces.Box(-np.inf, np.inf, (92,), np.float32)
    assert env.single_action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    assert env.observation_space.shape == (5, 92) and env.action_space.shape == (5, 2)
    assert env.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert ir2l.VectorEnv("goal", 2, autoreset_mode="same_step").metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert ir2l.VectorEnv("goal", 2, autoreset_mode=AutoresetMode.DISABLED).autoreset_mode is AutoresetMode.DISABLED
    obs, info = env.reset()
    assert obs.shape == (5, 92) and obs.dtype == np.float32 and obs.flags["C_CONTIGUOUS"]
    assert env.observation_space.contains(obs)
    obs2, rew, term, trunc, info = env.step(env.action_space.sample())
    assert obs2.shape == (5, 92) and obs2.dtype == np.float32 and obs2.flags["C_CONTIGUOUS"]
    assert rew.shape == (5,) and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert info["cost"].shape == (5,) and info["_cost"].all()
    assert set(np.unique(info["cost"])) <= {0.0, 1.0}
    env.close()


def test_returned_arrays_are_never_overwritten():
    env = ir2l.VectorEnv("push", num_envs=3, seed=1)
    obs0, _ = env.reset()
    keep = obs0.copy()
    a = np.full((3, 2), 0.7, np.float32)
    obs1, r1, *_ = env.step(a)
    k1 = obs1.copy()
    for _ in range(5):
        env.step(a)
    np.testing.assert_array_equal(obs0, keep)
    np.testing.assert_array_equal(obs1, k1)
    assert not np.array_equal(obs0, obs1)


def test_feature_major_view_is_zero_copy_and_read_only():
    env = ir2l.VectorEnv("goal", num_envs=20, seed=2)
    obs, _ = env.reset()
    view = env.obs_feature_major()
    assert view.shape == (92, 20) and not view.flags["WRITEABLE"]
    np.testing.assert_array_equal(view.T, obs)
    obs, *_ = env.step(np.zeros((20, 2), np.float32))
    np.testing.assert_array_equal(view.T, obs)  # the same memory, now the new step's
    with pytest.raises(ValueError):
        view[0, 0] = 1.0


def test_step_safe_six_tuple_and_wrapper():
    env = ir2l.VectorEnv("goal", num_envs=4, seed=9)
    env.reset()
    a = np.zeros((4, 2), np.float32)
    out = env.step_safe(a)
    assert len(out) == 6
    obs, rew, cost, term, trunc, info = out
    np.testing.assert_array_equal(cost, info["cost"])
    wrapped = ir2l.SafeStepWrapper(ir2l.VectorEnv("goal", num_envs=4, seed=9))
    wrapped.reset()
    o2, r2, c2, t2, tr2, _ = wrapped.step(a)
    np.testing.assert_array_equal(o2, obs)
    np.testing.assert_array_equal(c2, cost)


def _actions(rng, n):
    return rng.uniform(-1.2, 1.2, (n, 2)).astype(np.float32)


@pytest.mark.parametrize("task", TASKS)
def test_results_do_not_depend_on_threads(task):
    envs = [ir2l.VectorEnv(task, num_envs=70, seed=4, num_threads=t, max_episode_steps=40, autoreset_mode="same_step")
            for t in (1, 2)]
    o = [e.reset()[0] for e in envs]
    np.testing.assert_array_equal(o[0], o[1])
    rng = np.random.default_rng(0)
    for _ in range(90):
        a = _actions(rng, 70)
        r = [e.step_safe(a) for e in envs]
        for x, y in zip(r[0][:5], r[1][:5]):
            np.testing.assert_array_equal(x, y)


def test_bit_identical_to_ir2l_rollout(goal_rollout):
    with h5py.File(goal_rollout, "r") as f:
        cfg = f.attrs["num_worlds"]
        n = int(cfg)
        obs_rec = f["observations"][:]
        next_rec = f["next_observations"][:]
        act = f["actions"][:]
        rew = f["rewards"][:]
        cost = f["costs"][:]
        term = f["terminals"][:]
        tout = f["timeouts"][:]
    steps = len(rew) // n
    env = ir2l.VectorEnv("goal", num_envs=n, seed=5, autoreset_mode="same_step")
    obs, _ = env.reset()
    ended = 0
    for t in range(steps):
        rows = slice(t * n, (t + 1) * n)
        np.testing.assert_array_equal(obs, obs_rec[rows], err_msg=f"observations, step {t}")
        obs, r, c, te, tr, info = env.step_safe(act[rows])
        nxt = obs.copy()
        if "final_obs" in info:
            for i in np.flatnonzero(info["_final_obs"]):
                nxt[i] = info["final_obs"][i]
        np.testing.assert_array_equal(nxt, next_rec[rows], err_msg=f"next_observations, step {t}")
        np.testing.assert_array_equal(r.astype(np.float32), rew[rows], err_msg=f"rewards, step {t}")
        np.testing.assert_array_equal(c.astype(np.float32), cost[rows], err_msg=f"costs, step {t}")
        np.testing.assert_array_equal(te | tr, term[rows], err_msg=f"terminals, step {t}")
        np.testing.assert_array_equal(tr, tout[rows], err_msg=f"timeouts, step {t}")
        ended += int(tr.sum())
    assert ended == n  # every world reached the time limit once: truncated, not terminated


def test_time_limit_is_truncation():
    env = ir2l.VectorEnv("goal", num_envs=3, seed=0, max_episode_steps=25)
    assert env.max_episode_steps == 25
    env.reset()
    a = np.zeros((3, 2), np.float32)
    for t in range(25):
        _, _, term, trunc, _ = env.step(a)
        assert not term.any()
        assert trunc.all() == (t == 24)
    np.testing.assert_array_equal(env.episode_steps(), [0, 0, 0])
    np.testing.assert_array_equal(env.episode_index(), [1, 1, 1])
    # next_step: the following step only resets, with reward 0 and no cost entry
    _, rew, term, trunc, info = env.step(a)
    assert not (term | trunc).any() and (rew == 0).all() and not info["_cost"].any()
    assert ir2l.VectorEnv("goal", 2).max_episode_steps == 1000


def test_reset_semantics():
    env = ir2l.VectorEnv("buttons", num_envs=4, seed=8)
    first, _ = env.reset()
    again, _ = env.reset(seed=8)
    np.testing.assert_array_equal(first, again)
    nxt, _ = env.reset()  # the next episode of every world: a new layout
    assert not np.array_equal(first, nxt)
    np.testing.assert_array_equal(env.episode_index(), [1, 1, 1, 1])
    other, _ = env.reset(seed=9)
    assert env.seed == 9 and not np.array_equal(first, other)
    np.testing.assert_array_equal(env.reset(seed=[8] * 4)[0], first)
    # a partial reset keeps the other worlds' observations
    env.step(np.ones((4, 2), np.float32))
    last, *_ = env.step(np.ones((4, 2), np.float32))
    mask = np.array([True, False, False, True])
    part, _ = env.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(part[~mask], last[~mask])
    np.testing.assert_array_equal(env.episode_index(), [1, 0, 0, 1])
    np.testing.assert_array_equal(env.episode_steps(), [0, 2, 2, 0])


# ---- the differential test against SyncVectorEnv of ir2l.Env -------------------------------------

def _assert_info_equal(a: dict, b: dict, where: str):
    """Gymnasium's vector info: key k with mask _k; a missing key is an all-false mask."""
    keys = {k for k in list(a) + list(b) if not k.startswith("_")}
    for k in keys:
        ma = a.get("_" + k, np.zeros(0, bool))
        mb = b.get("_" + k, np.zeros(0, bool))
        ma = ma if ma.size else np.zeros(len(mb) if mb.size else 0, bool)
        mb = mb if mb.size else np.zeros(len(ma), bool)
        np.testing.assert_array_equal(ma, mb, err_msg=f"{where}: mask _{k}")
        if not ma.any():
            continue
        va, vb = a[k], b[k]
        if isinstance(va, dict):
            _assert_info_equal(va, vb, f"{where}.{k}")
        elif va.dtype == object:
            for i in np.flatnonzero(ma):
                np.testing.assert_array_equal(va[i], vb[i], err_msg=f"{where}: {k}[{i}]")
        else:
            assert va.dtype == vb.dtype, f"{where}: {k} dtype {va.dtype} != {vb.dtype}"
            np.testing.assert_array_equal(va[ma], vb[ma], err_msg=f"{where}: {k}")


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("task", TASKS)
def test_differential_against_sync_vector_env(task, mode):
    n, seed, limit = 4, 17, 30
    ours = ir2l.VectorEnv(task, num_envs=n, seed=seed, max_episode_steps=limit, autoreset_mode=mode)
    ref = SyncVectorEnv([lambda i=i: ir2l.Env(task, seed=seed, world_index=i, max_episode_steps=limit)
                         for i in range(n)], autoreset_mode=AutoresetMode(ours.autoreset_mode))
    o1, i1 = ours.reset(seed=seed)
    o2, i2 = ref.reset(seed=[seed] * n)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(110):
        if t in (17, 61):  # a partial reset desynchronises the worlds' episodes
            mask = np.array([True, False, True, False])
            o1, i1 = ours.reset(options={"reset_mask": mask})
            o2, i2 = ref.reset(options={"reset_mask": mask.copy()})
            np.testing.assert_array_equal(o1, o2, err_msg=f"reset_mask at {t}")
        a = _actions(rng, n)
        r1 = ours.step(a)
        r2 = ref.step(a)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated"), r1[:4], r2[:4]):
            np.testing.assert_array_equal(x, y, err_msg=f"{task}/{mode} step {t}: {name}")
        assert r1[1].dtype == r2[1].dtype
        _assert_info_equal(r1[4], r2[4], f"{task}/{mode} step {t}")
        done = r1[2] | r1[3]
        ends += int(done.sum())
        if mode == "disabled" and done.any():
            o1, _ = ours.reset(options={"reset_mask": done})
            o2, _ = ref.reset(options={"reset_mask": done.copy()})
            np.testing.assert_array_equal(o1, o2, err_msg=f"{task}/{mode} reset after step {t}")
    assert ends >= 2 * n


def test_disabled_mode_refuses_a_step_before_the_reset():
    env = ir2l.VectorEnv("goal", num_envs=2, seed=0, max_episode_steps=3, autoreset_mode="disabled")
    env.reset()
    a = np.zeros((2, 2), np.float32)
    for _ in range(3):
        *_, trunc, _ = env.step(a)
    assert trunc.all()
    with pytest.raises(ValueError, match="world 0: its episode ended"):
        env.step(a)
    env.reset(options={"reset_mask": trunc})
    env.step(a)


def test_wrappers_stack():
    from gymnasium.wrappers.vector import ClipAction, NormalizeObservation, RecordEpisodeStatistics

    base = ir2l.VectorEnv("goal", num_envs=4, seed=2, max_episode_steps=50)
    env = RecordEpisodeStatistics(ClipAction(NormalizeObservation(base)))
    obs, _ = env.reset(seed=2)
    assert obs.shape == (4, 92)
    returns = np.zeros(4)
    seen = 0
    for t in range(120):
        obs, rew, term, trunc, info = env.step(np.full((4, 2), 3.0))  # clipped to 1 by ClipAction
        returns += rew
        if "episode" in info:
            m = info["_episode"]
            np.testing.assert_allclose(info["episode"]["r"][m], returns[m], rtol=1e-6)
            np.testing.assert_array_equal(info["episode"]["l"][m], 50)
            seen += int(m.sum())
        returns[term | trunc] = 0
    assert seen == 8
    assert np.isfinite(obs).all()
