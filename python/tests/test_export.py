"""Exports of recorded rollouts: the DSRL layout (its loader's shape checks) and a Minari dataset
(loaded by minari.load_dataset where Minari is installed: .venv-np2). Episode returns and costs
equal the recording's."""

from __future__ import annotations

import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

import ir2l
from ir2l import export


def dsrl_checks(data: dict, env) -> None:
    """The sanity checks of DSRL's get_dataset (D4RL's, with costs and timeouts added)."""
    for key in ["observations", "next_observations", "actions", "rewards", "costs", "terminals", "timeouts"]:
        assert key in data, "Dataset is missing key %s" % key
    n = data["observations"].shape[0]
    assert data["observations"].shape[1:] == env.observation_space.shape
    assert data["next_observations"].shape == data["observations"].shape
    assert data["actions"].shape[1:] == env.action_space.shape
    for key in ["rewards", "costs", "terminals", "timeouts"]:
        assert data[key].shape == (n,), f"{key} has wrong shape: {data[key].shape}"


def recorded(path):
    with h5py.File(path, "r") as f:
        e = f["episodes"]
        return {k: e[k][:] for k in e}, {k: f[k][:] for k in ("rewards", "costs", "episode_ids")}


def test_dsrl(push_episodes, tmp_path):
    out = export.to_dsrl(push_episodes, tmp_path / "push_dsrl.h5")
    with h5py.File(out, "r") as f:
        data = {k: f[k][:] for k in f}
    dsrl_checks(data, ir2l.Env("push"))
    eps, rows = recorded(push_episodes)
    assert len(eps["episode_id"]) == 6  # 3 worlds x 2 episodes
    n = len(data["rewards"])
    assert n == eps["length"].sum() == len(rows["rewards"])
    # episodes contiguous, in completion order, each ending with a time limit
    starts = np.concatenate([[0], np.cumsum(eps["length"])[:-1]])
    for k, (a, length) in enumerate(zip(starts, eps["length"])):
        s = slice(a, a + length)
        assert (data["episode_ids"][s] == eps["episode_id"][k]).all()
        np.testing.assert_array_equal(data["steps"][s], np.arange(length))
        assert data["timeouts"][a + length - 1] and not data["timeouts"][a:a + length - 1].any()
        np.testing.assert_allclose(data["rewards"][s].astype(np.float64).sum(), eps["return"][k], rtol=1e-6)
        assert data["costs"][s].sum() == eps["cost_return"][k]
    assert not data["terminals"].any()  # time limits are timeouts, not terminals
    # the transitions are the recording's, reordered: next_observations follow observations
    same_ep = data["episode_ids"][1:] == data["episode_ids"][:-1]
    np.testing.assert_array_equal(data["observations"][1:][same_ep], data["next_observations"][:-1][same_ep])
    assert data["policy_actions"].shape == (n, 2) and data["modulation"].shape == (n,)
    np.testing.assert_array_equal(data["policy_actions"], data["actions"])  # random policy
    assert (data["modulation"] == 1).all() and (data["instinct_actions"] == 0).all()


def test_dsrl_refuses_overwrite_and_bad_input(push_episodes, tmp_path):
    out = export.to_dsrl(push_episodes, tmp_path / "a.h5")
    with pytest.raises(export.ExportError, match="exists"):
        export.to_dsrl(push_episodes, out)
    export.to_dsrl(push_episodes, out, overwrite=True)
    with pytest.raises(export.ExportError, match="no such file"):
        export.to_dsrl(tmp_path / "missing.h5", tmp_path / "b.h5")
    not_rollout = tmp_path / "other.h5"
    with h5py.File(not_rollout, "w") as f:
        f["x"] = 1
    with pytest.raises(export.ExportError, match="not an ir2l rollout"):
        export.to_dsrl(not_rollout, tmp_path / "c.h5")
    r = subprocess.run([sys.executable, "-m", "ir2l.export", "dsrl", str(push_episodes), str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "exists" in r.stderr and r.stderr.count("\n") == 1


def test_minari_layout(push_episodes, tmp_path):
    folder = export.to_minari(push_episodes, "ir2l/push-random-v0", root=tmp_path)
    meta = json.loads((folder / "data" / "metadata.json").read_text())
    eps, _ = recorded(push_episodes)
    assert meta["total_episodes"] == 6 and meta["total_steps"] == eps["length"].sum()
    with h5py.File(folder / "data" / "main_data.hdf5", "r") as f:
        assert sorted(f) == [f"episode_{i}" for i in range(6)]
        for i in range(6):
            g = f[f"episode_{i}"]
            n = g.attrs["total_steps"]
            assert g["observations"].shape == (n + 1, 92) and g["actions"].shape == (n, 2)
            assert g["infos/cost"].shape == (n + 1,)
            np.testing.assert_allclose(g["rewards"][:].sum(), eps["return"][i], rtol=1e-6)
            assert g["infos/cost"][:].sum() == eps["cost_return"][i]
            assert g["truncations"][-1] and not g["terminations"][:].any()


def test_minari_load_dataset(push_episodes, tmp_path, monkeypatch):
    minari = pytest.importorskip("minari", reason="Minari needs NumPy >= 2 (run under .venv-np2)")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    r = subprocess.run([sys.executable, "-m", "ir2l.export", "minari", str(push_episodes), "ir2l/push-random-v0"],
                       capture_output=True, text=True, env={**__import__("os").environ})
    assert r.returncode == 0, r.stderr
    ds = minari.load_dataset("ir2l/push-random-v0")
    eps, _ = recorded(push_episodes)
    assert ds.total_episodes == 6 and ds.total_steps == eps["length"].sum()
    assert ds.observation_space == ir2l.observation_space() and ds.action_space == ir2l.action_space()
    seen = 0
    for k, e in enumerate(ds.iterate_episodes()):
        assert e.observations.shape == (len(e.actions) + 1, 92)
        np.testing.assert_allclose(e.rewards.sum(), eps["return"][k], rtol=1e-6)
        assert e.infos["cost"].sum() == eps["cost_return"][k]
        assert e.infos["policy_actions"].shape == (len(e.actions) + 1, 2)
        assert e.truncations[-1]
        seen += 1
    assert seen == 6
    assert "ir2l/push-random-v0" in minari.list_local_datasets()
    env = ds.recover_environment()
    assert env.unwrapped.task == "push"
