"""ir2l.VectorEnv.step against `ir2l rollout --policy random` in the same run: env steps/s of
Task Goal (or --task) at 4,096 worlds. The rollout prints two figures: inside BatchEnv::step only,
and its whole loop (action sampling and bookkeeping); VectorEnv is timed over whole step() calls
(argument checks, the simulator, the transpose to (N, 92), fresh arrays, the info dict) with
uniform random actions drawn beforehand, fresh each step. Runs alternate (rollout, Python, ...), median of --repeats.

    OMP_WAIT_POLICY=PASSIVE PYTHONPATH=build/py/python .venv/bin/python python/bench/bench_vector_env.py \
        --ir2l build/py/apps/ir2l [--worlds 4096 --steps 300 --threads 2 --repeats 3]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import time

import numpy as np

import ir2l


def rollout(args) -> tuple[float, float]:
    out = subprocess.run([args.ir2l, "rollout", "--task", args.task, "--worlds", str(args.worlds), "--steps",
                          str(args.steps), "--policy", "random", "--threads", str(args.threads)],
                         check=True, capture_output=True, text=True).stdout
    m = re.search(r"env steps/s: ([0-9.e+]+) \(step\(\) only.*bookkeeping: ([0-9.e+]+)", out)
    return float(m.group(1)), float(m.group(2))


def python_steps(args) -> float:
    env = ir2l.VectorEnv(args.task, num_envs=args.worlds, seed=0, num_threads=args.threads,
                         autoreset_mode=args.autoreset)
    env.reset()
    rng = np.random.default_rng(0)
    # fresh uniform actions every step, as the rollout's random policy (a repeating cycle would
    # make the robots drift and push the box more: a different workload)
    actions = rng.uniform(-1, 1, (args.steps, args.worlds, 2)).astype(np.float32)
    t0 = time.perf_counter()
    for t in range(args.steps):
        env.step(actions[t])
    dt = time.perf_counter() - t0
    env.close()
    return args.worlds * args.steps / dt


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ir2l", default="build/py/apps/ir2l")
    p.add_argument("--task", default="goal")
    p.add_argument("--worlds", type=int, default=4096)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--autoreset", default="next_step")
    args = p.parse_args()
    inner, loop, py = [], [], []
    for _ in range(args.repeats):
        a, b = rollout(args)
        inner.append(a)
        loop.append(b)
        py.append(python_steps(args))
    mi, ml, mp = statistics.median(inner), statistics.median(loop), statistics.median(py)
    print(f"task {args.task}, {args.worlds} worlds x {args.steps} steps, {args.threads} threads, "
          f"median of {args.repeats}")
    print(f"ir2l rollout, BatchEnv::step only : {mi / 1e6:7.3f} M env steps/s  (runs: "
          + ", ".join(f"{x / 1e6:.3f}" for x in inner) + ")")
    print(f"ir2l rollout, whole loop          : {ml / 1e6:7.3f} M env steps/s  (runs: "
          + ", ".join(f"{x / 1e6:.3f}" for x in loop) + ")")
    print(f"ir2l.VectorEnv.step ({args.autoreset}) : {mp / 1e6:7.3f} M env steps/s  (runs: "
          + ", ".join(f"{x / 1e6:.3f}" for x in py) + ")")
    print(f"VectorEnv / rollout step-only: {100 * mp / mi:.0f} %   VectorEnv / rollout loop: {100 * mp / ml:.0f} %")


if __name__ == "__main__":
    main()
