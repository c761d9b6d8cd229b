#!/usr/bin/python3
"""analysis/compare_final_evals.py on made-up run folders whose figures are known by hand, its
refusals, then on a real pipeline folder's IR²L and random runs of one target and seed.

    compare_final_evals_check.py ANALYSIS_DIR [PIPELINE_DIR]

Exit 0 when every check holds; prints the failures and exits 1 otherwise.
"""

import json
import os
import sys
import tempfile

from checks import Checks, run_main


def made_up_run(folder, seed, returns, costs, goals):
    os.makedirs(folder)
    with open(os.path.join(folder, "config.toml"), "w") as f:
        f.write(f'task = "buttons"\ntask_preset = ""\nseed = {seed}\nfinal_eval_episodes = {len(returns)}\n')
    with open(os.path.join(folder, "final_eval.json"), "w") as f:
        json.dump({"episodes": len(returns), "returns": returns, "costs": costs, "goals": goals}, f)


def main():
    sys.path.insert(0, sys.argv[1])
    import compare_final_evals as cf

    check = Checks("compare_final_evals_check")

    def run(*argv):
        return run_main(cf.main, *argv)

    with tempfile.TemporaryDirectory() as tmp:
        a, b = os.path.join(tmp, "a"), os.path.join(tmp, "b")
        made_up_run(a, 1, [1, 2, 3, 4, 5], [0, 0, 3, 0, 1], [1, 1, 1, 1, 1])
        made_up_run(b, 1, [2, 4, 6, 8, 11], [0, 0, 3, 0, 1], [2, 0, 1, 3, 1])
        res = cf.compare(a, b)
        r = res["figures"]["return"]
        # differences 1, 2, 3, 4, 6: all positive, so exact p = 2 / 2^5, r = +1
        check(r["a"]["median"] == 3 and r["b"]["median"] == 6 and r["median_difference"] == 3, f"return {r}")
        check(abs(r["ratio_of_means"] - 31 / 15) < 1e-12, f"ratio {r['ratio_of_means']}")
        w = r["wilcoxon"]
        check(w["n"] == 5 and abs(w["p_value"] - 0.0625) < 1e-12 and w["rank_biserial"] == 1.0, f"wilcoxon {w}")
        h = res["figures"]["hazard_steps"]["wilcoxon"]
        check(h["n"] == 0 and h["p_value"] == 1.0, f"equal hazard steps: {h}")
        g = res["figures"]["goals"]["wilcoxon"]  # differences +1, -1, +2: ranks 1.5, 1.5, 3
        check(g["n"] == 3 and g["w_plus"] == 4.5 and abs(g["rank_biserial"] - 0.5) < 1e-12, f"goals {g}")

        out = os.path.join(tmp, "c.json")
        code, text, err = run(a, b, "--json", out)
        check(code == 0 and "5 episodes on the same layouts (task buttons, seed 1)" in text, f"{code} {text} {err}")
        check("return" in text and "0.0625" in text and err == f"wrote {out}\n", f"table: {text} {err!r}")
        with open(out) as f:
            j = json.load(f)
        check(j["command"] == f"analysis/compare_final_evals.py {a} {b} --json {out}", f"command {j['command']}")
        other_seed, short = os.path.join(tmp, "s2"), os.path.join(tmp, "short")
        made_up_run(other_seed, 2, [1, 2, 3, 4, 5], [0] * 5, [0] * 5)
        made_up_run(short, 1, [1, 2, 3, 4], [0] * 4, [0] * 4)
        os.makedirs(os.path.join(tmp, "unfinished"))
        with open(os.path.join(tmp, "unfinished", "config.toml"), "w") as f:
            f.write('task = "buttons"\ntask_preset = ""\nseed = 1\nfinal_eval_episodes = 5\n')
        for argv, says in (
            ([a, b, "--json", out], "exists (pass --overwrite"),
            ([a, other_seed], "seed 1 against 2"),
            ([a, short], "final_eval_episodes 5 against 4"),
            ([a, os.path.join(tmp, "unfinished")], "no such file (the run has not finished)"),
            ([a, os.path.join(tmp, "nothing")], "no such folder"),
            ([a, tmp], "config.toml: no such file"),
        ):
            code, text, err = run(*argv)
            check(code == 2 and says in err and err.count("\n") == 1, f"{argv}: exit {code}, {err!r}")
        check(run(a, b, "--json", out, "--overwrite")[0] == 0, "--overwrite refused")

    # a real pipeline folder: IR2L against the random baseline of the first target and seed
    if len(sys.argv) > 2:
        root = sys.argv[2]
        with open(os.path.join(root, "summary.json")) as f:
            summary = json.load(f)
        target, seed = next(iter(summary["results"])), summary["seeds"][0]
        ir2l, random = (os.path.join(root, target, m, f"seed{seed}") for m in ("ir2l", "random"))
        code, text, err = run(ir2l, random)
        with open(os.path.join(ir2l, "final_eval.json")) as f:
            n = json.load(f)["episodes"]
        check(code == 0 and f"{n} episodes on the same layouts (task {target}, seed {seed})" in text, f"{text} {err}")
        res = cf.compare(ir2l, random)
        check(res["figures"]["return"]["wilcoxon"]["n"] <= n, f"pairs {res['figures']['return']['wilcoxon']}")
        check(run(ir2l, os.path.join(root, "phase2"))[0] == 2, "a Phase-2 run was paired with a transfer run")

    return check.report()


if __name__ == "__main__":
    sys.exit(main())
