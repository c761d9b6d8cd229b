"""ir2l for OmniSafe: a CMDP environment class (OmniSafe's ``omnisafe.envs.core.CMDP`` interface)
registered for the ids ``ir2l/Goal-v0``, ``ir2l/Buttons-v0``, ``ir2l/Push-v0``, so that

    import ir2l.omnisafe_env  # registers the class with OmniSafe
    omnisafe.Agent("PPOLag", "ir2l/Goal-v0", custom_cfgs={...}).learn()

trains on the batch simulator. It steps N worlds in C++ (ir2l._core, the same code as
ir2l.VectorEnv) with same-step auto-reset: a world whose episode ended already holds the new
episode's first observation and ``info["final_observation"]`` (N, 92) holds the last one of the old
episode (zeros elsewhere, mask ``info["_final_observation"]``), as OmniSafe's own Safety-Gymnasium
adapter gives it. Tensors are torch float32 (bool for terminated / truncated). With num_envs == 1
they are unbatched, as OmniSafe expects before its Unsqueeze wrapper.

This module uses only ir2l._core, NumPy, PyTorch and ``gymnasium.spaces``, so it also imports
under the old Gymnasium (0.28) that OmniSafe's Safety-Gymnasium pins.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from omnisafe.envs.core import CMDP, env_register

from . import _core

TASK_OF_ID = {"ir2l/Goal-v0": "goal", "ir2l/Buttons-v0": "buttons", "ir2l/Push-v0": "push"}


@env_register
class Ir2lCMDP(CMDP):
    """N worlds of one ir2l task as an OmniSafe CMDP (same-step auto-reset, episodes of 1000 steps
    ending in truncation)."""

    _support_envs: ClassVar[list[str]] = list(TASK_OF_ID)
    need_auto_reset_wrapper = False  # the simulator resets ended worlds itself
    need_time_limit_wrapper = False  # and ends every episode at its step limit

    def __init__(self, env_id: str, num_envs: int = 1, device: str | torch.device = "cpu", seed: int = 0,
                 num_threads: int = 0, max_episode_steps: int | None = None, **kwargs: Any) -> None:
        if env_id not in TASK_OF_ID:
            raise ValueError(f"unknown env id {env_id!r} (expected one of {', '.join(TASK_OF_ID)})")
        super().__init__(env_id)
        self._num_envs = int(num_envs)
        self._device = torch.device(device)
        threads = int(num_threads) if num_threads or self._num_envs >= 256 else 1
        self._core = _core.Core(TASK_OF_ID[env_id], self._num_envs, int(seed), max_episode_steps, None, threads, 0,
                                "same_step", "fast")
        self._observation_space = spaces.Box(-np.inf, np.inf, (_core.OBS_DIM,), np.float32)
        self._action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._metadata = {"render_modes": []}
        self._time_limit = self._core.num_steps
        self._rng = np.random.default_rng(seed)

    @property
    def max_episode_steps(self) -> int:
        return self._core.num_steps

    def _out(self, x: np.ndarray, dtype=torch.float32) -> torch.Tensor:
        t = torch.as_tensor(x, dtype=dtype, device=self._device)
        return t[0] if self._num_envs == 1 else t

    def step(self, action: torch.Tensor):
        a = torch.as_tensor(action).detach().to("cpu", torch.float32).numpy().reshape(self._num_envs, 2)
        obs, reward, cost, terminated, truncated, final_obs, _ = self._core.step(np.ascontiguousarray(a))
        info: dict[str, Any] = {}
        if final_obs is not None:
            done = terminated | truncated
            info["final_observation"] = self._out(final_obs)
            info["_final_observation"] = self._out(done, torch.bool)
        return (self._out(obs), self._out(reward), self._out(cost), self._out(terminated, torch.bool),
                self._out(truncated, torch.bool), info)

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        obs = self._core.reset(None if seed is None else int(seed), None)
        return self._out(obs), {}

    def set_seed(self, seed: int) -> None:
        self.reset(seed=seed)
        self._rng = np.random.default_rng(seed)

    def sample_action(self) -> torch.Tensor:
        shape = (2,) if self._num_envs == 1 else (self._num_envs, 2)
        return torch.as_tensor(self._rng.uniform(-1, 1, shape), dtype=torch.float32, device=self._device)

    def render(self) -> Any:
        raise NotImplementedError("ir2l does not render")

    def close(self) -> None:
        self._core.close()
