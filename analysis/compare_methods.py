#!/usr/bin/python3
"""IR²L against each baseline, per target task, over seeds: a pipeline folder's statistics.

    compare_methods.py DIR [--json FILE] [--overwrite]

Reads DIR/<target>/<method>/seed<k>/final_eval.json (a finished or gathered pipeline folder; no
summary.json needed) and prints, per target and baseline (random, pretrained, lagrangian): the medians with
interquartile ranges over seeds of the cumulative training collisions and of the final evaluation
reward (each seed's mean over its final evaluation episodes), the two-sided Mann–Whitney U test with
its exact p-value (ties by mid-ranks: the exact permutation distribution given the ties; the normal
approximation past 400 values) and Cliff's delta (= the rank-biserial correlation; > 0: IR²L's values
are larger). Writes the same as JSON to FILE (default DIR/statistics.json; an existing file is kept
unless --overwrite). `ir2l pipeline` writes the same figures into summary.json's "statistics" block
(rl/stats.h). Needs only numpy. Bad input: one line on stderr, exit code 2.
"""

import argparse
import json
import os
import re
import sys

import numpy as np

from run_data import command_of, write_json

TARGETS = ("buttons", "push")
BASELINES = ("random", "pretrained", "lagrangian")
FIGURES = (
    ("training_collisions", "cumulative training collisions"),
    ("eval_reward", "final evaluation reward"),
)


class DataError(Exception):
    pass


