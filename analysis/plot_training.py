#!/usr/bin/python3
"""Training curves of a pipeline's transfer runs (the paper's fig_buttons_training_reward and
fig_push_training_reward): per method, the evaluation reward after each update (one deterministic
episode, raw task reward), the training collisions of each update's rollout (Σ h over its samples)
and their running total; median over the seeds with the 25-75 % band. With --in-progress, a folder
that is still running or was stopped: its started runs, cut to the shortest one per method, the
legend saying how far they are.

    /usr/bin/python3 analysis/plot_training.py DIR --target push --out push_training.png
    /usr/bin/python3 analysis/plot_training.py DIR --target buttons --in-progress --out buttons_training.png
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_style import COLORS, LABELS, TASK_TITLES, plt, save, target_plot_main  # noqa: E402
from run_data import load_progress  # noqa: E402

PANELS = (
    ("Metrics/EvalRet", "Evaluation reward", "task reward per episode"),
    ("Metrics/TrainCollisions", "Training collisions per update", "hazard steps per update"),
    ("Metrics/CumCollisions", "Cumulative training collisions", "hazard steps"),
)


def seed_curves(pipe, target, method, column):
    """[seeds, updates] of one column (runs cut to the shortest one); None when no run has it."""
    curves = []
    for _, run in pipe.runs(target, method):
        if not os.path.isdir(run):
            continue
        curves.append(load_progress(run)[column])
    if not curves:
        return None
    n = min(len(c) for c in curves)
    return np.stack([c[:n] for c in curves])


def progress_note(pipe, target, method, updates):
    """', 140 of 300 updates' where a method's runs are short of their plan (in progress), else ''."""
    planned = {pipe.planned_updates(target, method, s) for s, _ in pipe.runs(target, method)} - {None}
    if not planned or updates >= max(planned):
        return ""
    return f", {updates} of {max(planned)} updates"


def plot_target(pipe, target, out_path):
    methods = pipe.methods[target]
    fig, axes = plt.subplots(1, len(PANELS), figsize=(13, 4.0))
    samples = None
    for method in methods:
        for ax, (column, title, ylabel) in zip(axes, PANELS):
            c = seed_curves(pipe, target, method, column)
            if c is None:
                continue
            x = np.arange(1, c.shape[1] + 1)
            q25, med, q75 = np.percentile(c, [25, 50, 75], axis=0)
            color = COLORS.get(method, "gray")
            label = f"{LABELS.get(method, method)} (n={c.shape[0]}{progress_note(pipe, target, method, c.shape[1])})"
            z = 3 if method == "ir2l" else 2  # IR²L on top: its curves often lie at 0
            ax.plot(x, med, color=color, lw=2, label=label, marker="o" if len(x) <= 12 else None, ms=4, zorder=z)
            ax.fill_between(x, q25, q75, color=color, alpha=0.2, lw=0)
            ax.set_title(title)
            ax.set_ylabel(ylabel)
        if samples is None:
            steps = seed_curves(pipe, target, method, "TotalEnvSteps")
            if steps is not None and steps.shape[1] > 0:
                samples = steps[0, 0]
    xlabel = "update" + (f" ({samples:,.0f} samples each)" if samples else "")
    for ax in axes:
        ax.set_xlabel(xlabel)
        ax.xaxis.get_major_locator().set_params(integer=True)
    for ax in axes[1:]:  # counts: from 0, with a margin so that a curve at 0 stays visible
        ax.set_ylim(bottom=-0.03 * max(1.0, ax.get_ylim()[1]))
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False, bbox_to_anchor=(0.5, -0.06))
    state = ", in progress" if pipe.in_progress else ""
    fig.suptitle(
        f"{TASK_TITLES.get(target, target)}: training (median over seeds, band: 25–75 %{state})", fontsize=13, y=1.02
    )
    fig.tight_layout()
    save(fig, out_path)


def main(argv=None):
    return target_plot_main("plot_training", __doc__.split("\n\n")[0], plot_target, argv, in_progress_flag=True)


if __name__ == "__main__":
    sys.exit(main())
