"""ir2l.Env: one world of the batch simulator as a ``gymnasium.Env``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import _core
from .vector import _seed, action_space, as_actions, observation_space


class Env(gym.Env):
    """One world of Task Goal, Buttons or Push.

    ``Env(seed=s, world_index=i)`` is world ``i`` of ``ir2l.VectorEnv(seed=s)`` and of
    ``ir2l rollout --seed s``: the same actions give bit-identical results. ``reset()`` without a
    seed starts the world's next episode (as the simulator's auto-reset does), ``reset(seed=s)``
    its episode 0 of seed ``s``. The hazard cost is ``info["cost"]``; ``step_safe`` returns
    Safety-Gymnasium's six-tuple. Reaching ``max_episode_steps`` (the task's 1000 by default) is
    ``truncated``; a failed goal re-spawn is ``terminated``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        task: str = "goal",
        seed: int = 0,
        world_index: int = 0,
        max_episode_steps: int | None = None,
        preset: str | None = None,
        mode: str = "fast",
        render_mode: str | None = None,
    ):
        if render_mode is not None:
            raise ValueError(f"ir2l.Env does not render (render_mode={render_mode!r})")
        if not isinstance(task, str):
            raise TypeError(f"task must be a str, got {type(task).__name__}")
        if isinstance(world_index, bool) or not isinstance(world_index, (int, np.integer)) or world_index < 0:
            raise ValueError(f"world_index must be an int >= 0, got {world_index!r}")
        self._core = _core.Core(task, 1, _seed(seed, "Env"), max_episode_steps, None if preset is None else str(preset),
                                1, int(world_index), "disabled", mode)
        self.task = task
        self.world_index = int(world_index)
        self.max_episode_steps = self._core.num_steps
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.render_mode = None
        self._ended = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            seed = _seed(seed, "reset")
        super().reset(seed=seed)
        obs = self._core.reset(seed, None)
        self._ended = False
        return obs[0], {}

    def step(self, action):
        obs, reward, cost, terminated, truncated, info = self.step_safe(action)
        return obs, reward, terminated, truncated, info

    def step_safe(self, action):
        """``(obs, reward, cost, terminated, truncated, info)``, Safety-Gymnasium's order."""
        if self._ended:
            raise ValueError("the episode ended (terminated or truncated): call reset() first")
        a = np.asarray(action)
        if a.dtype.kind == "f" and a.shape == (2,):
            a = a.reshape(1, 2)
        elif a.dtype.kind == "f":
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        obs, reward, cost, terminated, truncated, _, _ = self._core.step(as_actions(a, 1))
        term, trunc = bool(terminated[0]), bool(truncated[0])
        self._ended = term or trunc
        c = float(cost[0])
        return obs[0], float(reward[0]), c, term, trunc, {"cost": c}

    def close(self):
        self._core.close()
        super().close()

    def episode_steps(self) -> int:
        """Env steps taken in the current episode."""
        return int(self._core.episode_steps()[0])

    def __repr__(self) -> str:
        return f"ir2l.Env(task={self.task!r}, world_index={self.world_index})"