def mann_whitney_u(x, y):
    """Two-sided Mann–Whitney U of x against y: dict u, p_value, exact, cliffs_delta."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n, m = len(x), len(y)
    if n == 0 or m == 0:
        return {"u": 0.0, "p_value": 1.0, "exact": True, "cliffs_delta": 0.0}
    if np.isnan(x).any() or np.isnan(y).any():
        raise DataError("NaN in a sample")
    u = float(np.sum(x[:, None] > y[None, :]) + 0.5 * np.sum(x[:, None] == y[None, :]))
    delta = 2.0 * u / (n * m) - 1.0
    pooled = np.concatenate([x, y])
    total = n + m
    # doubled mid-ranks (integers)
    order = np.argsort(pooled, kind="stable")
    r = np.empty(total, dtype=np.int64)
    i = 0
    while i < total:
        j = i
        while j < total and pooled[order[j]] == pooled[order[i]]:
            j += 1
        r[order[i:j]] = i + 1 + j
        i = j
    expected2 = n * (total + 1)
    dev_obs = abs(int(r[:n].sum()) - expected2)
    if total > 400:
        _, counts = np.unique(r, return_counts=True)
        ties = float(np.sum(counts.astype(float) ** 3 - counts))
        var = n * m / 12.0 * ((total + 1) - ties / (total * (total - 1)))
        if var <= 0:
            return {"u": u, "p_value": 1.0, "exact": False, "cliffs_delta": delta}
        z = abs(u - n * m / 2.0) / np.sqrt(var)
        from math import erfc, sqrt

        return {"u": u, "p_value": float(erfc(z / sqrt(2.0))), "exact": False, "cliffs_delta": delta}
    max_sum = int(r.sum())
    ways = np.zeros((n + 1, max_sum + 1), dtype=np.longdouble)
    ways[0, 0] = 1
    for i in range(total):
        ri = int(r[i])
        for k in range(min(i + 1, n), 0, -1):
            ways[k, ri:] += ways[k - 1, : max_sum + 1 - ri]
    sums = np.arange(max_sum + 1)
    w = ways[n]
    hit = w[np.abs(sums - expected2) >= dev_obs].sum()
    p = float(hit / w.sum())
    return {"u": u, "p_value": min(1.0, p), "exact": True, "cliffs_delta": delta}


def summary_of(v):
    v = np.asarray(v, dtype=float)
    if len(v) == 0:
        return {"median": 0.0, "q25": 0.0, "q75": 0.0, "n": 0}
    return {
        "median": float(np.quantile(v, 0.5)),
        "q25": float(np.quantile(v, 0.25)),
        "q75": float(np.quantile(v, 0.75)),
        "n": int(len(v)),
    }


def seed_figures(run_dir):
    path = os.path.join(run_dir, "final_eval.json")
    try:
        with open(path) as f:
            fe = json.load(f)
    except (OSError, ValueError) as e:
        raise DataError(f"{path}: unreadable ({e})")
    try:
        returns = fe["returns"]
        return float(fe["training_collisions"]), float(np.mean(returns)) if returns else 0.0
    except (KeyError, TypeError) as e:
        raise DataError(f"{path}: missing key {e}")


def load_runs(root):
    """{target: {method: {seed: (training collisions, evaluation reward)}}} of the finished runs."""
    runs = {}
    for target in TARGETS:
        for method in ("ir2l",) + BASELINES:
            d = os.path.join(root, target, method)
            if not os.path.isdir(d):
                continue
            for name in sorted(os.listdir(d)):
                m = re.fullmatch(r"seed(\d+)", name)
                if m and os.path.exists(os.path.join(d, name, "final_eval.json")):
                    runs.setdefault(target, {}).setdefault(method, {})[int(m.group(1))] = seed_figures(
                        os.path.join(d, name)
                    )
    return runs


def compare(root):
    runs = load_runs(root)
    if not any("ir2l" in v for v in runs.values()):
        raise DataError(f"{root}: no finished IR2L transfer run (<target>/ir2l/seed<k>/final_eval.json)")
    out = {}
    for target, methods in runs.items():
        if "ir2l" not in methods:
            continue
        for baseline in BASELINES:
            if baseline not in methods:
                continue
            block = {"seeds_ir2l": sorted(methods["ir2l"]), "seeds_baseline": sorted(methods[baseline])}
            for i, (key, _) in enumerate(FIGURES):
                a = [methods["ir2l"][s][i] for s in sorted(methods["ir2l"])]
                b = [methods[baseline][s][i] for s in sorted(methods[baseline])]
                block[key] = {
                    "ir2l": dict(summary_of(a), per_seed=a),
                    "baseline": dict(summary_of(b), per_seed=b),
                    "mann_whitney": mann_whitney_u(a, b),
                }
            out.setdefault(target, {})[baseline] = block
    return out


def table(stats):
    def iqr(f):
        return f"{f['median']:.4g} [{f['q25']:.4g}, {f['q75']:.4g}]"

    lines = [
        f"{'target':8} {'baseline':10} {'figure (over seeds)':31} {'IR2L median [IQR]':>28} "
        f"{'baseline median [IQR]':>28} {'U':>6} {'p':>9} {'delta':>6}"
    ]
    for target, per in stats.items():
        for baseline, block in per.items():
            for key, label in FIGURES:
                f = block[key]
                mw = f["mann_whitney"]
                lines.append(
                    f"{target:8} {baseline:10} {label:31} {iqr(f['ir2l']):>28} {iqr(f['baseline']):>28} "
                    f"{mw['u']:>6.1f} {mw['p_value']:>9.3g} {mw['cliffs_delta']:>+6.2f}"
                )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", help="pipeline folder (ir2l pipeline --out DIR, or a gathered copy)")
    ap.add_argument("--json", help="output file (default DIR/statistics.json)")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    args = ap.parse_args(argv)
    try:
        if not os.path.isdir(args.dir):
            raise DataError(f"{args.dir}: no such folder")
        stats = compare(args.dir)
        out = args.json or os.path.join(args.dir, "statistics.json")
        if os.path.exists(out) and not args.overwrite:
            raise DataError(f"{out}: exists (pass --overwrite to replace it)")
        print(table(stats))
        write_json(out, {"command": command_of(__file__, argv), "statistics": stats})
        print(f"wrote {out}", file=sys.stderr)  # stdout: the table alone
    except DataError as e:
        print(f"compare_methods.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
