"""ir2l from Python: the batch simulator of the Safety-Gym Point tasks (Goal, Buttons, Push) as
Gymnasium environments, and exports of recorded rollouts (python/README.md).

    import ir2l
    envs = ir2l.VectorEnv("goal", num_envs=4096, seed=0)   # gymnasium.vector.VectorEnv
    env = ir2l.Env("goal", seed=0)                          # gymnasium.Env, world 0 of that batch
    gymnasium.make("ir2l/Goal-v0"), gymnasium.make_vec("ir2l/Goal-v0", 64, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

import gymnasium as _gym

from . import _core

__version__ = "0.1.0"

TASKS = ("goal", "buttons", "push")
ENV_IDS = {"goal": "ir2l/Goal-v0", "buttons": "ir2l/Buttons-v0", "push": "ir2l/Push-v0"}

try:  # the Gymnasium classes need Gymnasium >= 1.1 (ir2l.omnisafe_env does not)
    from gymnasium.vector import AutoresetMode as _AutoresetMode  # noqa: F401

    _GYMNASIUM_1 = True
except ImportError:
    _GYMNASIUM_1 = False

if _GYMNASIUM_1:
    from .env import Env
    from .safe import SafeStepWrapper
    from .vector import OBS_DIM, VectorEnv, action_space, observation_space
else:
    OBS_DIM = _core.OBS_DIM


def observation_layout() -> list[tuple[str, int, int]]:
    """The observation's fields as (name, offset, size) (docs/MODEL.md §2)."""
    return [tuple(f) for f in _core.observation_layout()]


def _register() -> None:
    for task, env_id in ENV_IDS.items():
        if env_id in _gym.registry:
            continue
        _gym.register(
            id=env_id,
            entry_point="ir2l.env:Env",
            vector_entry_point="ir2l.vector:VectorEnv",
            max_episode_steps=1000,
            kwargs={"task": task},
        )


if _GYMNASIUM_1:
    _register()

__all__ = ["Env", "VectorEnv", "SafeStepWrapper", "OBS_DIM", "TASKS", "ENV_IDS", "observation_space",
           "action_space", "observation_layout"]
