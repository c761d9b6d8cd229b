#!/usr/bin/python3
"""Two finished pipeline folders of the same preset and seeds side by side (e.g. precision fp32 against
bf16): the training curves of every stage overlaid (Phase 1, Phase 2, the IR²L transfers; median over
seeds with the 25-75 % band for the transfers), and per target and method the final figures of both
with their spread over seeds and a two-sided Mann-Whitney U test of one against the other.

    /usr/bin/python3 analysis/plot_parity.py A_DIR B_DIR --labels fp32,bf16 --out parity.png \
        [--json parity.json] [--markdown]

A figure "agrees" when each folder's median lies within the other's interquartile range.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_methods import DataError, load_runs, mann_whitney_u, summary_of  # noqa: E402
from plot_style import TASK_TITLES, plt, save  # noqa: E402
from run_data import DataError as RunDataError  # noqa: E402
from run_data import load_progress, write_json  # noqa: E402

STAGE_PANELS = (
    ("phase1", "Metrics/EvalRet", "Phase 1: evaluation reward"),
    ("phase1", "Loss/Loss_total", "Phase 1: PPO loss"),
    ("phase2", "Metrics/TrainReward", "Phase 2: instinct reward per update"),
    ("phase2", "Metrics/Modulation", "Phase 2: mean modulation m"),
)
TRANSFER_PANELS = (
    ("Metrics/EvalRet", "evaluation reward"),
    ("Metrics/CumCollisions", "cumulative training collisions"),
)


def stage_curve(root, stage, column):
    run = os.path.join(root, stage)
    try:
        p = load_progress(run)
    except (DataError, RunDataError):  # a folder without this stage (e.g. transfer runs alone)
        return None
    return p.get(column)


def transfer_curves(root, target, method, column):
    d = os.path.join(root, target, method)
    if not os.path.isdir(d):
        return None
    curves = []
    for name in sorted(os.listdir(d)):
        try:
            p = load_progress(os.path.join(d, name))
        except (DataError, RunDataError):
            continue
        if column in p:
            curves.append(p[column])
    if not curves:
        return None
    n = min(len(c) for c in curves)
    return np.array([c[:n] for c in curves])


def agree(a, b):
    return bool(b["q25"] <= a["median"] <= b["q75"] and a["q25"] <= b["median"] <= a["q75"])


def compare_folders(a_root, b_root):
    ra, rb = load_runs(a_root), load_runs(b_root)
    out = {}
    for target in sorted(set(ra) & set(rb)):
        for method in sorted(set(ra[target]) & set(rb[target])):
            seeds = sorted(set(ra[target][method]) & set(rb[target][method]))
            if not seeds:
                continue
            entry = {"seeds": seeds}
            for i, figure in enumerate(("training_collisions", "eval_reward")):
                xa = [ra[target][method][s][i] for s in seeds]
                xb = [rb[target][method][s][i] for s in seeds]
                sa, sb = summary_of(xa), summary_of(xb)
                entry[figure] = {"a": sa, "b": sb, "test": mann_whitney_u(xa, xb), "agree": agree(sa, sb)}
            out.setdefault(target, {})[method] = entry
    return out


def draw(a_root, b_root, labels, path):
    targets = [t for t in ("buttons", "push") if os.path.isdir(os.path.join(a_root, t))]
    rows = 1 + len(targets)
    fig, axes = plt.subplots(rows, 4, figsize=(16, 3.4 * rows), squeeze=False)
    colors = ("#1f77b4", "#d62728")
    for j, (stage, column, title) in enumerate(STAGE_PANELS):
        ax = axes[0][j]
        for root, label, c in zip((a_root, b_root), labels, colors):
            y = stage_curve(root, stage, column)
            if y is not None:
                ax.plot(np.arange(1, len(y) + 1), y, color=c, label=label, lw=1.2)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("update")
    axes[0][0].legend(fontsize=8)
    for i, target in enumerate(targets, start=1):
        for j, method in enumerate(("ir2l", "random")):
            for k, (column, what) in enumerate(TRANSFER_PANELS):
                ax = axes[i][2 * j + k]
                for root, label, c in zip((a_root, b_root), labels, colors):
                    cur = transfer_curves(root, target, method, column)
                    if cur is None:
                        continue
                    x = np.arange(1, cur.shape[1] + 1)
                    q25, med, q75 = np.quantile(cur, [0.25, 0.5, 0.75], axis=0)
                    ax.plot(x, med, color=c, label=label, lw=1.2)
                    ax.fill_between(x, q25, q75, color=c, alpha=0.2, lw=0)
                ax.set_title(f"{TASK_TITLES.get(target, target)}, {method}: {what}", fontsize=9)
                ax.set_xlabel("update")
    for ax in axes.flat:  # a panel neither folder has data for (e.g. stages of transfer-only folders)
        if not ax.lines:
            ax.set_visible(False)
    shown = [ax for ax in axes.flat if ax.get_visible()]
    if shown and not axes[0][0].get_visible():
        shown[0].legend(fontsize=8)
    fig.suptitle(f"{labels[0]} against {labels[1]} (median over seeds, 25-75 % band)", fontsize=11)
    fig.tight_layout()
    save(fig, path)


def markdown(stats, labels):
    lines = [
        f"| target | method | figure | {labels[0]} median [IQR] | {labels[1]} median [IQR] | p (MWU) | agree |",
        "|---|---|---|---|---|---|---|",
    ]
    for target, methods in stats.items():
        for method, e in methods.items():
            for figure in ("training_collisions", "eval_reward"):
                f = e[figure]
                a, b = f["a"], f["b"]
                lines.append(
                    f"| {target} | {method} | {figure} | {a['median']:.4g} [{a['q25']:.4g}, {a['q75']:.4g}] | "
                    f"{b['median']:.4g} [{b['q25']:.4g}, {b['q75']:.4g}] | {f['test']['p_value']:.3g} | "
                    f"{'yes' if f['agree'] else 'no'} |"
                )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="first pipeline folder")
    ap.add_argument("b", help="second pipeline folder")
    ap.add_argument("--labels", default="A,B", help="two comma-separated labels (default A,B)")
    ap.add_argument("--out", help="PNG of the overlaid curves")
    ap.add_argument("--json", help="write the comparison as JSON")
    ap.add_argument("--markdown", action="store_true", help="print the comparison as a Markdown table")
    args = ap.parse_args(argv)
    labels = args.labels.split(",")
    if len(labels) != 2:
        print(f"--labels: need two labels, got '{args.labels}'", file=sys.stderr)
        return 2
    for d in (args.a, args.b):
        if not os.path.isdir(d):
            print(f"{d}: not a folder", file=sys.stderr)
            return 2
    try:
        stats = compare_folders(args.a, args.b)
        if args.out:
            draw(args.a, args.b, labels, args.out)
    except DataError as e:
        print(str(e), file=sys.stderr)
        return 2
    if not stats:
        print(f"{args.a}, {args.b}: no finished transfer runs in common", file=sys.stderr)
        return 2
    if args.json:
        write_json(args.json, {"labels": labels, "a": args.a, "b": args.b, "comparison": stats})
    if args.markdown or not args.json:
        print(markdown(stats, labels))
    return 0


if __name__ == "__main__":
    sys.exit(main())
