"""ir2l.VectorEnv: N worlds of the batch simulator as a ``gymnasium.vector.VectorEnv``."""

from __future__ import annotations

import secrets
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from . import _core

OBS_DIM = _core.OBS_DIM

_MODES = {
    "next_step": AutoresetMode.NEXT_STEP,
    "same_step": AutoresetMode.SAME_STEP,
    "disabled": AutoresetMode.DISABLED,
}


def observation_space() -> gym.spaces.Box:
    """The observation of one world: 92 float32 (docs/MODEL.md §2), unbounded."""
    return gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)


def action_space() -> gym.spaces.Box:
    """The action of one world: (u0 thrust, u1 turn) in [-1, 1]; the simulator clips to it."""
    return gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def _mode_name(autoreset_mode: str | AutoresetMode) -> str:
    for name, mode in _MODES.items():
        if autoreset_mode in (name, mode, mode.value):  # "next_step", AutoresetMode.NEXT_STEP, "NextStep"
            return name
    raise ValueError(f"unknown autoreset_mode {autoreset_mode!r} (expected next_step, same_step or disabled)")


def _seed(seed: Any, where: str) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{where}: seed must be an int, got {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"{where}: seed must be in [0, 2**64), got {seed}")
    return int(seed)


def as_actions(actions: Any, n: int) -> np.ndarray:
    """Checks an action batch and returns it as C-contiguous float32 (n, 2); one-line errors."""
    a = np.asarray(actions)
    if a.dtype.kind != "f":
        raise TypeError(f"actions must be a floating-point array, got dtype {a.dtype}")
    if a.shape != (n, 2):
        raise ValueError(f"actions must have shape ({n}, 2), got {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float32)


class VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` worlds of Task Goal, Buttons or Push, stepped together in C++.

    World ``i`` is world ``i`` of ``ir2l rollout --seed seed``: the same actions give bit-identical
    observations, rewards and costs, whatever ``num_threads``. ``step`` returns
    ``(obs, reward, terminated, truncated, info)`` with the hazard cost in ``info["cost"]`` (mask
    ``info["_cost"]``); ``step_safe`` returns Safety-Gymnasium's six-tuple. An episode that reaches
    ``max_episode_steps`` (the task's 1000 by default) is truncated; one whose goal re-spawn failed
    is terminated.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str = "goal",
        num_envs: int = 1,
        seed: int | None = 0,
        max_episode_steps: int | None = None,
        autoreset_mode: str | AutoresetMode = "next_step",
        num_threads: int = 0,
        preset: str | None = None,
        mode: str = "fast",
        _first_world: int = 0,
    ):
        mode_name = _mode_name(autoreset_mode)
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs must be an int, got {type(num_envs).__name__}")
        if not isinstance(task, str):
            raise TypeError(f"task must be a str, got {type(task).__name__}")
        seed = secrets.randbits(63) if seed is None else _seed(seed, "VectorEnv")
        if preset is not None:
            preset = str(preset)
        threads = int(num_threads)
        if threads == 0 and int(num_envs) < 256:
            threads = 1  # a parallel region costs more than it saves on small batches (same results)
        self._core = _core.Core(task, int(num_envs), seed, max_episode_steps, preset, threads,
                                int(_first_world), mode_name, mode)
        self.num_envs = int(num_envs)
        self.task = task
        self.max_episode_steps = self._core.num_steps
        self.autoreset_mode = _MODES[mode_name]
        self.metadata = dict(self.metadata)
        self.metadata["autoreset_mode"] = self.autoreset_mode
        self.single_observation_space = observation_space()
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._last_obs: np.ndarray | None = None

    # ---- Gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        """New episodes. ``seed``: every world restarts at episode 0 of that seed (a list must
        repeat one seed: the batch has one). Without: the next episode of every world (the first
        reset: episode 0 of the constructor's seed). ``options={"reset_mask": m}`` (bool (N,)):
        only those worlds; the others keep their last observation."""
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"a list of seeds must have num_envs={self.num_envs} entries, got {len(seed)}")
            if len(set(seed)) != 1:
                raise ValueError("ir2l.VectorEnv has one seed for the whole batch; the list repeats one")
            seed = seed[0]
        if seed is not None:
            seed = _seed(seed, "reset")
        super().reset(seed=seed)
        mask = None
        if options and "reset_mask" in options:
            mask = options["reset_mask"]
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
                raise TypeError("options['reset_mask'] must be a numpy bool array")
            if mask.shape != (self.num_envs,):
                raise ValueError(f"options['reset_mask'] must have shape ({self.num_envs},), got {mask.shape}")
            if not mask.any():
                raise ValueError("options['reset_mask'] must contain at least one True")
            if self._last_obs is None:
                raise ValueError("the first reset must reset every world (no reset_mask)")
        obs = self._core.reset(seed, None if mask is None else np.ascontiguousarray(mask, dtype=np.uint8))
        if mask is not None:
            merged = self._last_obs.copy()
            merged[mask] = obs[mask]
            obs = merged
        self._last_obs = obs
        return obs, {}

    def step(self, actions):
        obs, reward, cost, terminated, truncated, info = self.step_safe(actions)
        return obs, reward, terminated, truncated, info

    def step_safe(self, actions):
        """Safety-Gymnasium's six-tuple ``(obs, reward, cost, terminated, truncated, info)``. The
        cost array holds every world's transition cost (0 for a world that only reset, in
        next_step mode); ``info`` is the one ``step`` returns."""
        a = as_actions(actions, self.num_envs)
        obs, reward, cost, terminated, truncated, final_obs, cost_mask = self._core.step(a)
        self._last_obs = obs
        info: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            done = terminated | truncated
            if final_obs is not None:
                # Gymnasium's layout: the ended worlds' last observation and step info under
                # "final_obs" / "final_info"; their top-level info is the (empty) reset info
                fo = np.full(self.num_envs, None, dtype=object)
                for i in np.flatnonzero(done):
                    fo[i] = final_obs[i]
                info["final_obs"], info["_final_obs"] = fo, done.copy()
                info["final_info"] = {"cost": np.where(done, cost, 0.0), "_cost": done.copy()}
                info["_final_info"] = done.copy()
                info["cost"], info["_cost"] = np.where(done, 0.0, cost), ~done
            else:
                info["cost"], info["_cost"] = cost, np.ones(self.num_envs, dtype=np.bool_)
        else:
            mask = np.ones(self.num_envs, dtype=np.bool_) if cost_mask is None else cost_mask
            info["cost"], info["_cost"] = cost, mask
        return obs, reward, cost, terminated, truncated, info

    def close_extras(self, **kwargs):
        self._core.close()

    # ---- beyond Gymnasium -----------------------------------------------------------------------
    @property
    def seed(self) -> int:
        """The batch's current seed (the constructor's, or the last reset's)."""
        return self._core.seed

    def obs_feature_major(self) -> np.ndarray:
        """Zero-copy, read-only view (92, N) of the simulator's observation buffer. It is
        overwritten by the next step or reset; rows of worlds whose episode just ended already hold
        the new episode's first observation (the simulator's own auto-reset)."""
        return self._core.obs_feature_major()

    def episode_steps(self) -> np.ndarray:
        """(N,) int32: env steps taken in each world's current episode."""
        return self._core.episode_steps()

    def episode_index(self) -> np.ndarray:
        """(N,) uint32: each world's episode counter (with the seed, the key of its layout)."""
        return self._core.episode_index()

    def task_preset_text(self) -> str:
        """The task preset (TOML) that reproduces this batch's task parameters."""
        return self._core.task_preset_text()

    @property
    def last_step_held_gil(self) -> bool:
        """Whether the last step's simulation ran with the GIL held (it never should)."""
        return self._core.last_step_held_gil

    def __repr__(self) -> str:
        return (f"ir2l.VectorEnv(task={self.task!r}, num_envs={self.num_envs}, "
                f"autoreset_mode={self.autoreset_mode.value!r})")
