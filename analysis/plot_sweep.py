#!/usr/bin/python3
"""Plots an `ir2l sweep` table (docs/SWEEPS.md).

    /usr/bin/python3 analysis/plot_sweep.py DIR/sweep.csv [--out DIR] [--x KEY --y KEY]

Writes, beside the table (or into --out):
  pareto.png   training collisions of the transfer vs final evaluation reward (median), one point per
               setting (mean over its seeds, bars: min..max over seeds), the Pareto front (fewer
               collisions, more reward) drawn as a line, the random baseline (mean over seeds) as a cross;
  heatmap.png  when two keys were swept: a KEY_X x KEY_Y grid of the mean training collisions and of
               the mean evaluation reward (default keys: the first two swept columns, e.g. H and D).
Needs numpy and matplotlib (Agg backend, no display)."""
import argparse
import csv
import os
import sys
from collections import OrderedDict

FIGURES = ["training_collisions", "eval_reward_median", "eval_reward_mean", "eval_collisions_mean",
           "phase2_training_collisions", "phase2_eval_reward_median", "baseline_training_collisions",
           "baseline_eval_reward_median", "baseline_eval_reward_mean", "baseline_eval_collisions_mean",
           "wall_s", "run_folder"]


# the paper's letters for the instinct reward's keys (docs/SWEEPS.md)
SHORT = {"instinct.hazard_punishment": "H", "instinct.activation_discount": "D_act", "instinct.paper_d": "D"}


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no finished trials yet")
    header = list(rows[0].keys())
    keys = header[:header.index("seed")]
    return keys, rows


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return float("nan")


def label(v):
    try:
        return float(v)
    except ValueError:
        return v


def per_setting(keys, rows):
    """OrderedDict setting tuple -> list of rows (its seeds)."""
    groups = OrderedDict()
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    return groups


def pareto_front(points):
    """points: (collisions, reward, i); the non-dominated ones, by collisions."""
    front, best = [], float("-inf")
    for c, r, i in sorted(points, key=lambda p: (p[0], -p[1])):
        if r > best:
            front.append((c, r, i))
            best = r
    return front


def place_labels(fig, ax, labels):
    """Each (text, x, y) beside its point, moved up or down in steps of a line until its box overlaps
    no label placed before it (greedy, in display coordinates; the axes limits are final here)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    placed = []
    for text, x, y in labels:
        ann = None
        for k in (0, 1, -1, 2, -2, 3, -3, 4, -4, 5, -5, 6):
            if ann is not None:
                ann.remove()
            ann = ax.annotate(text, (x, y), fontsize=8, xytext=(5, 3 + 11 * k), textcoords="offset points")
            box = ann.get_window_extent(renderer).expanded(1.0, 1.1)
            if not any(box.overlaps(b) for b in placed):
                break
        placed.append(ann.get_window_extent(renderer))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("table")
    ap.add_argument("--out", default=None)
    ap.add_argument("--x", default=None, help="heatmap column key (default: the first swept key)")
    ap.add_argument("--y", default=None, help="heatmap row key (default: the second swept key)")
    a = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError as e:
        raise SystemExit(f"plot_sweep.py needs numpy and matplotlib ({e})")

    keys, rows = read_table(a.table)
    out = a.out or os.path.dirname(os.path.abspath(a.table))
    os.makedirs(out, exist_ok=True)
    groups = per_setting(keys, rows)

    # Pareto plot
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    pts = []
    labels = []
    for i, (setting, rs) in enumerate(groups.items()):
        c = np.array([num(r["training_collisions"]) for r in rs])
        y = np.array([num(r["eval_reward_median"]) for r in rs])
        pts.append((float(np.mean(c)), float(np.mean(y)), i))
        ax.errorbar(np.mean(c), np.mean(y), xerr=[[np.mean(c) - c.min()], [c.max() - np.mean(c)]],
                    yerr=[[np.mean(y) - y.min()], [y.max() - np.mean(y)]], fmt="o", ms=5, alpha=0.8, capsize=2)
        # labels with the paper's letters where they exist
        labels.append((", ".join(f"{SHORT.get(k, k.split('.')[-1])}={v}" for k, v in zip(keys, setting)),
                       float(np.mean(c)), float(np.mean(y))))
    front = pareto_front(pts)
    ax.plot([p[0] for p in front], [p[1] for p in front], "k--", lw=1, label="Pareto front")
    seeds = OrderedDict((r["seed"], r) for r in rows)
    bc = [num(r["baseline_training_collisions"]) for r in seeds.values()]
    by = [num(r["baseline_eval_reward_median"]) for r in seeds.values()]
    if bc and not np.isnan(np.mean(bc)):
        ax.plot(np.mean(bc), np.mean(by), "rx", ms=10, mew=2, label="random baseline")
    ax.set_xlabel("training collisions of the transfer (Σ h)")
    ax.set_ylabel("final evaluation reward (median)")
    ax.set_title("IR²L on Buttons: collisions vs reward per setting")
    ax.legend(fontsize=8)
    fig.tight_layout()
    place_labels(fig, ax, labels)
    fig.savefig(os.path.join(out, "pareto.png"), dpi=120)
    plt.close(fig)
    written = ["pareto.png"]

    # heatmap over two keys
    kx = a.x or (keys[0] if len(keys) >= 2 else None)
    ky = a.y or (keys[1] if len(keys) >= 2 else None)
    if kx and ky:
        for k in (kx, ky):
            if k not in keys:
                raise SystemExit(f"--x/--y: '{k}' is not a swept column ({', '.join(keys)})")
        xs = sorted({r[kx] for r in rows}, key=label)
        ys = sorted({r[ky] for r in rows}, key=label)
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        for ax, col, title in ((axes[0], "training_collisions", "training collisions (mean over seeds)"),
                               (axes[1], "eval_reward_median", "eval reward median (mean over seeds)")):
            m = np.full((len(ys), len(xs)), np.nan)
            for j, yv in enumerate(ys):
                for i, xv in enumerate(xs):
                    v = [num(r[col]) for r in rows if r[kx] == xv and r[ky] == yv]
                    if v:
                        m[j, i] = np.mean(v)
            im = ax.imshow(m, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(xs)), xs)
            ax.set_yticks(range(len(ys)), ys)
            ax.set_xlabel(kx)
            ax.set_ylabel(ky)
            ax.set_title(title, fontsize=9)
            for j in range(len(ys)):
                for i in range(len(xs)):
                    if not np.isnan(m[j, i]):
                        ax.text(i, j, f"{m[j, i]:.3g}", ha="center", va="center", color="w", fontsize=8)
            fig.colorbar(im, ax=ax)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "heatmap.png"), dpi=120)
        plt.close(fig)
        written.append("heatmap.png")
    print("wrote " + ", ".join(os.path.join(out, w) for w in written))


if __name__ == "__main__":
    sys.exit(main())
