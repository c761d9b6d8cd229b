"""PPO-Lagrangian from OmniSafe on ir2l's Task Goal (cost limit 25 per episode).

    PYTHONPATH=build/py/python python examples/omnisafe_ppo_lag.py [--steps 2000000 --num-envs 16]

Needs OmniSafe (`pip install omnisafe`), which does not install next to this project's venvs:
OmniSafe 0.5.0 requires Safety-Gymnasium, whose 1.0.0 pins gymnasium==0.28.1 (ir2l.VectorEnv needs
Gymnasium >= 1.1) and pygame==2.1.0 (no wheel for Python 3.11; its source does not compile on
3.11): python/README.md, "OmniSafe". ir2l.omnisafe_env itself uses only ir2l._core, NumPy, PyTorch
and gymnasium.spaces, so in an environment where OmniSafe does install (e.g. Python 3.10 with its
pins) this script runs as is.
"""

from __future__ import annotations

import argparse

import omnisafe

import ir2l.omnisafe_env  # noqa: F401  registers ir2l/Goal-v0 ... with OmniSafe


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env-id", default="ir2l/Goal-v0")
    p.add_argument("--steps", type=int, default=2_000_000)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--cost-limit", type=float, default=25.0)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    cfgs = {
        "seed": a.seed,
        "train_cfgs": {"total_steps": a.steps, "vector_env_nums": a.num_envs, "device": "cpu", "torch_threads": 2},
        "algo_cfgs": {"steps_per_epoch": 16_000},
        "lagrange_cfgs": {"cost_limit": a.cost_limit},
        "logger_cfgs": {"use_wandb": False, "use_tensorboard": False},
        "env_cfgs": {},
    }
    agent = omnisafe.Agent("PPOLag", a.env_id, custom_cfgs=cfgs)
    agent.learn()


if __name__ == "__main__":
    main()
