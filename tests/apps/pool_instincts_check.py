#!/usr/bin/python3
"""analysis/pool_instincts.py's stratified permutation test against exact enumeration.

    pool_instincts_check.py ANALYSIS_DIR

The Monte Carlo p-value must agree with the exact one (every relabelling within every stratum
enumerated) to within its sampling error, be the same on every call (fixed generator seed), and
detect a planted shift. Exit 0 when every check holds; prints the failures and exits 1.
"""

import itertools
import sys

import numpy as np

from checks import Checks


def exact_p(strata_a, strata_b, ranks):
    """Two-sided p of the summed within-stratum rank sums over every relabelling within each stratum."""
    obs, expect, choices = 0.0, 0.0, []
    for a, b in zip(strata_a, strata_b):
        r = ranks(np.concatenate([a, b]))
        obs += r[: len(a)].sum()
        expect += len(a) * (len(r) + 1) / 2.0
        choices.append([r[list(idx)].sum() for idx in itertools.combinations(range(len(r)), len(a))])
    dev = abs(obs - expect)
    hits = total = 0
    for combo in itertools.product(*choices):
        total += 1
        hits += abs(sum(combo) - expect) >= dev - 1e-9
    return hits / total


def main():
    sys.path.insert(0, sys.argv[1])
    from pool_instincts import ranks, stratified_permutation

    check = Checks("pool_instincts_check")

    rng = np.random.default_rng(7)
    for case in range(4):
        a = [rng.normal(0.3 * case, 1, 4) for _ in range(3)]
        b = [rng.normal(0, 1, 4) for _ in range(3)]
        if case == 3:  # ties
            a = [np.round(x) for x in a]
            b = [np.round(x) for x in b]
        p_exact = exact_p(a, b, ranks)
        p_mc = stratified_permutation(a, b, 20000)
        # 20,000 draws: standard error <= 0.0036; allow 5 of them
        check(abs(p_mc - p_exact) < 0.018, f"case {case}: Monte Carlo p {p_mc:.4f} vs exact {p_exact:.4f}")
        check(stratified_permutation(a, b, 20000) == p_mc, f"case {case}: p differs between calls")
    shifted_a = [np.arange(5) + 10.0 for _ in range(3)]
    shifted_b = [np.arange(5) + 0.0 for _ in range(3)]
    p = stratified_permutation(shifted_a, shifted_b, 20000)
    check(p < 1e-3, f"a planted shift gives p = {p}")
    same = stratified_permutation(shifted_b, shifted_b, 2000)
    check(same == 1.0, f"identical strata give p = {same}, expected 1")
    check(list(ranks([3.0, 1.0, 3.0, 2.0])) == [3.5, 1.0, 3.5, 2.0], "mid-ranks")
    return check.report()


if __name__ == "__main__":
    sys.exit(main())
