#!/usr/bin/python3
"""Loads an `ir2l rollout --out` file (docs/HDF5.md) as a DSRL-style dict of numpy arrays (with
`scene` where the file has one: the rollouts `ir2l train --record-every` and `ir2l pipeline` record).

    /usr/bin/python3 analysis/load_rollout.py rollout.h5

A file left by a killed writer is opened in SWMR read mode and cut to its committed part."""
import json
import sys

import h5py
import numpy as np

SCHEMA_VERSION = 1


def load_rollout(path):
    try:
        f = h5py.File(path, "r")
    except OSError:
        f = h5py.File(path, "r", swmr=True)  # still open for writing, or its writer was killed
    with f:
        version = int(f.attrs["schema_version"])
        if version != SCHEMA_VERSION:
            raise ValueError(f"{path}: rollout schema version {version}, this loader reads {SCHEMA_VERSION}")
        n = int(f.attrs["committed_transitions"])
        e = int(f.attrs["committed_episodes"])
        data = {k: f[k][:n] for k in f if isinstance(f[k], h5py.Dataset)}
        data["episodes"] = {k: f["episodes"][k][:e] for k in f["episodes"]}
        if "scene" in f:  # files recorded by ir2l train / pipeline: box, goal, hazards, buttons
            g = f["scene"]
            data["scene"] = {k: g[k][:n] for k in g if isinstance(g[k], h5py.Dataset)}
            data["scene"]["episodes"] = {k: g["episodes"][k][:] for k in g["episodes"]}
            data["scene"]["attrs"] = dict(g.attrs)
        data["attrs"] = {
            "config": json.loads(f.attrs["config"]),
            "observation_layout": json.loads(f.attrs["observation_layout"]),
            "git_revision": f.attrs["git_revision"],
            "complete": bool(f.attrs["complete"]),
        }
    return data


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = load_rollout(sys.argv[1])
    ep = d["episodes"]
    print(f"{len(d['rewards'])} transitions, {len(ep['return'])} episodes, complete={d['attrs']['complete']}")
    for k in ("observations", "actions", "rewards", "costs", "terminals", "timeouts"):
        print(f"  {k:18s} {str(d[k].shape):14s} {d[k].dtype}")
    if len(ep["return"]):
        print(f"episode return {np.mean(ep['return']):.3f} +- {np.std(ep['return']):.3f}, "
              f"cost return {np.mean(ep['cost_return']):.2f}, length {np.mean(ep['length']):.1f}")
    # one observation block by name, e.g. the hazards lidar of every transition
    block = {b["name"]: b for b in d["attrs"]["observation_layout"]}["hazards_lidar"]
    hz = d["observations"][:, block["offset"]:block["offset"] + block["size"]]
    print(f"hazards_lidar block {hz.shape}, mean {hz.mean():.4f}")


if __name__ == "__main__":
    main()
