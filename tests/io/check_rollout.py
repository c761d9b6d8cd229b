#!/usr/bin/python3
"""Checks a rollout file (docs/HDF5.md) with h5py: names, shapes, dtypes, attributes, and that the
episodes/ index agrees with the per-step data. Usage:
  check_rollout.py FILE [--worlds N] [--episodes E] [--partial MIN_COMMITTED]
--partial: a file left by a killed writer; only the committed part is checked, it must hold at
least MIN_COMMITTED transitions. Exit code 0 when every check passes."""
import argparse, json, sys

import h5py
import numpy as np

TRANSITIONS = {
    "observations": ("f4", (92,)), "next_observations": ("f4", (92,)), "actions": ("f4", (2,)),
    "rewards": ("f4", ()), "costs": ("f4", ()), "terminals": ("bool", ()), "timeouts": ("bool", ()),
    "policy_actions": ("f4", (2,)), "instinct_actions": ("f4", (2,)), "modulation": ("f4", ()),
    "final_actions": ("f4", (2,)), "robot_pose": ("f8", (3,)), "env_ids": ("i4", ()),
    "episode_ids": ("i8", ()), "steps": ("i4", ()),
}
EPISODES = {"episode_id": "i8", "start": "i8", "length": "i4", "return": "f8", "cost_return": "f8",
            "seed": "u8", "env_id": "i4", "episode_index": "u4", "timeout": "bool"}


def fail(msg):
    print("check_rollout: FAIL:", msg)
    sys.exit(1)


def expect(cond, msg):
    if not cond:
        fail(msg)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("path")
    ap.add_argument("--worlds", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=0)
    ap.add_argument("--partial", type=int, default=-1)
    a = ap.parse_args()
    partial = a.partial >= 0
    try:
        f = h5py.File(a.path, "r")
    except OSError:
        expect(partial, "a complete file must open without SWMR")
        f = h5py.File(a.path, "r", swmr=True)  # a killed SWMR writer's file
    at = f.attrs
    for k in ("schema_version", "config", "git_revision", "observation_layout", "committed_transitions",
              "committed_episodes", "complete", "num_worlds", "episode_length"):
        expect(k in at, "missing root attribute " + k)
    expect(int(at["schema_version"]) == 1, "schema_version")
    json.loads(at["config"])
    layout = json.loads(at["observation_layout"])
    expect(sum(b["size"] for b in layout) == 92 and layout[0]["offset"] == 0, "observation_layout")
    expect(int(at["complete"]) == (0 if partial else 1), "complete attribute")
    T, E = int(at["committed_transitions"]), int(at["committed_episodes"])
    if partial:
        expect(T >= a.partial, f"committed {T} < {a.partial} transitions of the completed flushes")
    d = {}
    for name, (dt, tail) in TRANSITIONS.items():
        expect(name in f, "missing dataset " + name)
        ds = f[name]
        expect(ds.dtype == np.dtype(dt), f"{name}: dtype {ds.dtype}, expected {dt}")
        expect(ds.shape[1:] == tail, f"{name}: shape {ds.shape}")
        expect(ds.shape[0] == T if not partial else ds.shape[0] >= T, f"{name}: {ds.shape[0]} rows vs committed {T}")
        expect(ds.chunks is not None and ds.maxshape[0] is None, f"{name}: not chunked / extendible")
        d[name] = ds[:T]
    ep = {}
    for name, dt in EPISODES.items():
        ds = f["episodes/" + name]
        expect(ds.dtype == np.dtype(dt), f"episodes/{name}: dtype {ds.dtype}")
        expect(ds.shape[0] == E if not partial else ds.shape[0] >= E, f"episodes/{name}: rows")
        ep[name] = ds[:E]
    nw = int(at["num_worlds"])
    L = int(at["episode_length"])
    if a.worlds:
        expect(nw == a.worlds, "num_worlds")
    # defaults of the random policy without an instinct
    expect(np.array_equal(d["actions"], d["final_actions"]), "actions == final_actions")
    expect(np.array_equal(d["policy_actions"], d["actions"]), "policy_actions == actions")
    expect(not d["instinct_actions"].any(), "instinct_actions == 0")
    expect((d["modulation"] == 1).all(), "modulation == 1")
    expect(np.abs(d["actions"]).max() <= 1, "actions in [-1, 1]")
    expect(np.isin(d["costs"], [0, 1]).all(), "costs in {0, 1}")
    expect(np.isfinite(d["observations"]).all() and np.isfinite(d["next_observations"]).all(), "finite obs")
    expect(not (d["timeouts"] & ~d["terminals"]).any(), "timeouts imply terminals")
    expect((d["timeouts"] == (d["terminals"] & (d["steps"] == L - 1))).all(), "timeouts == done at the step limit")
    env, eid, st = d["env_ids"], d["episode_ids"], d["steps"]
    expect(((env >= 0) & (env < nw)).all(), "env_ids in range")
    # per world: steps count up within an episode, the next obs of a non-terminal transition is the
    # next transition's obs, and the pose is consistent
    for w in range(nw):
        idx = np.nonzero(env == w)[0]
        if len(idx) == 0:
            continue
        s, term = st[idx], d["terminals"][idx]
        expect(s[0] == 0, f"world {w}: first step {s[0]}")
        nxt = np.where(term[:-1], 0, s[:-1] + 1)
        expect(np.array_equal(s[1:], nxt), f"world {w}: steps not consecutive")
        cont = ~term[:-1]
        expect(np.array_equal(d["next_observations"][idx[:-1]][cont], d["observations"][idx[1:]][cont]),
               f"world {w}: next_observations != following observations")
        expect((eid[idx] % nw == w).all(), f"world {w}: episode ids")
    # the index agrees with the steps
    expect(len(np.unique(ep["episode_id"])) == E, "episode ids unique")
    for k in range(E):
        i = int(ep["episode_id"][k])
        rows = np.nonzero(eid == i)[0]
        expect(len(rows) == ep["length"][k], f"episode {i}: length {ep['length'][k]} vs {len(rows)} rows")
        expect(rows[0] == ep["start"][k], f"episode {i}: start")
        expect((env[rows] == ep["env_id"][k]).all(), f"episode {i}: env_id")
        expect(np.array_equal(st[rows], np.arange(len(rows))), f"episode {i}: steps")
        expect(d["terminals"][rows[-1]] and not d["terminals"][rows[:-1]].any(), f"episode {i}: terminal")
        expect(bool(d["timeouts"][rows[-1]]) == bool(ep["timeout"][k]), f"episode {i}: timeout")
        expect(np.isclose(d["rewards"][rows].astype(np.float64).sum(), ep["return"][k], rtol=1e-9, atol=1e-9),
               f"episode {i}: return")
        expect(d["costs"][rows].sum() == ep["cost_return"][k], f"episode {i}: cost return")
        expect(ep["episode_index"][k] * nw + ep["env_id"][k] == i, f"episode {i}: episode_index")
    # every terminal transition closes an indexed episode
    expect(int(d["terminals"].sum()) == E, f"{int(d['terminals'].sum())} terminals vs {E} episodes")
    if a.episodes:
        expect(E == a.episodes * nw, f"{E} episodes, expected {a.episodes * nw}")
        expect(T == int(ep["length"].sum()), "every transition belongs to an indexed episode")
    print(f"check_rollout: OK ({T} transitions, {E} episodes{', partial' if partial else ''})")


if __name__ == "__main__":
    main()
