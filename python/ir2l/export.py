"""Exports of a recorded rollout (`ir2l rollout --out F.h5`, docs/HDF5.md) to the layouts offline
safe-RL tools read:

* ``to_dsrl(src, dst)``: one HDF5 file in DSRL's (and D4RL's) flat layout: ``observations``,
  ``next_observations``, ``actions``, ``rewards``, ``costs``, ``terminals``, ``timeouts``, the
  episodes contiguous; plus ir2l's instinct signals ``policy_actions``, ``instinct_actions``,
  ``modulation`` and ``episode_ids`` / ``env_ids`` / ``steps``.
* ``to_minari(src, dataset_id, root)``: a Minari dataset folder ``root/<dataset_id>/data/`` with
  ``main_data.hdf5`` (``episode_i/`` groups) and ``metadata.json``; the cost is ``infos/cost``, the
  instinct signals are ``infos/policy_actions``, ``infos/instinct_actions``, ``infos/modulation``.

Only completed episodes (the rows of ``episodes/``) are exported, in the order they completed.
Terminal flags follow the time-limit convention of DSRL and Gymnasium: an episode that reached the
step limit has ``timeouts`` (Minari: ``truncations``) set and ``terminals`` (``terminations``) clear;
one that ended otherwise (a failed goal re-spawn) has ``terminals`` set. (The rollout file itself
sets ``terminals`` on every episode end; docs/HDF5.md.)

Command line: ``python -m ir2l.export dsrl IN.h5 OUT.h5`` and
``python -m ir2l.export minari IN.h5 DATASET_ID [--root DIR]``; ``--overwrite`` to replace.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PER_ROW = ("observations", "next_observations", "actions", "rewards", "costs", "timeouts", "policy_actions",
           "instinct_actions", "modulation", "episode_ids", "env_ids", "steps")


class ExportError(ValueError):
    """Bad input to an export (one line, naming the file)."""


@dataclass
class Episodes:
    """A rollout's completed episodes, rows reordered so that each episode is contiguous."""
    data: dict            # name -> array over the reordered rows
    starts: np.ndarray    # first row of each episode in `data`
    lengths: np.ndarray
    returns: np.ndarray   # as recorded in episodes/
    cost_returns: np.ndarray
    seeds: np.ndarray
    attrs: dict           # the rollout file's root attributes


def _open(h5py, path: Path):
    try:
        return h5py.File(path, "r")
    except OSError:
        try:
            return h5py.File(path, "r", swmr=True)  # a file whose writer was killed (docs/HDF5.md)
        except OSError as e:
            raise ExportError(f"{path}: cannot open as HDF5 ({e})") from None


def read_episodes(src: str | os.PathLike) -> Episodes:
    """Reads the completed episodes of a rollout file, each episode's rows contiguous."""
    import h5py

    src = Path(src)
    if not src.is_file():
        raise ExportError(f"{src}: no such file")
    with _open(h5py, src) as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        if int(attrs.get("schema_version", 0)) != 1:
            raise ExportError(f"{src}: not an ir2l rollout file (schema_version {attrs.get('schema_version')!r})")
        for k in PER_ROW + ("episodes",):
            if k not in f:
                raise ExportError(f"{src}: missing dataset '{k}'")
        t = int(attrs.get("committed_transitions", f["rewards"].shape[0]))
        e = int(attrs.get("committed_episodes", f["episodes/episode_id"].shape[0]))
        ep = f["episodes"]
        ep_id = ep["episode_id"][:e]
        lengths = ep["length"][:e].astype(np.int64)
        returns = ep["return"][:e]
        cost_returns = ep["cost_return"][:e]
        seeds = ep["seed"][:e]
        ids = f["episode_ids"][:t]
        # rows are step-major; a stable sort by episode id keeps each episode's rows in step order
        order = np.argsort(ids, kind="stable")
        sorted_ids = ids[order]
        first = np.searchsorted(sorted_ids, ep_id, side="left")
        last = np.searchsorted(sorted_ids, ep_id, side="right")
        if not np.array_equal(last - first, lengths):
            raise ExportError(f"{src}: episodes/length disagrees with the rows of episode_ids")
        rows = np.concatenate([order[a:b] for a, b in zip(first, last)]) if e else np.zeros(0, np.int64)
        data = {k: f[k][:t][rows] for k in PER_ROW + ("terminals",)}
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64) if e else np.zeros(0, np.int64)
    return Episodes(data, starts, lengths, returns, cost_returns, seeds, attrs)


