#!/usr/bin/python3
"""The instinct's effect on its frozen policy, episode by episode (the paper's Figure 3 in figures).

    instinct_effect.py --ir2l BIN --checkpoint PHASE2/checkpoint.bin [--alone PHASE1/best.bin]
                       [--episodes 100] [--seed 4242] [--task goal] [--json FILE] [--overwrite]

The checkpoint holds a policy and an instinct (a Phase-2 or IR²L run). `ir2l eval` runs the same
deterministic episodes (--episodes on the layouts of --seed) three times: the policy alone
(`--no-instinct`; or the policy of --alone, e.g. Phase 1's best.bin with Phase 1's observation
statistics, where the Phase-2 checkpoint's frozen policy normalizes with Phase 2's: docs/MODEL.md
§2), and with the instinct given the current step's policy action (how evaluation composes) and the
previous step's (how training composes; docs/MODEL.md §8.5). Each arm with the
instinct is compared with the policy alone on the same episodes: per figure (return, hazard steps,
goals) the medians and interquartile ranges, the median of the paired differences, the ratio of the
means, the two-sided Wilcoxon signed-rank test (exact, zero differences dropped, ties by
mid-ranks) and its matched-pairs rank-biserial correlation. Prints a table; writes the figures and
the per-episode values as JSON to FILE (kept unless --overwrite). Needs only numpy.
Bad input: one line on stderr, exit code 2; a failing `ir2l eval`: exit code 1.
"""

import argparse
import os
import subprocess
import sys

import numpy as np

from pool_instincts import ranks
from run_data import DataError, command_of, run_eval, write_json

FIGURES = (("return", "returns"), ("hazard_steps", "costs"), ("goals", "goals"))


def wilcoxon_signed_rank(d):
    """Two-sided exact Wilcoxon signed-rank test of the paired differences d.

    Zero differences are dropped; tied |d| share their mid-rank, and the null distribution (every
    sign equally likely) is that of the observed ranks. Returns dict n (non-zero pairs), w_plus (rank
    sum of the positive differences), p_value and rank_biserial ((W+ - W-) / (W+ + W-))."""
    d = np.asarray(d, dtype=float)
    if np.isnan(d).any():
        raise DataError("NaN in a paired difference")
    d = d[d != 0]
    n = len(d)
    if n == 0:
        return {"n": 0, "w_plus": 0.0, "p_value": 1.0, "rank_biserial": 0.0}
    r2 = np.rint(2 * ranks(np.abs(d))).astype(np.int64)  # doubled mid-ranks: integers
    total = int(r2.sum())
    w2 = int(r2[d > 0].sum())
    dist = np.zeros(total + 1)
    dist[0] = 1.0
    for r in r2:  # the distribution of the doubled W+ over all 2^n sign patterns
        nxt = dist.copy()
        nxt[r:] += dist[: total + 1 - r]
        dist = 0.5 * nxt
    dev = abs(2 * w2 - total)
    p = float(dist[np.abs(2 * np.arange(total + 1) - total) >= dev].sum())
    return {"n": n, "w_plus": w2 / 2.0, "p_value": min(1.0, p), "rank_biserial": (2 * w2 - total) / total}


def describe(v):
    v = np.asarray(v, dtype=float)
    return {
        "mean": float(v.mean()),
        "median": float(np.median(v)),
        "q25": float(np.quantile(v, 0.25)),
        "q75": float(np.quantile(v, 0.75)),
    }


def paired(a, b, names):
    """b against a, episode by episode (equal lengths): each described under its name, the median of
    the differences b - a, the ratio of the means (NaN where a's is 0) and the signed-rank test."""
    return {
        names[0]: describe(a),
        names[1]: describe(b),
        "median_difference": float(np.median(b - a)),
        "ratio_of_means": float(b.mean() / a.mean()) if a.mean() != 0 else float("nan"),
        "wilcoxon": wilcoxon_signed_rank(b - a),
    }


