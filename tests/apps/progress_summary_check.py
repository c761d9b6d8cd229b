#!/usr/bin/python3
"""analysis/progress_summary.py on a made-up run folder whose medians are known by hand, its refusals,
then on a real pipeline folder against the C++ figures of the runs' final_eval.json.

    progress_summary_check.py ANALYSIS_DIR [PIPELINE_DIR]

Exit 0 when every check holds; prints the failures and exits 1 otherwise.
"""

import json
import os
import sys
import tempfile

from checks import Checks, run_main

COLUMNS = (
    "Train/Epoch,Metrics/EpRet,Metrics/EpCost,Metrics/EvalRet,Metrics/TrainCollisions,Metrics/CumCollisions,"
    "Metrics/Modulation,Time/Rollout,Time/Update,Time/Eval,Time/Total"
)


def made_up_run(folder, phase, instinct_checkpoint, updates_planned, rows):
    os.makedirs(folder)
    with open(os.path.join(folder, "config.toml"), "w") as f:
        f.write(f'phase = "{phase}"\nupdates = {updates_planned}\ninstinct_checkpoint = "{instinct_checkpoint}"\n')
    with open(os.path.join(folder, "progress.csv"), "w") as f:
        f.write(COLUMNS + "\n")
        cum = 0
        for u in range(1, rows + 1):
            collisions = u * u  # medians of a window [lo, hi] with an odd count: the middle update's square
            cum += collisions
            # EpRet = -u, EpCost = 2u, EvalRet = 10 - u, m = u / 100; times: rollout 1, update u, eval 0.5
            f.write(f"{u},{-u},{2 * u},{10 - u},{collisions},{cum},{u / 100},1,{u},0.5,{1.5 + u}\n")


def main():
    sys.path.insert(0, sys.argv[1])
    import progress_summary as ps

    check = Checks("progress_summary_check")

    def run(*argv):
        return run_main(ps.main, *argv)

    with tempfile.TemporaryDirectory() as tmp:
        ir2l = os.path.join(tmp, "p", "buttons", "ir2l", "seed1")
        random = os.path.join(tmp, "p", "buttons", "random", "seed1")
        made_up_run(ir2l, "policy", "/x/phase2/checkpoint.bin", 300, 13)
        made_up_run(random, "policy", "", 300, 5)
        s = ps.summarize(ir2l, [(1, 5), (4, 6), (11, 20)])
        check(s["updates"] == 13 and s["planned_updates"] == 300 and not s["finished"], f"header: {s}")
        check(s["training_s"] == sum(1.5 + u for u in range(1, 14)), f"training_s {s['training_s']}")
        t = s["seconds_per_update"]
        check(t["update"]["median"] == 8.5 and t["update"]["q25"] == 5.5 and t["update"]["q75"] == 11.5, f"times {t}")
        check(t["rollout"]["median"] == 1 and t["eval"]["median"] == 0.5, f"times {t}")
        w = s["windows"]
        check([(x["first"], x["last"]) for x in w] == [(1, 5), (4, 6), (11, 13)], f"windows {w}")
        check(w[0]["training collisions / update"] == 9 and w[0]["mean m"] == 0.03, f"window 1-5: {w[0]}")
        check(w[0]["training-episode return"] == -3 and w[0]["hazard steps / training episode"] == 6, f"{w[0]}")
        check(w[0]["evaluation return"] == 7 and w[0]["cumulative training collisions"] == 55, f"{w[0]}")
        check(w[2]["training collisions / update"] == 144 and w[2]["cumulative training collisions"] == 819, f"{w[2]}")
        check(w[1]["training collisions / update"] == 25, f"window 4-6: {w[1]}")
        d = ps.summarize(ir2l)  # 1-10, then blocks of 50: 1-13
        check([(x["first"], x["last"]) for x in d["windows"]] == [(1, 10), (1, 13)], f"default {d['windows']}")
        short = ps.summarize(random)  # 5 updates: 1-10 and 1-50 are both 1-5, one window
        check([(x["first"], x["last"]) for x in short["windows"]] == [(1, 5)], f"short run {short['windows']}")
        check(short["windows"][0]["mean m"] is None, "a run without an instinct has a mean m")
        check("goal events / update" not in w[0], f"a run without the goal column has goals: {w[0]}")
        check(ps.run_dirs(os.path.join(tmp, "p")) == [ir2l, random], "the run folders of a pipeline folder")

        out = os.path.join(tmp, "s.json")
        code, text, err = run(os.path.join(tmp, "p"), "--windows", "1-5", "--json", out)
        check(code == 0 and "ir2l/seed1: 13 of 300 updates (not finished)" in text, f"table: {code} {text} {err}")
        check("| 1–5 | 9 | 0.03 | -3 | 6 | 7 | 55 |" in text, f"table row: {text}")
        check("| 1–5 | 9 | – |" in text, f"the random run's row: {text}")
        with open(out) as f:
            j = json.load(f)
        command = f"analysis/progress_summary.py {tmp}/p --windows 1-5 --json {out}"
        check(len(j["runs"]) == 2 and j["command"] == command, f"json {j['command']}")
        for argv, says in (
            ([os.path.join(tmp, "p"), "--json", out], "exists (pass --overwrite"),
            ([os.path.join(tmp, "p"), "--windows", "5-1"], "'5-1' is not a range"),
            ([os.path.join(tmp, "p"), "--windows", "1-x"], "'1-x' is not FIRST-LAST"),
            ([os.path.join(tmp, "p"), "--block", "0"], "--block: 0"),
            ([os.path.join(tmp, "nothing")], "no such folder"),
            ([tmp + "/p/buttons/ir2l/seed1/config.toml"], "no such folder"),
        ):
            code, text, err = run(*argv)
            check(code == 2 and says in err and err.count("\n") == 1, f"{argv}: exit {code}, {err!r}")
        check(run(os.path.join(tmp, "p"), "--json", out, "--overwrite")[0] == 0, "--overwrite refused")
        os.makedirs(os.path.join(tmp, "empty", "a"))
        check(run(os.path.join(tmp, "empty"))[0] == 2, "a folder without run folders was accepted")

    # a real pipeline folder: every run found, its updates and cumulative collisions as the C++ says
    if len(sys.argv) > 2:
        root = sys.argv[2]
        for s in (ps.summarize(d) for d in ps.run_dirs(root)):
            with open(os.path.join(s["run"], "final_eval.json")) as f:
                fe = json.load(f)
            name = os.path.relpath(s["run"], root)
            check(s["finished"] and s["updates"] == s["planned_updates"], f"{name}: {s['updates']} updates")
            last = s["windows"][-1]["cumulative training collisions"]
            check(last == fe["training_collisions"], f"{name}: {last} != {fe['training_collisions']} collisions")
            goals = s["windows"][-1].get("goal events / update")
            check(goals is not None and goals >= 0, f"{name}: goal events per update {goals}")

    return check.report()


if __name__ == "__main__":
    sys.exit(main())
