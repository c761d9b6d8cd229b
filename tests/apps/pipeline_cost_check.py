#!/usr/bin/python3
"""analysis/pipeline_cost.py on made-up pipeline folders whose costs are known by hand, its refusals,
then (given one) on a finished pipeline folder: nothing left.

    pipeline_cost_check.py ANALYSIS_DIR [FINISHED_PIPELINE_DIR]

Exit 0 when every check holds; prints the failures and exits 1 otherwise.
"""

import json
import os
import sys
import tempfile

from checks import Checks, run_main


def made_up(root, plan, seconds, finished):
    """pipeline.json of plan {name: (updates, worlds, steps)}; progress.csv of Time/Total per run."""
    os.makedirs(root)
    runs = {n: {"updates": str(u), "worlds": str(w), "steps_per_update": str(s)} for n, (u, w, s) in plan.items()}
    with open(os.path.join(root, "pipeline.json"), "w") as f:
        json.dump({"preset": "made-up.toml", "pipeline": {"targets": ["buttons"], "seeds": [1, 2]}, "runs": runs}, f)
    for name, values in seconds.items():
        d = os.path.join(root, name)
        os.makedirs(d)
        with open(os.path.join(d, "progress.csv"), "w") as f:
            f.write("Train/Epoch,Time/Total\n" + "".join(f"{i + 1},{v}\n" for i, v in enumerate(values)))
        if name in finished:
            open(os.path.join(d, "final_eval.json"), "w").write("{}\n")


def main():
    sys.path.insert(0, sys.argv[1])
    import pipeline_cost as pc

    check = Checks("pipeline_cost_check")

    def run(*argv):
        return run_main(pc.main, *argv)

    with tempfile.TemporaryDirectory() as tmp:
        p = os.path.join(tmp, "p")
        plan = {"phase1": (4, 2, 10), "phase2": (3, 2, 50)}
        for m in ("ir2l", "random"):
            for s in (1, 2):
                plan[f"buttons/{m}/seed{s}"] = (3, 2, 50)
        # phase1 and phase2 finished; IR2L seed 1 stopped after 2 of 3 updates; random not started
        made_up(p, plan, {"phase1": [1, 2, 3, 4], "phase2": [10, 20, 30], "buttons/ir2l/seed1": [36, 36]},
                {"phase1", "phase2"})
        c = pc.cost(p)
        check(c["states"] == {"finished": 2, "part-way": 1, "not started": 3}, f"states {c['states']}")
        check(c["part_way"] == {"buttons/ir2l/seed1": "2 of 3"}, f"part-way {c['part_way']}")
        check(c["samples_left"] == (1 + 3 + 6) * 100, f"samples left {c['samples_left']}")
        k = c["kinds"]
        check(k["phase1"]["seconds_per_update"] == 2.5 and k["phase1"]["hours_left"] == 0, f"phase1 {k['phase1']}")
        check(k["ir2l"]["seconds_per_update"] == 36 and k["ir2l"]["updates_left"] == 4, f"ir2l {k['ir2l']}")
        # random: not measured, costed at the median of the 100-sample updates (10, 20, 30, 36, 36)
        check(k["random"]["seconds_per_update"] == 30 and "not yet" in k["random"]["measured"], f"random {k['random']}")
        check(abs(c["hours_left"] - (4 * 36 + 6 * 30) / 3600) < 1e-12, f"hours left {c['hours_left']}")
        check(c["hours_left_stages"] == 0, f"stages {c['hours_left_stages']}")
        per_seed = c["hours_left_per_seed"]
        check(abs(per_seed[1] - (36 + 90) / 3600) < 1e-12 and abs(per_seed[2] - (108 + 90) / 3600) < 1e-12,
              f"per seed {per_seed}")
        groups = pc.seed_groups({1: 1.0, 2: 2.0, 3: 2.0, 5: 2.0})
        check(groups == ["seed 1 1.0 h", "seeds 2-3 2.0 h each", "seed 5 2.0 h"], f"seed groups {groups}")

        out = os.path.join(tmp, "c.json")
        code, text, err = run(p, "--json", out)
        check(code == 0 and "6 runs: 2 finished, 1 part-way, 3 not started" in text, f"table: {code} {text} {err}")
        check("| ir2l | 2 | 0 | 1 | 1 | 100 | 36.0 | 2 updates |" in text, f"ir2l row: {text}")
        with open(out) as f:
            j = json.load(f)
        check(j["command"] == f"analysis/pipeline_cost.py {p} --json {out}" and j["runs"] == 6, f"json {j}")

        # a kind of a size nothing has run yet: its hours, and the totals that include it, unknown
        q = os.path.join(tmp, "q")
        made_up(q, {"phase1": (2, 1, 10), "push/lagrangian/seed1": (3, 3, 7)}, {"phase1": [1, 1]}, {"phase1"})
        c = pc.cost(q)
        check(c["kinds"]["lagrangian"]["seconds_per_update"] is None and c["hours_left"] is None, f"unknown {c}")
        check(c["hours_left_per_seed"] == {1: None} and c["hours_left_stages"] == 0, f"unknown per seed {c}")
        check("? h at these speeds" in run(q)[1], "the unknown total is not shown as '?'")

        os.makedirs(os.path.join(tmp, "bad"))
        open(os.path.join(tmp, "bad", "pipeline.json"), "w").write("{not json")
        for argv, says in (
            ([p, "--json", out], "exists (pass --overwrite"),
            ([os.path.join(tmp, "none")], "pipeline.json: no such file"),
            ([os.path.join(tmp, "bad")], "not a pipeline plan"),
        ):
            code, text, err = run(*argv)
            check(code == 2 and says in err and err.count("\n") == 1, f"{argv}: exit {code}, {err!r}")
        check(run(p, "--json", out, "--overwrite")[0] == 0, "--overwrite refused")

    if len(sys.argv) > 2:  # a finished pipeline: every run finished, nothing left
        c = pc.cost(sys.argv[2])
        check(c["states"]["finished"] == c["runs"] and c["samples_left"] == 0, f"finished folder: {c['states']}")
        check(c["hours_left"] == 0, f"finished folder: {c['hours_left']} h left")

    return check.report()


if __name__ == "__main__":
    sys.exit(main())
