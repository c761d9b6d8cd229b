#!/usr/bin/python3
"""What is left of a pipeline folder and what it costs at the speed measured in it.

    /usr/bin/python3 analysis/pipeline_cost.py DIR [--json F [--overwrite]]

DIR is a pipeline folder, finished or not (its pipeline.json: every run of the experiment with its
updates, worlds and steps per update). Per kind of run (a stage, or a transfer method): how many
runs are finished, part-way, not started; the seconds per update measured in the folder (the median
over every recorded update of that kind's runs; a kind with no run started yet is costed at the
median of all runs with as many samples per update, and marked so); the hours left. Then the hours
left in all, for the stages, and per seed. Bad input is one line on stderr and exit code 2.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_data import DataError, command_of, load_progress, read_plan, run_started, write_json  # noqa: E402

STAGES = ("phase1", "phase2", "pretrain")


def kind_of(name):
    """'phase1' -> 'phase1'; 'buttons/ir2l/seed3' -> 'ir2l'."""
    parts = name.split("/")
    return parts[1] if len(parts) == 3 else name


def seed_of(name):
    parts = name.split("/")
    return int(parts[2][len("seed"):]) if len(parts) == 3 and parts[2].startswith("seed") else None


def state_of(root, name):
    """('finished' | 'part-way' | 'not started', updates done, seconds of each recorded update)."""
    d = os.path.join(root, name)
    if not run_started(d):
        return "not started", 0, np.zeros(0)
    seconds = load_progress(d)["Time/Total"]
    finished = os.path.exists(os.path.join(d, "final_eval.json"))
    return ("finished" if finished else "part-way"), len(seconds), seconds


def cost(root):
    doc = read_plan(root)
    preset = doc.get("preset", "")
    runs = {
        name: {"updates": c["updates"], "samples": c["samples"], "kind": kind_of(name), "seed": seed_of(name)}
        for name, c in doc["runs"].items()
    }
    measured = {}  # kind -> every recorded update's seconds
    by_samples = {}  # samples per update -> every recorded update's seconds
    for name, r in runs.items():
        r["state"], r["done"], seconds = state_of(root, name)
        if len(seconds):
            measured.setdefault(r["kind"], []).extend(seconds)
            by_samples.setdefault(r["samples"], []).extend(seconds)
    kinds = {}
    for r in runs.values():
        empty = {"runs": 0, "finished": 0, "part-way": 0, "not started": 0, "updates_left": 0}
        k = kinds.setdefault(r["kind"], dict(empty, samples_per_update=r["samples"]))
        k["runs"] += 1
        k[r["state"]] += 1
        k["updates_left"] += r["updates"] - r["done"]
    for kind, k in kinds.items():
        if kind in measured:
            k["seconds_per_update"], k["measured"] = float(np.median(measured[kind])), f"{len(measured[kind])} updates"
        elif k["samples_per_update"] in by_samples:
            pool = by_samples[k["samples_per_update"]]
            k["seconds_per_update"] = float(np.median(pool))
            k["measured"] = f"not yet: as the {len(pool)} updates of other {k['samples_per_update']:,}-sample runs"
        else:
            k["seconds_per_update"], k["measured"] = None, "not yet, nor any run of its size"
        s = k["seconds_per_update"]
        k["hours_left"] = None if s is None else k["updates_left"] * s / 3600
    for r in runs.values():
        s = kinds[r["kind"]]["seconds_per_update"]
        r["hours_left"] = None if s is None else (r["updates"] - r["done"]) * s / 3600

    def hours(names):
        h = [runs[n]["hours_left"] for n in names]
        return None if None in h else float(sum(h))

    seeds = sorted({r["seed"] for r in runs.values() if r["seed"] is not None})
    return {
        "preset": preset,
        "runs": len(runs),
        "states": {s: sum(r["state"] == s for r in runs.values()) for s in ("finished", "part-way", "not started")},
        "part_way": {n: f"{r['done']} of {r['updates']}" for n, r in sorted(runs.items()) if r["state"] == "part-way"},
        "samples_left": int(sum((r["updates"] - r["done"]) * r["samples"] for r in runs.values())),
        "kinds": kinds,
        "hours_left": hours(runs),
        "hours_left_stages": hours([n for n in runs if runs[n]["kind"] in STAGES]),
        "hours_left_per_seed": {s: hours([n for n in runs if runs[n]["seed"] == s]) for s in seeds},
    }


def h(v):
    return "?" if v is None else f"{v:,.1f}"


def seed_groups(per_seed):
    """{1: 35.6, 2: 36.0, 3: 36.0} -> ['seed 1 35.6 h', 'seeds 2-3 36.0 h each'] (runs of equal hours)."""
    groups = []
    for s, v in per_seed.items():
        if groups and groups[-1][2] == h(v) and groups[-1][1] == s - 1:
            groups[-1][1] = s
        else:
            groups.append([s, s, h(v)])
    return [f"seed {a} {v} h" if a == b else f"seeds {a}-{b} {v} h each" for a, b, v in groups]


def table(c, root):
    st = c["states"]
    lines = [
        f"{root} ({c['preset']}): {c['runs']} runs: {st['finished']} finished, {st['part-way']} part-way, "
        f"{st['not started']} not started"
    ]
    lines += [f"  part-way: {n} ({v} updates)" for n, v in c["part_way"].items()]
    lines += [
        "| kind | runs | finished | part-way | not started | samples / update | s / update | measured | hours left |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    order = [k for k in STAGES if k in c["kinds"]] + [k for k in c["kinds"] if k not in STAGES]
    for kind in order:
        k = c["kinds"][kind]
        s = "?" if k["seconds_per_update"] is None else f"{k['seconds_per_update']:.1f}"
        lines.append(
            f"| {kind} | {k['runs']} | {k['finished']} | {k['part-way']} | {k['not started']} | "
            f"{k['samples_per_update']:,} | {s} | {k['measured']} | {h(k['hours_left'])} |"
        )
    per_seed = "; ".join(seed_groups(c["hours_left_per_seed"]))
    lines.append(
        f"left: {c['samples_left']:.3g} samples, {h(c['hours_left'])} h at these speeds "
        f"(the stages {h(c['hours_left_stages'])} h; {per_seed})"
    )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="a pipeline folder (ir2l pipeline --out DIR), finished or not")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --json file")
    a = ap.parse_args(argv)
    try:
        if a.json and os.path.exists(a.json) and not a.overwrite:
            raise DataError(f"{a.json}: exists (pass --overwrite to replace it)")
        c = cost(a.dir)
        print(table(c, a.dir))
        if a.json:
            write_json(a.json, dict(command=command_of(__file__, argv), **c))
            print(f"wrote {a.json}", file=sys.stderr)  # stdout: the table alone
    except DataError as e:
        print(f"pipeline_cost.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
