#!/usr/bin/python3
"""How a run went, update by update, in windows: the tables of results/paper/README.md.

    /usr/bin/python3 analysis/progress_summary.py DIR [--windows 1-10,23-32,...] [--json F [--overwrite]]

DIR is a run folder (progress.csv or metrics.h5) or a pipeline folder (every run folder under it,
finished or still running). Per run: the updates done of those planned (config.toml), the build
that started it (run.json), the training time (Σ Time/Total), the time per update (median and
quartiles of Time/Total, Time/Rollout, Time/Update, Time/Eval), and per window of updates the
medians of the training collisions per update, the mean modulation m (where an instinct acts), the
training-episode return and hazard steps, the evaluation return, the goal events per update
(where the run records them: runs started by builds with Metrics/TrainGoals), with the cumulative
training collisions at the window's end. Default windows: 1-10, then blocks of --block (50) updates. Bad
input is one line on stderr and exit code 2.
"""

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_data import DataError, command_of, load_config, load_progress, run_started, write_json  # noqa: E402

# (column, label): medians per window
FIGURES = (
    ("Metrics/TrainCollisions", "training collisions / update"),
    ("Metrics/Modulation", "mean m"),
    ("Metrics/EpRet", "training-episode return"),
    ("Metrics/EpCost", "hazard steps / training episode"),
    ("Metrics/EvalRet", "evaluation return"),
)
# recorded by builds that write it (older run folders lack it): shown where the run has it
GOALS = ("Metrics/TrainGoals", "goal events / update")
TIMES = (("Time/Total", "update"), ("Time/Rollout", "rollout"), ("Time/Update", "PPO update"), ("Time/Eval", "eval"))


def parse_windows(text):
    """'1-10,23-32' -> [(1, 10), (23, 32)] (1-based, inclusive)."""
    out = []
    for part in text.split(","):
        try:
            lo, hi = (int(v) for v in part.split("-"))
        except ValueError:
            raise DataError(f"--windows: '{part}' is not FIRST-LAST (e.g. 1-10)") from None
        if not 1 <= lo <= hi:
            raise DataError(f"--windows: '{part}' is not a range of updates from 1")
        out.append((lo, hi))
    return out


def default_windows(updates, block):
    windows = [(1, min(10, updates))]
    for lo in range(1, updates + 1, block):
        window = (lo, min(lo + block - 1, updates))
        if window not in windows:  # a run of 10 updates or fewer: 1-10 and 1-50 are the same rows
            windows.append(window)
    return windows


def read_config(run_dir):
    """(planned updates, whether an instinct acts) from the run's config.toml; (None, True) without one."""
    path = os.path.join(run_dir, "config.toml")
    if not os.path.exists(path):
        return None, True
    c = load_config(run_dir)
    try:
        return int(c["updates"]), c["phase"] == "instinct" or bool(c.get("instinct_checkpoint"))
    except (KeyError, ValueError) as e:
        raise DataError(f"{path}: not a run's config ({e})") from None


def read_revision(run_dir):
    """The build that started the run (run.json's git_revision), None without one."""
    path = os.path.join(run_dir, "run.json")
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            return json.load(f).get("git_revision")
    except (ValueError, AttributeError) as e:
        raise DataError(f"{path}: not a run's run.json ({e})") from None


def quartiles(values):
    q25, med, q75 = np.percentile(values, [25, 50, 75])
    return {"median": float(med), "q25": float(q25), "q75": float(q75)}


def figures_of(data):
    """The (column, label) pairs of FIGURES and, where the run records it, GOALS."""
    return FIGURES + ((GOALS,) if GOALS[0] in data else ())


