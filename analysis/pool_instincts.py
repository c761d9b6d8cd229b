#!/usr/bin/python3
"""Transfer results over several instincts: pipeline folders of different stage seeds, pooled.

    pool_instincts.py --arm LABEL=METHOD:DIR[,DIR...] ... [--json FILE] [--plot FILE.png]
                      [--permutations 20000] [--overwrite]

An arm is one method's transfer runs (METHOD: ir2l, random, pretrained, lagrangian) in one or more
pipeline folders, one folder per stage seed (its own Phase-1 policy, instinct and pre-trained
policy): e.g. `ir2l-k0.1=ir2l:/runs/s1,/runs/s2,/runs/s3`. Every IR²L arm is compared, per target,
with every other arm that is not IR²L, over the runs pooled across folders:
  * medians with interquartile ranges of the cumulative training collisions and of the final
    evaluation reward (each run's mean over its final evaluation episodes);
  * the two-sided Mann–Whitney U test (exact, ties by mid-ranks; compare_methods.py) and Cliff's
    delta (> 0: IR²L's values are larger);
  * a stratified permutation test that permutes the labels only within each folder pair (the i-th
    folder of one arm with the i-th of the other: runs that share a stage seed), statistic the sum
    of the within-stratum rank sums, two-sided, Monte Carlo with a fixed generator seed
    (deterministic); needs both arms to have the same number of folders;
  * the per-folder medians (one per instinct), the spread a single instinct cannot show.
Writes the figures as JSON (FILE, kept unless --overwrite) and, with --plot, one figure: per target
the runs' training collisions and evaluation reward per arm, coloured by folder. Needs numpy (and
matplotlib for --plot). Bad input: one line on stderr, exit code 2.
"""

import argparse
import os
import re
import sys

import numpy as np

from compare_methods import DataError, mann_whitney_u, seed_figures, summary_of
from run_data import write_json

TARGETS = ("buttons", "push")
METHODS = ("ir2l", "random", "pretrained", "lagrangian")
FIGURES = ("training_collisions", "eval_reward")


def parse_arm(text):
    label, eq, rest = text.partition("=")
    method, colon, dirs = rest.partition(":")
    if not eq or not colon or not label or not dirs:
        raise DataError(f"--arm '{text}': expected LABEL=METHOD:DIR[,DIR...]")
    if method not in METHODS:
        raise DataError(f"--arm '{text}': method '{method}' is not one of {', '.join(METHODS)}")
    folders = dirs.split(",")
    for d in folders:
        if not os.path.isdir(d):
            raise DataError(f"--arm '{text}': {d}: no such folder")
    return {"label": label, "method": method, "folders": folders}


def arm_runs(arm, target):
    """[[(seed, collisions, reward), ...] per folder] of the arm's finished runs on target."""
    out = []
    for d in arm["folders"]:
        base = os.path.join(d, target, arm["method"])
        runs = []
        if os.path.isdir(base):
            for name in sorted(os.listdir(base), key=lambda s: (len(s), s)):
                m = re.fullmatch(r"seed(\d+)", name)
                if m and os.path.exists(os.path.join(base, name, "final_eval.json")):
                    runs.append((int(m.group(1)),) + seed_figures(os.path.join(base, name)))
        out.append(runs)
    return out


def ranks(v):
    """Mid-ranks (1-based) of v."""
    v = np.asarray(v, dtype=float)
    order = np.argsort(v, kind="stable")
    r = np.empty(len(v))
    i = 0
    while i < len(v):
        j = i
        while j < len(v) and v[order[j]] == v[order[i]]:
            j += 1
        r[order[i:j]] = (i + 1 + j) / 2.0
        i = j
    return r


def stratified_permutation(strata_a, strata_b, permutations, seed=20261222):
    """Two-sided p of the sum over strata of A's within-stratum rank sum (labels permuted per stratum)."""
    rng = np.random.default_rng(seed)
    obs, expect, pieces = 0.0, 0.0, []
    for a, b in zip(strata_a, strata_b):
        if len(a) == 0 or len(b) == 0:
            continue
        r = ranks(np.concatenate([a, b]))
        obs += r[: len(a)].sum()
        expect += len(a) * (len(r) + 1) / 2.0
        pieces.append((r, len(a)))
    if not pieces:
        return 1.0
    dev = abs(obs - expect)
    total = np.zeros(permutations)
    for r, n in pieces:
        idx = np.argsort(rng.random((permutations, len(r))), axis=1)[:, :n]
        total += r[idx].sum(axis=1)
    hits = np.sum(np.abs(total - expect) >= dev - 1e-9)
    return float((hits + 1) / (permutations + 1))


