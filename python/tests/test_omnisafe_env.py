"""ir2l.omnisafe_env against OmniSafe's CMDP interface. OmniSafe itself does not install next to
Gymnasium >= 1.1 (python/README.md), so a fake omnisafe.envs.core with the same CMDP base class
and env_register decorator stands in when OmniSafe is absent."""

from __future__ import annotations

import importlib
import sys
import types

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="PyTorch (Debian's python3-torch, in .venv)")


@pytest.fixture
def omnisafe_env(monkeypatch):
    registered = []
    try:
        importlib.import_module("omnisafe.envs.core")
    except ImportError:
        core = types.ModuleType("omnisafe.envs.core")

        class CMDP:  # the attributes and methods omnisafe.envs.core.CMDP declares
            _support_envs: list = []
            _num_envs = 1
            _time_limit = None
            need_time_limit_wrapper = False
            need_auto_reset_wrapper = False

            def __init__(self, env_id, **kwargs):
                assert env_id in self._support_envs

            @classmethod
            def support_envs(cls):
                return cls._support_envs

            @property
            def action_space(self):
                return self._action_space

            @property
            def observation_space(self):
                return self._observation_space

            @property
            def num_envs(self):
                return self._num_envs

        def env_register(cls):
            registered.append(cls)
            return cls

        core.CMDP, core.env_register = CMDP, env_register
        for name in ("omnisafe", "omnisafe.envs"):
            monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
        monkeypatch.setitem(sys.modules, "omnisafe.envs.core", core)
    monkeypatch.delitem(sys.modules, "ir2l.omnisafe_env", raising=False)
    mod = importlib.import_module("ir2l.omnisafe_env")
    if registered:
        assert registered == [mod.Ir2lCMDP]
    return mod


def test_cmdp_interface(omnisafe_env):
    import ir2l

    cls = omnisafe_env.Ir2lCMDP
    assert set(cls.support_envs()) == set(ir2l.ENV_IDS.values())
    assert cls.need_auto_reset_wrapper is False and cls.need_time_limit_wrapper is False
    env = cls("ir2l/Goal-v0", num_envs=3, device="cpu", seed=5, max_episode_steps=20)
    assert env.observation_space.shape == (92,) and env.action_space.shape == (2,)
    obs, info = env.reset(seed=5)
    assert isinstance(obs, torch.Tensor) and obs.shape == (3, 92) and obs.dtype == torch.float32
    ref = ir2l.VectorEnv("goal", num_envs=3, seed=5, max_episode_steps=20, autoreset_mode="same_step")
    ref_obs, _ = ref.reset()
    np.testing.assert_array_equal(obs.numpy(), ref_obs)
    ended = 0
    for t in range(45):
        a = env.sample_action()
        assert a.shape == (3, 2)
        obs, reward, cost, term, trunc, info = env.step(a)
        r_obs, r_rew, r_cost, r_term, r_trunc, r_info = ref.step_safe(a.numpy())
        np.testing.assert_array_equal(obs.numpy(), r_obs)
        np.testing.assert_array_equal(reward.numpy(), r_rew.astype(np.float32))
        np.testing.assert_array_equal(cost.numpy(), r_cost.astype(np.float32))
        assert term.dtype == torch.bool and trunc.dtype == torch.bool
        np.testing.assert_array_equal(trunc.numpy(), r_trunc)
        if trunc.any():
            ended += 1
            fo = info["final_observation"]
            assert fo.shape == (3, 92) and info["_final_observation"].all()
            np.testing.assert_array_equal(fo.numpy(), np.stack(r_info["final_obs"]))
        else:
            assert "final_observation" not in info
    assert ended == 2
    env.close()


def test_single_env_is_unbatched(omnisafe_env):
    env = omnisafe_env.Ir2lCMDP("ir2l/Push-v0", num_envs=1)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (92,)
    obs, reward, cost, term, trunc, _ = env.step(env.sample_action())
    assert obs.shape == (92,) and reward.shape == () and trunc.shape == ()
    with pytest.raises(ValueError, match="unknown env id"):
        omnisafe_env.Ir2lCMDP("ir2l/Walk-v0")