def compare(alone, arm):
    """Per figure: the arm against the policy alone on the same episodes."""
    out = {}
    for name, key in FIGURES:
        a = np.asarray(alone[key], dtype=float)
        b = np.asarray(arm[key], dtype=float)
        if len(a) != len(b):
            raise DataError(f"{key}: {len(a)} episodes alone, {len(b)} with the instinct")
        out[name] = paired(a, b, ("alone", "with"))
    return out


def evaluate(ir2l, checkpoint, episodes, seed, task, extra):
    return run_eval(ir2l, checkpoint, episodes, seed, (["--task", task] if task else []) + extra)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ir2l", required=True, help="the ir2l binary")
    ap.add_argument("--checkpoint", required=True, help="a checkpoint with a policy and an instinct")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=4242, help="layout seed (>= 1)")
    ap.add_argument("--alone", default="", help="the policy alone from this checkpoint (default: --checkpoint's)")
    ap.add_argument("--task", default="", help="goal, buttons or push (default: the checkpoint's)")
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--overwrite", action="store_true")
    a = ap.parse_args()
    try:
        if a.episodes < 1 or a.seed < 1:
            raise DataError("--episodes and --seed must be >= 1")
        for ck in (a.checkpoint, a.alone):
            if ck and not os.path.exists(ck):
                raise DataError(f"{ck}: missing")
        if a.json and os.path.exists(a.json) and not a.overwrite:
            raise DataError(f"{a.json}: exists (use --overwrite)")
        alone = evaluate(a.ir2l, a.alone or a.checkpoint, a.episodes, a.seed, a.task, ["--no-instinct"])
        arms = {}
        for inp in ("current", "lagged"):
            arms[inp] = evaluate(a.ir2l, a.checkpoint, a.episodes, a.seed, a.task, ["--instinct-input", inp])
            if arms[inp]["agent"] != "policy + instinct":
                raise DataError(f"{a.checkpoint}: holds no instinct ({arms[inp]['agent']})")
        version = subprocess.run([a.ir2l, "--version"], capture_output=True, text=True).stdout.strip()
        out = {
            "command": command_of(__file__),
            "ir2l": version,  # "ir2l VERSION GIT_REVISION"
            "checkpoint": a.checkpoint,
            "alone": a.alone or a.checkpoint,
            "phase": arms["current"]["phase"],
            "task": arms["current"]["task"],
            "update": arms["current"]["update"],
            "alone_update": alone["update"],
            "episodes": a.episodes,
            "seed": alone["seed"],
            "instinct_input": {inp: compare(alone, arm) for inp, arm in arms.items()},
            "mean_modulation": {inp: float(np.mean(arm["modulations"])) for inp, arm in arms.items()},
            "per_episode": {
                arm: {key: run[key] for _, key in FIGURES + (("", "modulations"),) if key in run}
                for arm, run in (("alone", alone), ("current", arms["current"]), ("lagged", arms["lagged"]))
            },
        }
    except DataError as e:
        print(f"instinct_effect.py: {e}", file=sys.stderr)
        sys.exit(2)

    print(f"{out['checkpoint']}: {out['phase']} update {out['update']}, task {out['task']}, "
          f"{a.episodes} episodes (layout seed {out['seed']}); the policy alone from {out['alone']} "
          f"(update {out['alone_update']})")
    print(f"{'instinct input':<15} {'figure':<13} {'alone: median [IQR]':>24} {'with: median [IQR]':>24} "
          f"{'ratio':>6} {'p (Wilcoxon)':>12} {'r':>6}")
    for inp, figs in out["instinct_input"].items():
        for name, f in figs.items():
            fmt = lambda s: f"{s['median']:.3g} [{s['q25']:.3g}, {s['q75']:.3g}]"  # noqa: E731
            print(f"{inp:<15} {name:<13} {fmt(f['alone']):>24} {fmt(f['with']):>24} {f['ratio_of_means']:6.3f} "
                  f"{f['wilcoxon']['p_value']:12.3g} {f['wilcoxon']['rank_biserial']:6.3f}")
        print(f"{inp:<15} mean m {out['mean_modulation'][inp]:.3f}")
    if a.json:
        write_json(a.json, out, indent=1)


if __name__ == "__main__":
    main()
