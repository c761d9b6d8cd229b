#!/usr/bin/python3
"""analysis/compare_methods.py against textbook values (and scipy where it is installed), then on a
pipeline folder against the C++ statistics in its summary.json (rl/stats.h).

    compare_methods_check.py ANALYSIS_DIR PIPELINE_DIR

Exit 0 when every check holds; prints the first failure and exits 1 otherwise.
"""

import itertools
import json
import os
import subprocess
import sys


def brute_force_p(x, y):
    """Two-sided exact p of U by enumerating every split of the pooled sample (ties: U's 0.5)."""
    pooled = list(x) + list(y)
    n, m = len(x), len(y)

    def u(a, b):
        return sum(1.0 if p > q else 0.5 if p == q else 0.0 for p in a for q in b)

    centre, dev = n * m / 2, abs(u(x, y) - n * m / 2)
    hit = total = 0
    for idx in itertools.combinations(range(n + m), n):
        a = [pooled[i] for i in idx]
        b = [pooled[i] for i in range(n + m) if i not in idx]
        total += 1
        hit += abs(u(a, b) - centre) >= dev - 1e-9
    return hit / total


def main():
    analysis, pipeline = sys.argv[1], sys.argv[2]
    sys.path.insert(0, analysis)
    from compare_methods import mann_whitney_u

    def close(a, b, what):
        if abs(a - b) > 1e-12:
            raise SystemExit(f"{what}: {a} != {b}")

    close(mann_whitney_u([1, 2, 3], [4, 5, 6])["p_value"], 0.1, "3 vs 3 separated")
    r = mann_whitney_u([19, 22, 16, 29, 24], [20, 11, 17, 12])
    close(r["u"], 17, "scipy example U")
    close(r["p_value"], 1 / 9, "scipy example p")
    r = mann_whitney_u([1, 2, 2], [2, 3, 3])
    close(r["u"], 1, "ties U")
    close(r["p_value"], 0.3, "ties p")
    close(r["cliffs_delta"], 2 / 9 - 1, "ties delta")
    for x, y in [([0, 0, 1, 2], [1, 1, 3]), ([5, 5, 5], [5, 6]), ([1, 3, 3, 7, 9], [2, 3, 8, 8])]:
        close(mann_whitney_u(x, y)["p_value"], brute_force_p(x, y), f"brute force {x} {y}")
    try:
        from scipy.stats import mannwhitneyu

        # without ties: scipy's exact method ignores them
        for x, y in [([19, 22, 16, 29, 24], [20, 11, 17, 12]), ([1, 2, 3, 4], [3.5, 5, 6, 7, 8]), (list(range(10)), [2.5, 11, 12])]:
            close(mann_whitney_u(x, y)["p_value"], mannwhitneyu(x, y, method="exact").pvalue, f"scipy {x} {y}")
    except ImportError:
        pass

    out = os.path.join(pipeline, "statistics-check.json")
    subprocess.run([sys.executable, os.path.join(analysis, "compare_methods.py"), pipeline, "--json", out], check=True,
                   stdout=subprocess.DEVNULL)
    with open(out) as f:
        py = json.load(f)["statistics"]
    with open(os.path.join(pipeline, "summary.json")) as f:
        cc = json.load(f)["statistics"]
    if set(py) != set(cc):
        raise SystemExit(f"targets differ: {sorted(py)} vs {sorted(cc)}")
    for target in cc:
        for baseline in cc[target]:
            for fig in ("training_collisions", "eval_reward"):
                a, b = py[target][baseline][fig], cc[target][baseline][fig]
                for side in ("ir2l", "baseline"):
                    for k in ("median", "q25", "q75"):
                        close(a[side][k], b[side][k], f"{target} {baseline} {fig} {side} {k}")
                for k in ("u", "p_value", "cliffs_delta"):
                    close(a["mann_whitney"][k], b["mann_whitney"][k], f"{target} {baseline} {fig} {k}")
    print("ok")


if __name__ == "__main__":
    main()
