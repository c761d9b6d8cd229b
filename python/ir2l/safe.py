"""Safety-Gymnasium's six-tuple step for any Gymnasium env or vector env whose info carries "cost"."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class SafeStepWrapper:
    """Wraps an env (or vector env) that reports its cost in ``info["cost"]`` so that ``step``
    returns ``(obs, reward, cost, terminated, truncated, info)``, as Safety-Gymnasium's envs do.
    For ir2l's own envs prefer their ``step_safe``: in same_step autoreset mode it also holds the
    cost of the transitions that ended an episode (Gymnasium moves their info to
    ``info["final_info"]``, which this wrapper reads back)."""

    def __init__(self, env: gym.Env | gym.vector.VectorEnv):
        self.env = env

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, **kwargs):
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if isinstance(self.env, gym.vector.VectorEnv):
            n = self.env.num_envs
            cost = np.zeros(n, dtype=np.float64)
            if "cost" in info:
                cost = np.where(info.get("_cost", np.ones(n, bool)), info["cost"], 0.0)
            fin = info.get("final_info")
            if isinstance(fin, dict) and "cost" in fin:
                cost = np.where(fin.get("_cost", np.zeros(n, bool)), fin["cost"], cost)
        else:
            cost = float(info.get("cost", 0.0))
        return obs, reward, cost, terminated, truncated, info

    def close(self):
        self.env.close()
