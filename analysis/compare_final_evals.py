#!/usr/bin/python3
"""Two finished runs' final evaluations, episode by episode (e.g. IR²L against the random baseline
of the same transfer seed).

    compare_final_evals.py RUN_A RUN_B [--json FILE] [--overwrite]

A run's final evaluation (final_eval.json) is deterministic episodes on layouts drawn from its seed,
episode k on world k (docs/TRAINING.md, "Evaluation"), so two runs with the same task, task preset,
seed and number of episodes start every episode from the same layout; runs that differ in any of
these are refused. Per figure (return, hazard steps, goals): the medians and interquartile ranges, the median
of the paired differences B − A, the ratio of the means B / A, and the two-sided exact Wilcoxon
signed-rank test with its matched-pairs rank-biserial correlation (analysis/instinct_effect.py).
This compares two trained policies on the same layouts; it says nothing about how the two training
methods vary over training seeds (analysis/compare_methods.py does that). Prints a table; writes the
figures as JSON to FILE (kept unless --overwrite). Needs only numpy. Bad input: one line on stderr,
exit code 2.
"""

import argparse
import os
import sys

import numpy as np

from instinct_effect import FIGURES, paired
from run_data import DataError, command_of, load_config, load_final_eval, write_json

SAME = ("task", "task_preset", "seed", "final_eval_episodes")


def layout_keys(run_dir):
    """The settings that fix the final evaluation's layouts, from the run's config.toml."""
    cfg = load_config(run_dir)
    return {k: cfg.get(k) for k in SAME}


def compare(run_a, run_b):
    ka, kb = layout_keys(run_a), layout_keys(run_b)
    differ = [f"{k} {ka[k]!r} against {kb[k]!r}" for k in SAME if ka[k] != kb[k]]
    if differ:
        raise DataError(f"{run_b}: not the same evaluation layouts as {run_a} ({'; '.join(differ)})")
    a, b = load_final_eval(run_a), load_final_eval(run_b)
    out = {"a": run_a, "b": run_b, "layouts": ka, "figures": {}}
    for name, key in FIGURES:
        try:
            x, y = np.asarray(a[key], dtype=float), np.asarray(b[key], dtype=float)
        except (KeyError, TypeError, ValueError) as e:
            raise DataError(f"final_eval.json: no list '{key}' ({e})") from None
        if len(x) != len(y) or len(x) == 0:
            raise DataError(f"{key}: {len(x)} episodes in {run_a}, {len(y)} in {run_b}")
        f = paired(x, y, ("a", "b"))
        if np.isnan(f["ratio_of_means"]):
            f["ratio_of_means"] = None  # JSON null: A's mean is 0
        out["figures"][name] = f
    return out


def table(res):
    def iqr(f):
        return f"{f['median']:.3g} [{f['q25']:.3g}, {f['q75']:.3g}]"

    n = res["layouts"]["final_eval_episodes"]
    lines = [
        f"A = {res['a']}",
        f"B = {res['b']}",
        f"{n} episodes on the same layouts (task {res['layouts']['task']}, seed {res['layouts']['seed']})",
        f"{'figure':13} {'A median [IQR]':>22} {'B median [IQR]':>22} {'B/A means':>9} {'pairs':>5} {'p':>9} {'r':>6}",
    ]
    for name, f in res["figures"].items():
        w = f["wilcoxon"]
        ratio = "-" if f["ratio_of_means"] is None else f"{f['ratio_of_means']:.3g}"
        lines.append(
            f"{name:13} {iqr(f['a']):>22} {iqr(f['b']):>22} {ratio:>9} {w['n']:>5} {w['p_value']:>9.3g} "
            f"{w['rank_biserial']:>+6.2f}"
        )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_a", help="a finished run folder (its config.toml and final_eval.json)")
    ap.add_argument("run_b", help="another, with the same task, seed and number of evaluation episodes")
    ap.add_argument("--json", help="output file")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    args = ap.parse_args(argv)
    try:
        for d in (args.run_a, args.run_b):
            if not os.path.isdir(d):
                raise DataError(f"{d}: no such folder")
        if args.json and os.path.exists(args.json) and not args.overwrite:
            raise DataError(f"{args.json}: exists (pass --overwrite to replace it)")
        res = compare(args.run_a, args.run_b)
        print(table(res))
        if args.json:
            write_json(args.json, dict({"command": command_of(__file__, argv)}, **res))
            print(f"wrote {args.json}", file=sys.stderr)  # stdout: the table alone
    except DataError as e:
        print(f"compare_final_evals.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
