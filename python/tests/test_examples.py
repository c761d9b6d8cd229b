"""A seconds-long smoke run of examples/ppo_goal.py (two PPO updates on 8 worlds)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def test_ppo_goal_smoke():
    pytest.importorskip("torch", reason="PyTorch (Debian's python3-torch, in .venv)")
    r = subprocess.run([sys.executable, str(REPO / "examples" / "ppo_goal.py"), "--total-steps", "2048",
                        "--num-envs", "8", "--num-steps", "128", "--threads", "1"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "random policy: episode return" in r.stdout
    assert "update    2  env steps     2048" in r.stdout
