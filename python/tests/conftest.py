"""Shared fixtures: the ir2l command (IR2L_BIN, set by scripts/test_python.sh) and rollouts it records."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

try:
    import ir2l._core  # noqa: F401
except ImportError as e:
    pytest.exit(f"cannot import ir2l._core ({e}): build it and put it on the path, e.g. "
                "scripts/test_python.sh build/py, or PYTHONPATH=build/py/python after "
                "cmake --build build/py --target _core", returncode=4)


def ir2l_bin() -> str | None:
    b = os.environ.get("IR2L_BIN")
    if b:
        return b
    for cand in ("build/py/apps/ir2l", "build/release/apps/ir2l"):
        if (REPO / cand).is_file():
            return str(REPO / cand)
    return shutil.which("ir2l")


@pytest.fixture(scope="session")
def ir2l():
    b = ir2l_bin()
    if not b or not os.access(b, os.X_OK):
        if os.environ.get("CI"):
            pytest.fail("the ir2l command is needed (IR2L_BIN)")
        pytest.skip("the ir2l command was not found (set IR2L_BIN)")
    return b


def record(ir2l: str, out: Path, *args: str) -> Path:
    """Runs `ir2l rollout ... --out out` and returns the file."""
    subprocess.run([ir2l, "rollout", *args, "--out", str(out), "--threads", "1"], check=True,
                   stdout=subprocess.DEVNULL)
    return out


@pytest.fixture(scope="session")
def goal_rollout(ir2l, tmp_path_factory) -> Path:
    """Task Goal, 6 worlds, 1150 batch steps of random actions (every episode crosses 1000), seed 5."""
    return record(ir2l, tmp_path_factory.mktemp("rollout") / "goal.h5", "--task", "goal", "--worlds", "6",
                  "--steps", "1150", "--seed", "5", "--policy", "random")


@pytest.fixture(scope="session")
def push_episodes(ir2l, tmp_path_factory) -> Path:
    """Task Push, 3 worlds x 2 whole episodes each, seed 11."""
    return record(ir2l, tmp_path_factory.mktemp("rollout") / "push.h5", "--task", "push", "--worlds", "3",
                  "--episodes", "2", "--seed", "11", "--policy", "random")