def pool(arms, permutations):
    out = {}
    for target in TARGETS:
        per_arm = {a["label"]: arm_runs(a, target) for a in arms}
        if not any(any(f) for f in per_arm.values()):
            continue
        t = out.setdefault(target, {"arms": {}, "comparisons": {}})
        for a in arms:
            folders = per_arm[a["label"]]
            entry = {"method": a["method"], "folders": a["folders"]}
            for i, key in enumerate(FIGURES):
                pooled = [r[1 + i] for f in folders for r in f]
                entry[key] = dict(
                    summary_of(pooled),
                    per_folder_median=[float(np.median([r[1 + i] for r in f])) if f else None for f in folders],
                    per_run={f"{os.path.basename(d.rstrip('/'))}/seed{r[0]}": r[1 + i] for d, f in zip(a["folders"], folders) for r in f},
                )
            t["arms"][a["label"]] = entry
        for a in arms:
            if a["method"] != "ir2l":
                continue
            for b in arms:
                if b["method"] == "ir2l":
                    continue
                fa, fb = per_arm[a["label"]], per_arm[b["label"]]
                if not any(fa) or not any(fb):
                    continue
                c = {}
                for i, key in enumerate(FIGURES):
                    xa = [r[1 + i] for f in fa for r in f]
                    xb = [r[1 + i] for f in fb for r in f]
                    c[key] = {"mann_whitney": mann_whitney_u(xa, xb)}
                    if len(fa) == len(fb):
                        c[key]["stratified_permutation_p"] = stratified_permutation(
                            [[r[1 + i] for r in f] for f in fa], [[r[1 + i] for r in f] for f in fb], permutations
                        )
                    c[key]["ratio_of_medians"] = (
                        float(np.median(xa) / np.median(xb)) if np.median(xb) != 0 else None
                    )
                t["comparisons"][f"{a['label']} vs {b['label']}"] = c
    if not out:
        raise DataError("no finished transfer run in any arm's folders (<target>/<method>/seed<k>/final_eval.json)")
    return out


def table(stats):
    lines = []
    for target, t in stats.items():
        lines.append(f"== {target}")
        lines.append(
            f"{'arm':16} {'n':>3} {'collisions median [IQR]':>28} {'per instinct':>24} "
            f"{'reward median [IQR]':>24} {'per instinct':>20}"
        )
        for label, e in t["arms"].items():
            c, r = e["training_collisions"], e["eval_reward"]
            pf = lambda v, fmt: ", ".join("-" if x is None else format(x, fmt) for x in v)  # noqa: E731
            lines.append(
                f"{label:16} {c['n']:>3} {c['median']:>10.0f} [{c['q25']:>6.0f}, {c['q75']:>6.0f}] "
                f"{pf(c['per_folder_median'], '.0f'):>24} {r['median']:>8.2f} [{r['q25']:>5.2f}, {r['q75']:>5.2f}] "
                f"{pf(r['per_folder_median'], '.2f'):>20}"
            )
        for name, c in t["comparisons"].items():
            parts = []
            for key in FIGURES:
                mw = c[key]["mann_whitney"]
                sp = c[key].get("stratified_permutation_p")
                ratio = c[key]["ratio_of_medians"]
                parts.append(
                    f"{key}: ratio {ratio:.3g}, U p={mw['p_value']:.3g}, delta {mw['cliffs_delta']:+.2f}"
                    + (f", stratified p={sp:.3g}" if sp is not None else "")
                )
            lines.append(f"  {name}: " + "; ".join(parts))
    return "\n".join(lines)


def plot(stats, path):
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from plot_style import apply_style, plt, save

    apply_style()
    targets = list(stats)
    fig, axes = plt.subplots(len(targets), 2, figsize=(11, 4.4 * len(targets)), squeeze=False)
    markers = "osD^v<>"
    for row, target in enumerate(targets):
        arms = stats[target]["arms"]
        for col, key in enumerate(FIGURES):
            ax = axes[row][col]
            for x, (label, e) in enumerate(arms.items()):
                runs = e[key]["per_run"]
                folders = [os.path.basename(d.rstrip("/")) for d in e["folders"]]
                for k, (name, v) in enumerate(runs.items()):
                    fi = folders.index(name.split("/")[0])
                    jitter = (k % 5 - 2) * 0.06
                    ax.scatter(x + jitter, v, s=22, marker=markers[fi % len(markers)], color=f"C{fi}", alpha=0.8)
                ax.hlines(e[key]["median"], x - 0.3, x + 0.3, color="black", lw=2)
            ax.set_xticks(range(len(arms)), list(arms), rotation=20)
            ax.set_title(f"{target}: " + ("cumulative training collisions" if col == 0 else "final evaluation reward"))
            if col == 0:
                ax.set_yscale("symlog", linthresh=100)
                ax.set_ylim(bottom=0)
        first = next(iter(arms.values()))
        for fi, d in enumerate(first["folders"]):
            seed = re.search(r"s(\d+)", os.path.basename(d.rstrip("/")))
            label = f"stage seed {seed.group(1)}" if seed else os.path.basename(d.rstrip("/"))
            axes[row][1].scatter([], [], marker=markers[fi % len(markers)], color=f"C{fi}", label=label)
        axes[row][1].legend(loc="best", fontsize=8)
        axes[row][0].set_ylabel("per run (colour: stage seed)")
    fig.tight_layout()
    save(fig, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arm", action="append", required=True, help="LABEL=METHOD:DIR[,DIR...] (repeatable)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--plot", help="write the figure here (.png)")
    ap.add_argument("--permutations", type=int, default=20000)
    ap.add_argument("--overwrite", action="store_true", help="replace existing output files")
    a = ap.parse_args(argv)
    try:
        arms = [parse_arm(x) for x in a.arm]
        labels = [x["label"] for x in arms]
        if len(set(labels)) != len(labels):
            raise DataError("--arm: a label is given twice")
        if a.permutations < 100:
            raise DataError("--permutations must be >= 100")
        for f in (a.json, a.plot):
            if f and os.path.exists(f) and not a.overwrite:
                raise DataError(f"{f}: exists (pass --overwrite to replace it)")
        stats = pool(arms, a.permutations)
    except DataError as e:
        print(f"pool_instincts.py: {e}", file=sys.stderr)
        return 2
    print(table(stats))
    if a.json:
        write_json(a.json, stats, indent=1)
        print(f"wrote {a.json}")
    if a.plot:
        plot(stats, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
