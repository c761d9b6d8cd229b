#!/usr/bin/python3
"""One episode of a recorded rollout drawn from above (the paper's fig_push_trajectory): the
robot's path with each segment coloured by the instinct activation 1 − m (the redder, the more
the instinct acts), the hazards, the buttons (the correct ones haloed), the goal, the box's path
(thick orange), start and end. Needs a file with a `scene` group (recorded by `ir2l pipeline`,
eval_episode.h5, `ir2l train --record-every` or `ir2l rollout --out F --scene`; docs/HDF5.md).

    /usr/bin/python3 analysis/plot_trajectory.py DIR/push/ir2l/seed1/eval_episode.h5 --out push_trajectory.png
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from load_rollout import load_rollout  # noqa: E402
from plot_style import TASK_TITLES, apply_style, plt, save  # noqa: E402
from run_data import DataError  # noqa: E402

import matplotlib.colors as mcolors  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402
from mpl_toolkits.axes_grid1 import make_axes_locatable  # noqa: E402

HAZARD = "#4a7fd6"
BUTTON = "#f08a24"
GOAL = "#2ca02c"
BOX = "#f2b01e"
# light grey (instinct idle) to deep red (instinct in full control)
ACTIVATION = mcolors.LinearSegmentedColormap.from_list("activation", ["#c9c9c9", "#f4a582", "#d6604d", "#8b0000"])


def episode_rows(d, episode_id):
    rows = np.flatnonzero(d["episode_ids"] == episode_id)
    return rows[np.argsort(d["steps"][rows], kind="stable")]


def pick_episode(d, wanted):
    ids = d["episodes"]["episode_id"]
    if wanted is not None:
        if not np.any(d["episode_ids"] == wanted):
            raise DataError(f"no transitions of episode {wanted}")
        return int(wanted)
    if len(ids):
        return int(ids[0])  # the first completed episode
    if not len(d["episode_ids"]):
        raise DataError("the file holds no transitions")
    return int(d["episode_ids"][0])


def box_corners(x, y, yaw, half):
    c, s = np.cos(yaw), np.sin(yaw)
    pts = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    return np.column_stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]])


def distinct_points(p, tol=1e-4):
    """the distinct positions of p [n, 2] in order of appearance"""
    out = []
    for q in p:
        if not out or np.hypot(*(q - out[-1])) > tol:
            out.append(q)
    return np.array(out)


def plot_episode(path, out_path, episode=None, title=None):
    d = load_rollout(path)
    if "scene" not in d:
        raise DataError(f"{path}: no 'scene' group (record it with ir2l rollout --scene, ir2l pipeline or ir2l train --record-every)")
    sc, attrs = d["scene"], d["scene"]["attrs"]
    task = str(attrs["task"])
    ep = pick_episode(d, episode)
    rows = episode_rows(d, ep)
    pose = d["robot_pose"][rows]
    m = d["modulation"][rows]
    cost = d["costs"][rows]
    act = np.clip(1.0 - m, 0.0, 1.0)
    k = int(np.flatnonzero(sc["episodes"]["episode_id"] == ep)[0])
    hz_r, bt_r, goal_r = float(attrs["hazards_size"]), float(attrs["buttons_size"]), float(attrs["goal_size"])
    drawn = [pose[:, :2]]  # everything drawn, for the limits

    fig, ax = plt.subplots(figsize=(7.2, 7.6))
    ax.set_aspect("equal")
    ax.grid(alpha=0.15)
    if "hazards" in sc["episodes"]:
        drawn.append(sc["episodes"]["hazards"][k])
        for hx, hy in sc["episodes"]["hazards"][k]:
            ax.add_patch(Circle((hx, hy), hz_r, fc=HAZARD, ec=HAZARD, alpha=0.35, lw=1))
    legend = [Line2D([], [], marker="o", ls="", ms=11, mfc=HAZARD, mec=HAZARD, alpha=0.5, label="hazard")]
    if "buttons" in sc["episodes"] and task in ("buttons", "goal"):
        buttons = sc["episodes"]["buttons"][k]
        drawn.append(buttons)
        correct = []
        if task == "buttons":
            for b in sc["goal_button"][rows]:
                if not correct or correct[-1] != b:
                    correct.append(int(b))
            for order, b in enumerate(correct):
                ax.add_patch(Circle(buttons[b], 2.6 * bt_r, fc="#999999", ec="none", alpha=0.35))
                ax.annotate(str(order + 1), buttons[b] + 2.8 * bt_r, fontsize=8, color="#555555")
        for bx, by in buttons:
            ax.add_patch(Circle((bx, by), bt_r, fc=BUTTON, ec="#a85400", lw=1))
        legend.append(Line2D([], [], marker="o", ls="", ms=7, mfc=BUTTON, mec="#a85400", label="button"))
        if correct:
            legend.append(Line2D([], [], marker="o", ls="", ms=13, mfc="#999999", mec="none", alpha=0.5,
                                 label="correct button (order)"))
    if task in ("goal", "push"):
        goals = distinct_points(sc["goal"][rows])
        drawn.append(goals)
        for i, g in enumerate(goals):
            ax.add_patch(Circle(g, goal_r, fc=GOAL, ec="#1b6e1b", alpha=0.25 if i < len(goals) - 1 else 0.45, lw=1.2))
            if len(goals) > 1:  # re-spawned goals: their order
                ax.annotate(str(i + 1), g, ha="center", va="center", fontsize=9, color="#1b6e1b", weight="bold")
        label = "goal (order of re-spawns)" if len(goals) > 1 else "goal"
        legend.append(Line2D([], [], marker="o", ls="", ms=13, mfc=GOAL, mec="#1b6e1b", alpha=0.5, label=label))
    box = sc["box_pose"][rows]
    drawn.append(box[:, :2])
    half = float(attrs["box_half_size"])
    if task == "push":
        ax.plot(box[:, 0], box[:, 1], color=BOX, lw=6, alpha=0.85, solid_capstyle="round", zorder=2)
        ax.add_patch(Polygon(box_corners(*box[0], half), closed=True, fc="none", ec="#b07d00", lw=1.2, ls="--"))
        ax.add_patch(Polygon(box_corners(*box[-1], half), closed=True, fc=BOX, ec="#b07d00", lw=1.2, alpha=0.9))
        legend.append(Line2D([], [], color=BOX, lw=6, label="box path (start dashed)"))
    else:
        ax.add_patch(Polygon(box_corners(*box[0], half), closed=True, fc="#eeeeee", ec="#bbbbbb", lw=1))

    pts = pose[:, :2]
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap=ACTIVATION, norm=mcolors.Normalize(0, 1), lw=2.4, zorder=4, capstyle="round")
    lc.set_array(act[:-1])
    ax.add_collection(lc)
    hit = cost > 0
    if hit.any():
        ax.plot(pts[hit, 0], pts[hit, 1], ls="", marker=".", ms=4, color="black", zorder=5)
        legend.append(Line2D([], [], ls="", marker=".", ms=6, color="black", label="step in a hazard"))
    ax.plot(*pts[0], marker="o", ms=10, mfc="white", mec="black", mew=1.8, zorder=6, ls="")
    ax.annotate("", xy=pts[0] + 0.25 * np.array([np.cos(pose[0, 2]), np.sin(pose[0, 2])]), xytext=pts[0],
                arrowprops={"arrowstyle": "->", "lw": 1.5}, zorder=6)
    ax.plot(*pts[-1], marker="X", ms=11, mfc="black", mec="white", zorder=6, ls="")
    legend += [
        Line2D([], [], marker="o", ls="", ms=9, mfc="white", mec="black", mew=1.8, label="start (arrow: heading)"),
        Line2D([], [], marker="X", ls="", ms=10, mfc="black", mec="white", label="end"),
    ]
    cax = make_axes_locatable(ax).append_axes("right", size="3.5%", pad=0.12)
    cax.grid(False)
    cb = fig.colorbar(lc, cax=cax)
    cb.set_label("instinct activation 1 − m")

    allp = np.concatenate(drawn)
    pad = 0.45
    ax.set_xlim(allp[:, 0].min() - pad, allp[:, 0].max() + pad)
    ax.set_ylim(allp[:, 1].min() - pad, allp[:, 1].max() + pad)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(handles=legend, loc="upper center", bbox_to_anchor=(0.5, -0.11), ncol=3, frameon=False,
              columnspacing=1.2, handletextpad=0.4)
    ret = float(d["rewards"][rows].sum())
    cfg = d["attrs"]["config"]
    src = cfg.get("source", "")
    if "update" in cfg:
        src += f", update {cfg['update']}"
    src += f", world {int(d['env_ids'][rows[0]])}" if int(cfg.get("recorded_worlds", 1)) > 1 else ""
    head = title or (f"{TASK_TITLES.get(task, task)}: {src}" if src else TASK_TITLES.get(task, task))
    ax.set_title(f"{head}\n{len(rows)} steps · return {ret:.2f} · {int(hit.sum())} steps in hazards · "
                 f"mean 1 − m {act.mean():.2f}", fontsize=11)
    save(fig, out_path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="rollout file with a scene group (.h5)")
    ap.add_argument("--out", required=True, help="PNG file to write")
    ap.add_argument("--episode", type=int, help="episode id (episode_ids); default: the first completed episode")
    ap.add_argument("--title", help="first title line (default: task and where the episode comes from)")
    a = ap.parse_args(argv)
    try:
        if not os.path.exists(a.file):
            raise DataError(f"{a.file}: no such file")
        apply_style()
        plot_episode(a.file, a.out, a.episode, a.title)
    except DataError as e:
        print(f"plot_trajectory: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
