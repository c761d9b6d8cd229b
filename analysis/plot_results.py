#!/usr/bin/python3
"""Final results of a pipeline's transfer runs (the paper's fig_button_results and
fig_push_results): box plots per method of (a) the final evaluation reward (every final
evaluation episode of every seed: raw task reward, hazards not counted) and (b) the cumulative
training collisions of each seed's run (Σ h over all training samples); the points are the data.

    /usr/bin/python3 analysis/plot_results.py DIR --target buttons --out buttons_results.png
    /usr/bin/python3 analysis/plot_results.py DIR --target buttons --in-progress --out F.png

With --in-progress, a folder still running or stopped: the runs that have finished so far (those
with a final_eval.json); the methods without one are left out.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_style import COLORS, LABELS, TASK_TITLES, plt, save, target_plot_main  # noqa: E402
from run_data import DataError, load_final_eval  # noqa: E402


def gather(pipe, target):
    """{method: (eval returns of all episodes of all seeds, training collisions per seed)}; in
    progress, of the finished runs only."""
    out = {}
    for method in pipe.methods[target]:
        rets, coll = [], []
        for _, run in pipe.runs(target, method):
            finished = os.path.exists(os.path.join(run, "final_eval.json"))
            if not os.path.isdir(run) or (pipe.in_progress and not finished):
                continue
            fe = load_final_eval(run)
            rets.extend(fe["returns"])
            coll.append(fe["training_collisions"])
        if coll:
            out[method] = (np.asarray(rets, dtype=float), np.asarray(coll, dtype=float))
    return out


def boxes(ax, data, methods, rng):
    pos = np.arange(1, len(methods) + 1)
    bp = ax.boxplot(
        [data[m] for m in methods],
        positions=pos,
        widths=0.55,
        patch_artist=True,
        showfliers=False,
        medianprops={"color": "black", "lw": 2},
    )
    for patch, m in zip(bp["boxes"], methods):
        patch.set_facecolor(COLORS.get(m, "gray"))
        patch.set_alpha(0.45)
    for p, m in zip(pos, methods):
        v = data[m]
        ax.scatter(p + rng.uniform(-0.17, 0.17, len(v)), v, s=14, color=COLORS.get(m, "gray"), alpha=0.8, zorder=3, lw=0)
        med = np.median(v) if len(v) else np.nan
        ax.annotate(f"median {med:.0f}" if abs(med) >= 100 else f"median {med:.3g}", (p, 1.0), xycoords=("data", "axes fraction"), ha="center", va="bottom",
                    fontsize=9)
    ax.set_xticks(pos)
    ax.set_xticklabels([LABELS.get(m, m).replace(" baseline", "\nbaseline") for m in methods])
    ax.grid(axis="x", visible=False)


def plot_target(pipe, target, out_path):
    data = gather(pipe, target)
    methods = [m for m in pipe.methods[target] if m in data]
    if not methods:
        raise DataError(f"{pipe.root}: no finished run of target '{target}'")
    rng = np.random.default_rng(0)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    boxes(a, {m: data[m][0] for m in methods}, methods, rng)
    n_eps = {m: len(data[m][0]) for m in methods}
    a.set_title(f"(a) Final evaluation reward ({max(n_eps.values())} episodes per method)", pad=18)
    a.set_ylabel("task reward per episode")
    boxes(b, {m: data[m][1] for m in methods}, methods, rng)
    n_runs = max(len(data[m][1]) for m in methods)
    runs = "1 run" if n_runs == 1 else f"{n_runs} runs"
    b.set_title(f"(b) Cumulative training collisions ({runs} per method)", pad=18)
    b.set_ylabel("hazard steps during training")
    b.set_ylim(bottom=0)
    so_far = ", finished runs so far" if pipe.in_progress else ""
    fig.suptitle(f"{TASK_TITLES.get(target, target)}: final results{so_far}", fontsize=13, y=1.03)
    fig.tight_layout()
    save(fig, out_path)


def main(argv=None):
    return target_plot_main("plot_results", __doc__.split("\n\n")[0], plot_target, argv, in_progress_flag=True)


if __name__ == "__main__":
    sys.exit(main())
