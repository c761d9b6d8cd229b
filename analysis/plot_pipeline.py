#!/usr/bin/python3
"""Every figure of a pipeline folder into DIR/plots/ (what `ir2l pipeline` runs at its end):

    <target>_training.png    training curves (plot_training.py; paper: fig_*_training_reward)
    <target>_results.png     final-result box plots (plot_results.py; paper: fig_*_results)
    <target>_trajectory.png  IR²L's recorded evaluation episode (plot_trajectory.py; paper:
                             fig_push_trajectory), from <target>/ir2l/seed<first>/eval_episode.h5

    /usr/bin/python3 analysis/plot_pipeline.py DIR [--out DIR/plots]
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_results  # noqa: E402
import plot_training  # noqa: E402
import plot_trajectory  # noqa: E402
from plot_style import TASK_TITLES, apply_style  # noqa: E402
from run_data import DataError, Pipeline  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="pipeline output folder (ir2l pipeline --out DIR)")
    ap.add_argument("--out", help="folder for the PNGs (default DIR/plots)")
    a = ap.parse_args(argv)
    out = a.out or os.path.join(a.dir, "plots")
    try:
        pipe = Pipeline(a.dir)
        os.makedirs(out, exist_ok=True)
        apply_style()
        for target in pipe.targets:
            plot_training.plot_target(pipe, target, os.path.join(out, f"{target}_training.png"))
            plot_results.plot_target(pipe, target, os.path.join(out, f"{target}_results.png"))
            if "ir2l" in pipe.methods[target] and pipe.seeds:
                episode = os.path.join(pipe.run_dir(target, "ir2l", pipe.seeds[0]), "eval_episode.h5")
                if os.path.exists(episode):
                    title = f"{TASK_TITLES.get(target, target)}: IR²L (seed {pipe.seeds[0]}), final evaluation episode"
                    plot_trajectory.plot_episode(episode, os.path.join(out, f"{target}_trajectory.png"), title=title)
                else:
                    print(f"no {episode}: {target}_trajectory.png not drawn")
    except DataError as e:
        print(f"plot_pipeline: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
