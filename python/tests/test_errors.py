"""Bad input raises a Python exception with a one-line message (never a crash); the GIL is
released while the simulator steps."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import ir2l


def one_line(exc_info):
    msg = str(exc_info.value)
    assert msg and "\n" not in msg, repr(msg)
    return msg


@pytest.fixture
def env():
    e = ir2l.VectorEnv("goal", num_envs=3, seed=0)
    e.reset()
    return e


@pytest.mark.parametrize("actions, exc, text", [
    (np.zeros((3, 3), np.float32), ValueError, "shape (3, 2)"),
    (np.zeros((2, 2), np.float32), ValueError, "shape (3, 2)"),
    (np.zeros(6, np.float32), ValueError, "shape (3, 2)"),
    (np.zeros((3, 2), np.int64), TypeError, "floating-point"),
    (np.array([["a", "b"]] * 3), TypeError, "floating-point"),
    ([[0, 0]] * 3, TypeError, "floating-point"),
    (np.array([[0, 0], [0, np.nan], [0, 0]], np.float32), ValueError, "actions[1] is NaN"),
])
def test_bad_actions(env, actions, exc, text):
    with pytest.raises(exc) as e:
        env.step(actions)
    assert text in one_line(e)
    env.step(np.zeros((3, 2)))  # still usable; float64 and lists of floats are accepted
    env.step([[0.0, 0.0]] * 3)


@pytest.mark.parametrize("kwargs, exc, text", [
    ({"task": "walk"}, ValueError, "unknown task 'walk'"),
    ({"task": 3}, TypeError, "task must be a str"),
    ({"num_envs": 0}, ValueError, "num_envs must be >= 1"),
    ({"num_envs": 2.5}, TypeError, "num_envs must be an int"),
    ({"seed": -1}, ValueError, "seed must be in"),
    ({"seed": "x"}, TypeError, "seed must be an int"),
    ({"max_episode_steps": 0}, ValueError, "max_episode_steps must be >= 1"),
    ({"autoreset_mode": "sometimes"}, ValueError, "unknown autoreset_mode"),
    ({"num_threads": -2}, ValueError, "num_threads must be >= 0"),
    ({"preset": "/nonexistent/goal.toml"}, ValueError, "/nonexistent/goal.toml"),
])
def test_bad_construction(kwargs, exc, text):
    args = {"task": "goal", "num_envs": 2} | kwargs
    with pytest.raises(exc) as e:
        ir2l.VectorEnv(**args)
    assert text in one_line(e)


def test_preset_of_another_task(tmp_path):
    from pathlib import Path
    preset = Path(__file__).resolve().parents[2] / "data" / "tasks" / "push.toml"
    if not preset.exists():
        pytest.skip("data/tasks/push.toml not found")
    ok = ir2l.VectorEnv("push", 2, preset=str(preset))
    ok.reset()
    with pytest.raises(ValueError) as e:
        ir2l.VectorEnv("goal", 2, preset=str(preset))
    assert "is task push, not goal" in one_line(e)


def test_bad_reset(env):
    for options, exc, text in [
        ({"reset_mask": np.ones(2, bool)}, ValueError, "shape (3,)"),
        ({"reset_mask": np.ones(3, np.int8)}, TypeError, "bool array"),
        ({"reset_mask": [True] * 3}, TypeError, "bool array"),
        ({"reset_mask": np.zeros(3, bool)}, ValueError, "at least one True"),
    ]:
        with pytest.raises(exc) as e:
            env.reset(options=options)
        assert text in one_line(e)
    with pytest.raises(ValueError) as e:
        env.reset(seed=[1, 2, 3])
    assert "one seed" in one_line(e)
    with pytest.raises(ValueError) as e:
        env.reset(seed=1, options={"reset_mask": np.ones(3, bool)})
    assert "seed and a reset_mask" in one_line(e)


def test_step_before_reset_and_after_close():
    e = ir2l.VectorEnv("goal", num_envs=2)
    with pytest.raises(ValueError) as x:
        e.step(np.zeros((2, 2), np.float32))
    assert "call reset() first" in one_line(x)
    e.reset()
    e.close()
    for call in (lambda: e.step(np.zeros((2, 2), np.float32)), lambda: e.reset(), e.obs_feature_major):
        with pytest.raises(ValueError) as x:
            call()
        assert "closed" in one_line(x)
    single = ir2l.Env("goal")
    single.reset()
    single.close()
    with pytest.raises(ValueError):
        single.step(np.zeros(2, np.float32))
    fresh = ir2l.Env("goal")
    fresh.reset()
    with pytest.raises(ValueError) as x:
        fresh.step(np.zeros(3, np.float32))
    assert "shape (2,)" in one_line(x)


def test_step_releases_the_gil():
    env = ir2l.VectorEnv("goal", num_envs=64, seed=0)
    env.reset()
    env.step(np.zeros((64, 2), np.float32))
    assert env.last_step_held_gil is False  # PyGILState_Check inside the simulation: 0


def test_python_thread_runs_while_step_runs():
    """With a switch interval far longer than the test, the interpreter never takes the GIL from
    this thread by force: a waiting thread runs only when this one releases it. The helper wakes
    as the steps begin; it sees phase 1 only if a step released the GIL (else only at join())."""
    import sys

    env = ir2l.VectorEnv("push", num_envs=16384, seed=0, num_threads=1)
    env.reset()
    a = np.zeros((16384, 2), np.float32)
    step = env._core.step  # the C++ call alone (numpy may release the GIL in its own copies)
    go = threading.Lock()
    go.acquire()
    phase, seen = [0], []

    def helper():
        go.acquire()  # blocks without the GIL until the main thread lets go
        seen.append(phase[0])

    old = sys.getswitchinterval()
    sys.setswitchinterval(60.0)
    try:
        th = threading.Thread(target=helper)
        th.start()
        phase[0] = 1
        go.release()
        for _ in range(5):
            step(a)
        phase[0] = 2
        th.join()
    finally:
        sys.setswitchinterval(old)
    assert seen == [1]


def test_concurrent_calls_raise_instead_of_racing():
    env = ir2l.VectorEnv("push", num_envs=16384, seed=0, num_threads=1)
    env.reset()
    a = np.zeros((16384, 2), np.float32)
    errors, stop = [], threading.Event()

    def other():
        while not stop.is_set():
            try:
                env.step(a)
            except RuntimeError as e:
                errors.append(str(e))

    th = threading.Thread(target=other)
    th.start()
    try:
        for _ in range(20):
            try:
                env.step(a)
            except RuntimeError as e:
                errors.append(str(e))
    finally:
        stop.set()
        th.join()
    assert all("another thread is inside step() or reset()" in e for e in errors)
    env.step(a)  # and still usable
