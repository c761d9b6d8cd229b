#!/usr/bin/python3
"""Learning curves of a pipeline's stages (Phase 1, Phase 2, pretraining), finished or still running:
per stage, the evaluation return and hazard cost after each update (one deterministic episode) and
the training collisions of each update's rollout, each with its running median over 25 updates.
Works on a folder that holds only some stages (e.g. a paper-scale run in pieces; no summary.json
needed).

    /usr/bin/python3 analysis/plot_stages.py DIR --out stages.png
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_style import apply_style, plt, save  # noqa: E402
from run_data import DataError, load_progress  # noqa: E402

STAGES = (
    ("phase1", "Phase 1: policy on Task Goal"),
    ("phase2", "Phase 2: instinct, frozen Phase-1 policy"),
    ("pretrain", "Pretraining: policy, random buttons, r − h"),
)
PANELS = (
    ("Metrics/EvalRet", "evaluation return", "per episode"),
    ("Metrics/EvalCost", "evaluation hazard steps", "per episode"),
    ("Metrics/TrainCollisions", "training collisions", "per update"),
)
WINDOW = 25


def running_median(y, window=WINDOW):
    """Median of the last `window` values at each update (fewer at the start)."""
    return np.array([np.median(y[max(0, i - window + 1) : i + 1]) for i in range(len(y))])


def plot_stages(root, out):
    stages = [(name, title) for name, title in STAGES if os.path.isdir(os.path.join(root, name))]
    if not stages:
        raise DataError(f"{root}: no stage folder (phase1, phase2, pretrain)")
    fig = plt.figure(figsize=(4.2 * len(PANELS), 3.1 * len(stages)), layout="constrained")
    rows = fig.subfigures(len(stages), 1, squeeze=False)[:, 0]
    for sub, (name, title) in zip(rows, stages):
        run = os.path.join(root, name)
        data = load_progress(run)
        updates = data["Train/Epoch"]
        done = os.path.exists(os.path.join(run, "final_eval.json"))
        sub.suptitle(f"{title} ({len(updates)} updates{'' if done else ', running'})", fontweight="bold")
        axes = sub.subplots(1, len(PANELS))
        for ax, (column, label, unit) in zip(axes, PANELS):
            y = data[column]
            ax.plot(updates, y, color="#9bb7d9", linewidth=0.8, label="each update")
            ax.plot(updates, running_median(y), color="#1f5fa8", linewidth=1.8, label=f"median of {WINDOW}")
            ax.set_xlabel("update")
            ax.set_ylabel(unit)
            ax.set_title(label, fontsize=11)
        if sub is rows[0]:
            axes[0].legend(loc="lower right", fontsize=9)
    save(fig, out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="pipeline output folder (ir2l pipeline --out DIR)")
    ap.add_argument("--out", required=True, help="PNG file to write")
    a = ap.parse_args(argv)
    try:
        apply_style()
        plot_stages(a.dir, a.out)
    except (DataError, KeyError, OSError) as e:
        print(f"plot_stages.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