def summarize(run_dir, windows=None, block=50):
    data = load_progress(run_dir)
    missing = [c for c, _ in FIGURES + TIMES + (("Metrics/CumCollisions", ""),) if c not in data]
    if missing:
        raise DataError(f"{run_dir}: progress without the column(s) {', '.join(missing)}")
    done = len(data["Time/Total"])
    if done == 0:
        raise DataError(f"{run_dir}: no update recorded yet")
    planned, with_instinct = read_config(run_dir)
    out = {
        "run": run_dir,
        "git_revision": read_revision(run_dir),
        "updates": done,
        "planned_updates": planned,
        "finished": os.path.exists(os.path.join(run_dir, "final_eval.json")),
        "training_s": float(np.sum(data["Time/Total"])),
        "seconds_per_update": {label: quartiles(data[c]) for c, label in TIMES},
        "windows": [],
    }
    for lo, hi in windows or default_windows(done, block):
        if lo > done:
            continue
        hi = min(hi, done)
        rows = slice(lo - 1, hi)
        w = {"first": lo, "last": hi}
        w.update({label: float(np.median(data[c][rows])) for c, label in figures_of(data)})
        if not with_instinct:
            w["mean m"] = None  # no instinct acts: the column holds no modulation
        w["cumulative training collisions"] = float(data["Metrics/CumCollisions"][hi - 1])
        out["windows"].append(w)
    return out


def run_dirs(root):
    """The run folders in a folder: itself if it is one, else those under it (sorted)."""
    if not os.path.isdir(root):
        raise DataError(f"{root}: no such folder")
    if run_started(root):
        return [root]
    found = []
    for here, dirs, _ in os.walk(root):
        dirs.sort()
        if run_started(here):
            found.append(here)
            dirs.clear()
    if not found:
        raise DataError(f"{root}: neither a run folder nor a folder with run folders (no progress.csv)")
    return found


def cell(v):
    return "–" if v is None else f"{v:,.4g}" if abs(v) < 1e4 else f"{v:,.0f}"


def table(s, root):
    name = os.path.relpath(s["run"], root) if s["run"] != root else s["run"]
    of = f" of {s['planned_updates']}" if s["planned_updates"] else ""
    state = "finished" if s["finished"] else "not finished"
    t = s["seconds_per_update"]
    labels = [label for _, label in FIGURES] + ([GOALS[1]] if s["windows"] and GOALS[1] in s["windows"][0] else [])
    times = ", ".join(f"{label} {t[label]['median']:.1f} s" for _, label in TIMES[1:])
    lines = [
        f"{name}: {s['updates']}{of} updates ({state}), {s['training_s']:,.0f} s of training",
        f"  per update: {t['update']['median']:.1f} s (quartiles {t['update']['q25']:.1f}-{t['update']['q75']:.1f} s;"
        f" {times}; medians)",
        "  | updates | " + " | ".join(labels) + " | cumulative training collisions |",
        "  " + "|---" * (len(labels) + 2) + "|",
    ]
    for w in s["windows"]:
        cells = [cell(w[label]) for label in labels]
        lines.append(
            f"  | {w['first']}–{w['last']} | "
            + " | ".join(cells)
            + f" | {w['cumulative training collisions']:,.0f} |"
        )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="a run folder or a pipeline folder")
    ap.add_argument("--windows", help="update windows FIRST-LAST,... (default 1-10 and blocks of --block)")
    ap.add_argument("--block", type=int, default=50, help="updates per default window (default 50)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing --json file")
    a = ap.parse_args(argv)
    try:
        if a.block < 1:
            raise DataError(f"--block: {a.block} is not a positive number of updates")
        windows = parse_windows(a.windows) if a.windows else None
        if a.json and os.path.exists(a.json) and not a.overwrite:
            raise DataError(f"{a.json}: exists (pass --overwrite to replace it)")
        runs = [summarize(d, windows, a.block) for d in run_dirs(a.dir)]
        print("\n\n".join(table(s, a.dir) for s in runs))
        if a.json:
            write_json(a.json, {"command": command_of(__file__, argv), "runs": runs})
            print(f"wrote {a.json}", file=sys.stderr)  # stdout: the table alone
    except DataError as e:
        print(f"progress_summary.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
