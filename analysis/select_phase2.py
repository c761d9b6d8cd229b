#!/usr/bin/python3
"""Choose a Phase-2 setting from Phase-2 figures only: the instinct's effect on the frozen Phase-1 policy.

    select_phase2.py --ir2l BIN --candidate NAME=DIR[,DIR...] ... [--episodes 100] [--seed 4242]
                     [--min-reward-ratio 0.75] [--json FILE] [--overwrite]

Each DIR is a pipeline folder whose stages are finished (phase1/best.bin, phase2/checkpoint.bin),
one per stage seed; a candidate names the folders trained with one Phase-2 setting. For every folder
the Phase-1 policy alone and the policy with the candidate's instinct are evaluated with `ir2l eval`
on the same layouts (Task Goal, --episodes, --seed; deterministic, docs/MODEL.md §8.5). Per folder:
the cost ratio (hazard steps per episode with the instinct / without) and the reward ratio (task
reward with / without). A candidate is admissible when the median over its folders of the reward
ratio is at least --min-reward-ratio; the choice is the admissible candidate with the lowest median
cost ratio (none admissible: the highest median reward ratio). Prints a table and the choice; writes
the figures as JSON to FILE (kept unless --overwrite). No transfer run is read. Needs only numpy.
Bad input: one line on stderr, exit code 2; a failing `ir2l eval`: exit code 1.
"""

import argparse
import os
import sys

import numpy as np

from run_data import DataError, run_eval, write_json


def evaluate(ir2l, checkpoint, episodes, seed):
    if not os.path.exists(checkpoint):
        raise DataError(f"{checkpoint}: missing (are the folder's stages finished?)")
    d = run_eval(ir2l, checkpoint, episodes, seed)
    m = d.get("modulations")  # mean m per episode, where this ir2l reports it
    return float(np.mean(d["returns"])), float(np.mean(d["costs"])), float(np.mean(m)) if m else float("nan")


def parse_candidate(text):
    name, eq, dirs = text.partition("=")
    if not eq or not name or not dirs:
        raise DataError(f"--candidate '{text}': expected NAME=DIR[,DIR...]")
    return name, dirs.split(",")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ir2l", required=True, help="the ir2l binary")
    ap.add_argument("--candidate", action="append", required=True, help="NAME=DIR[,DIR...] (repeatable)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--min-reward-ratio", type=float, default=0.75)
    ap.add_argument("--json", help="write the figures here")
    ap.add_argument("--overwrite", action="store_true")
    a = ap.parse_args()
    try:
        if a.episodes < 1 or a.seed < 1:
            raise DataError("--episodes and --seed must be >= 1")
        if a.json and os.path.exists(a.json) and not a.overwrite:
            raise DataError(f"{a.json}: exists (use --overwrite)")
        cands = [parse_candidate(c) for c in a.candidate]
        alone = {}
        out = {"episodes": a.episodes, "seed": a.seed, "min_reward_ratio": a.min_reward_ratio, "candidates": {}}
        for name, dirs in cands:
            rows = []
            for d in dirs:
                p1 = os.path.join(d, "phase1", "best.bin")
                key = os.path.realpath(p1)
                if key not in alone:
                    alone[key] = evaluate(a.ir2l, p1, a.episodes, a.seed)
                r0, c0, _ = alone[key]
                r1, c1, m1 = evaluate(a.ir2l, os.path.join(d, "phase2", "checkpoint.bin"), a.episodes, a.seed)
                rows.append(
                    {
                        "folder": d,
                        "policy_alone": {"reward": r0, "cost": c0},
                        "with_instinct": {"reward": r1, "cost": c1, "modulation": m1},
                        "reward_ratio": r1 / r0 if r0 != 0 else float("nan"),
                        "cost_ratio": c1 / c0 if c0 != 0 else float("nan"),
                    }
                )
            med = lambda k: float(np.median([r[k] for r in rows]))  # noqa: E731
            out["candidates"][name] = {
                "folders": rows,
                "median_reward_ratio": med("reward_ratio"),
                "median_cost_ratio": med("cost_ratio"),
            }
    except DataError as e:
        print(f"select_phase2.py: {e}", file=sys.stderr)
        sys.exit(2)
    c = out["candidates"]
    ok = [n for n in c if c[n]["median_reward_ratio"] >= a.min_reward_ratio]
    if ok:
        choice = min(ok, key=lambda n: c[n]["median_cost_ratio"])
        why = f"admissible (median reward ratio >= {a.min_reward_ratio}) with the lowest median cost ratio"
    else:
        choice = max(c, key=lambda n: c[n]["median_reward_ratio"])
        why = "no candidate admissible: the highest median reward ratio"
    out["admissible"], out["choice"], out["why"] = ok, choice, why

    print(f"{'candidate':<10} {'folder':<28} {'reward alone':>12} {'with':>8} {'cost alone':>10} {'with':>8} {'m':>6}")
    for n, v in c.items():
        for r in v["folders"]:
            print(
                f"{n:<10} {os.path.basename(r['folder'].rstrip('/')):<28} {r['policy_alone']['reward']:12.2f} "
                f"{r['with_instinct']['reward']:8.2f} {r['policy_alone']['cost']:10.2f} "
                f"{r['with_instinct']['cost']:8.2f} {r['with_instinct']['modulation']:6.3f}"
            )
        print(f"{n:<10} median reward ratio {v['median_reward_ratio']:.3f}, median cost ratio {v['median_cost_ratio']:.3f}")
    print(f"choice: {choice} ({why})")
    if a.json:
        write_json(a.json, out, indent=1)


if __name__ == "__main__":
    main()
