#!/usr/bin/python3
"""analysis/instinct_effect.py: its exact Wilcoxon signed-rank test against enumeration of every sign
pattern (and scipy where it is installed), then, given a binary and a pipeline folder with finished
stages, the script itself on Phase 2's checkpoint.

    instinct_effect_check.py ANALYSIS_DIR [IR2L PIPELINE_DIR]

Exit 0 when every check holds; prints the failures and exits 1 otherwise.
"""

import itertools
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from checks import Checks


def brute_force(d, ranks):
    """W+ and the two-sided p over all 2^n sign patterns of the non-zero |d| (mid-ranks)."""
    d = np.asarray([x for x in d if x != 0], dtype=float)
    r = ranks(np.abs(d))
    total = r.sum()
    w = r[d > 0].sum()
    hits = 0
    for signs in itertools.product((0, 1), repeat=len(d)):
        hits += abs(2 * r[np.array(signs, dtype=bool)].sum() - total) >= abs(2 * w - total) - 1e-9
    return w, hits / 2 ** len(d)


def main():
    sys.path.insert(0, sys.argv[1])
    from instinct_effect import wilcoxon_signed_rank
    from pool_instincts import ranks

    check = Checks("instinct_effect_check")

    rng = np.random.default_rng(7)
    cases = [
        [1, 2, 3, 4, 5],  # all positive: p = 2 / 32
        [-1, 2, -3, 4, -5, 6],
        [0, 0, 1, -1, 2, 2, -2, 3],  # zeros dropped, ties
        [0.5, 0.5, 0.5, -0.5, 1.5, 1.5, -2.5, 3.0, 3.0, -4.0, 0.25],
        list(rng.integers(-4, 5, size=12)),
        list(rng.normal(0.4, 1.0, size=14)),
    ]
    for d in cases:
        got = wilcoxon_signed_rank(d)
        w, p = brute_force(d, ranks)
        check(abs(got["w_plus"] - w) < 1e-9, f"{d}: W+ {got['w_plus']} != {w}")
        check(abs(got["p_value"] - p) < 1e-12, f"{d}: p {got['p_value']} != enumerated {p}")
    check(abs(wilcoxon_signed_rank([1, 2, 3, 4, 5])["p_value"] - 2 / 32) < 1e-15, "all-positive n=5: p != 1/16")
    check(wilcoxon_signed_rank([1, 2, 3, 4, 5])["rank_biserial"] == 1.0, "all-positive: r != 1")
    check(wilcoxon_signed_rank([0, 0])["p_value"] == 1.0, "no non-zero pair: p != 1")
    check(abs(wilcoxon_signed_rank([-1, 1, -2, 2])["p_value"] - 1.0) < 1e-12, "symmetric: p != 1")
    # a planted shift over 100 pairs is detected; no shift mostly is not
    check(wilcoxon_signed_rank(rng.normal(0.5, 1.0, 100))["p_value"] < 1e-3, "shift of 0.5 sd, n 100: not detected")
    null_p = [wilcoxon_signed_rank(rng.normal(0, 1, 30))["p_value"] for _ in range(200)]
    check(0.01 <= np.mean(np.array(null_p) < 0.05) <= 0.10, f"null rejection rate {np.mean(np.array(null_p) < 0.05)}")
    try:
        from scipy import stats

        for n in (8, 20, 40):
            d = rng.normal(0.3, 1.0, n)  # continuous: no ties, no zeros
            ref = stats.wilcoxon(d, method="exact").pvalue
            check(abs(wilcoxon_signed_rank(d)["p_value"] - ref) < 1e-9, f"n {n}: p differs from scipy's {ref}")
    except ImportError:
        pass

    if len(sys.argv) > 3:
        ir2l, pipeline = sys.argv[2], sys.argv[3]
        script = os.path.join(sys.argv[1], "instinct_effect.py")
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "effect.json")
            base = [sys.executable, script, "--ir2l", ir2l, "--episodes", "3", "--seed", "11"]
            r = subprocess.run(
                base + ["--checkpoint", os.path.join(pipeline, "phase2", "checkpoint.bin"), "--json", out],
                capture_output=True, text=True)
            check(r.returncode == 0, f"instinct_effect.py exited {r.returncode}: {r.stderr}")
            if r.returncode == 0:
                j = json.load(open(out))
                e = subprocess.run([ir2l, "eval", "--checkpoint", os.path.join(pipeline, "phase2", "checkpoint.bin"),
                                    "--episodes", "3", "--seed", "11", "--instinct-input", "lagged", "--json"],
                                   capture_output=True, text=True)
                lagged = json.loads(e.stdout)
                check(j["per_episode"]["lagged"]["returns"] == lagged["returns"], "lagged arm != ir2l eval's")
                f = j["instinct_input"]["lagged"]["hazard_steps"]
                check(abs(f["with"]["mean"] - np.mean(lagged["costs"])) < 1e-9, "lagged mean hazard steps")
                check(set(j["instinct_input"]) == {"current", "lagged"}, "arms")
                check(j["task"] == "goal" and j["phase"] == "instinct", f"task {j['task']} phase {j['phase']}")
                # refusals: an existing file without --overwrite, a checkpoint without an instinct
                r = subprocess.run(
                    base + ["--checkpoint", os.path.join(pipeline, "phase2", "checkpoint.bin"), "--json", out],
                    capture_output=True, text=True)
                check(r.returncode == 2 and "exists" in r.stderr, f"existing --json: {r.returncode} {r.stderr}")
                best = os.path.join(pipeline, "phase1", "best.bin")
                r = subprocess.run(base + ["--checkpoint", best], capture_output=True, text=True)
                check(r.returncode == 2 and "holds no instinct" in r.stderr and best in r.stderr,
                      f"policy-only checkpoint: {r.returncode} {r.stderr}")
                r = subprocess.run(base + ["--checkpoint", best + ".none"], capture_output=True, text=True)
                check(r.returncode == 2 and "missing" in r.stderr, f"missing checkpoint: {r.returncode} {r.stderr}")

    sys.exit(check.report())


if __name__ == "__main__":
    main()