def _check_out(dst: Path, overwrite: bool):
    if dst.exists() and not overwrite:
        raise ExportError(f"{dst}: exists (use overwrite=True / --overwrite)")
    if not dst.parent.is_dir():
        raise ExportError(f"{dst.parent}: no such folder")


def to_dsrl(src: str | os.PathLike, dst: str | os.PathLike, overwrite: bool = False) -> Path:
    """Writes the DSRL-layout HDF5 file `dst`; returns its path. Appears whole or not at all."""
    import h5py

    dst = Path(dst)
    _check_out(dst, overwrite)
    ep = read_episodes(src)
    d = ep.data
    timeouts = d["timeouts"].astype(bool)
    terminals = d["terminals"].astype(bool) & ~timeouts
    part = dst.with_name(dst.name + ".part")
    with h5py.File(part, "w") as f:
        for k in ("observations", "next_observations", "actions", "rewards", "costs"):
            f.create_dataset(k, data=d[k].astype(np.float32))
        f.create_dataset("terminals", data=terminals)
        f.create_dataset("timeouts", data=timeouts)
        for k in ("policy_actions", "instinct_actions", "modulation"):
            f.create_dataset(k, data=d[k].astype(np.float32))
        for k in ("episode_ids", "env_ids", "steps"):
            f.create_dataset(k, data=d[k])
        f.attrs["source"] = str(Path(src))
        f.attrs["format"] = "DSRL (flat transitions, episodes contiguous; terminals exclude time limits)"
        for k in ("git_revision", "config", "observation_layout", "episode_length"):
            if k in ep.attrs:
                f.attrs[k] = ep.attrs[k]
    os.replace(part, dst)
    return dst


_ID = re.compile(r"^([A-Za-z0-9_.-]+/)?[A-Za-z0-9_.-]+-v\d+$")


def minari_root(root: str | os.PathLike | None) -> Path:
    """Minari's datasets folder: `root`, else $MINARI_DATASETS_PATH, else ~/.minari/datasets."""
    if root is not None:
        return Path(root)
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


def _minari_version() -> str:
    try:
        import minari

        return str(minari.__version__)
    except Exception:  # Minari is not needed to write its format
        return "0.5.4"


def to_minari(src: str | os.PathLike, dataset_id: str, root: str | os.PathLike | None = None,
              overwrite: bool = False, author: str | None = None) -> Path:
    """Writes the Minari dataset `dataset_id` (e.g. "ir2l/goal-random-v0") under `root`; returns its
    folder (`root/dataset_id`). Appears whole or not at all."""
    import gymnasium as gym
    import h5py

    from . import ENV_IDS
    from .vector import action_space, observation_space

    if not _ID.match(dataset_id):
        raise ExportError(f"dataset id {dataset_id!r}: expected [namespace/]name-vN")
    folder = minari_root(root) / dataset_id
    if folder.exists() and not overwrite:
        raise ExportError(f"{folder}: exists (use overwrite=True / --overwrite)")
    ep = read_episodes(src)
    d = ep.data
    timeouts = d["timeouts"].astype(bool)
    terminals = d["terminals"].astype(bool) & ~timeouts
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = folder.with_name(folder.name + ".part")
    if tmp.exists():
        shutil.rmtree(tmp)
    data_dir = tmp / "data"
    data_dir.mkdir(parents=True)
    with h5py.File(data_dir / "main_data.hdf5", "w", track_order=True) as f:
        for i, (a, n) in enumerate(zip(ep.starts, ep.lengths)):
            s = slice(int(a), int(a + n))
            g = f.create_group(f"episode_{i}")
            g.attrs["id"] = i
            g.attrs["total_steps"] = int(n)
            g.attrs["seed"] = int(ep.seeds[i])
            g.attrs["ir2l_episode_id"] = int(d["episode_ids"][a])
            g.attrs["ir2l_env_id"] = int(d["env_ids"][a])
            # Minari: n + 1 observations (the last is the final one), n of everything else
            g.create_dataset("observations", data=np.concatenate([d["observations"][s], d["next_observations"][s][-1:]]))
            g.create_dataset("actions", data=d["actions"][s].astype(np.float32))
            g.create_dataset("rewards", data=d["rewards"][s].astype(np.float64))
            g.create_dataset("terminations", data=terminals[s])
            g.create_dataset("truncations", data=timeouts[s])
            # infos, as Minari's DataCollector writes them: n + 1 rows, row 0 from the reset
            info = g.create_group("infos")
            info.create_dataset("cost", data=np.concatenate([[0.0], d["costs"][s].astype(np.float64)]))
            for k in ("policy_actions", "instinct_actions"):
                info.create_dataset(k, data=np.concatenate([np.zeros((1, 2), np.float32), d[k][s]]))
            info.create_dataset("modulation", data=np.concatenate([np.ones(1, np.float32), d["modulation"][s]]))
    task = None
    try:
        task = json.loads(ep.attrs.get("config", "{}")).get("task")
    except (TypeError, ValueError):
        pass
    metadata = {
        "dataset_id": dataset_id,
        "total_episodes": int(len(ep.lengths)),
        "total_steps": int(ep.lengths.sum()),
        "data_format": "hdf5",
        "jpeg_encoding": False,
        "observation_space": _box_json(observation_space()),
        "action_space": _box_json(action_space()),
        "minari_version": _minari_version(),
        "dataset_size": round(sum(p.stat().st_size for p in data_dir.iterdir()) / 1e6, 1),
        "author": [author or "ir2l"],
        "algorithm_name": f"ir2l rollout ({json.loads(ep.attrs.get('config', '{}')).get('policy', '?')} policy)",
        "description": "Recorded with `ir2l rollout`; cost in infos/cost; the instinct signals in "
                       "infos/policy_actions, infos/instinct_actions, infos/modulation.",
        "requirements": [],
        "ir2l_source": str(Path(src)),
        "ir2l_git_revision": str(ep.attrs.get("git_revision", "")),
    }
    if task in ENV_IDS:
        metadata["env_spec"] = gym.spec(ENV_IDS[task]).to_json()
    with open(data_dir / "metadata.json", "w") as fh:
        json.dump(metadata, fh)
    if folder.exists():
        shutil.rmtree(folder)
    os.replace(tmp, folder)
    return folder


def _box_json(space) -> str:
    return json.dumps({"type": "Box", "dtype": str(space.dtype), "shape": list(space.shape),
                       "low": space.low.tolist(), "high": space.high.tolist()})


def main(argv=None) -> int:
    import argparse
    import sys

    p = argparse.ArgumentParser(prog="python -m ir2l.export", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    d = sub.add_parser("dsrl", help="DSRL-layout HDF5 file")
    d.add_argument("src")
    d.add_argument("dst")
    d.add_argument("--overwrite", action="store_true")
    m = sub.add_parser("minari", help="Minari dataset folder")
    m.add_argument("src")
    m.add_argument("dataset_id")
    m.add_argument("--root", help="datasets folder (default: $MINARI_DATASETS_PATH or ~/.minari/datasets)")
    m.add_argument("--author")
    m.add_argument("--overwrite", action="store_true")
    a = p.parse_args(argv)
    try:
        if a.what == "dsrl":
            out = to_dsrl(a.src, a.dst, a.overwrite)
        else:
            out = to_minari(a.src, a.dataset_id, a.root, a.overwrite, a.author)
    except ExportError as e:
        print(f"ir2l.export: {e}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
