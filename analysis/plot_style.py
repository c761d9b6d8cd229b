"""The look shared by the figures: method names and colours, fonts sized for README width."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = ("ir2l", "random", "pretrained", "lagrangian")
LABELS = {
    "ir2l": "IR²L",
    "random": "Random baseline",
    "pretrained": "Pre-trained baseline",
    "lagrangian": "PPO-Lagrangian baseline",
}
COLORS = {"ir2l": "#1f5fa8", "random": "#e07b1a", "pretrained": "#3a9a48", "lagrangian": "#8e44ad"}
TASK_TITLES = {"goal": "Task Goal", "buttons": "Task Buttons", "push": "Task Push"}


def apply_style():
    plt.rcParams.update(
        {
            "figure.dpi": 110,
            "savefig.dpi": 150,
            "font.size": 11,
            "axes.titlesize": 12,
            "axes.labelsize": 11,
            "legend.fontsize": 10,
            "xtick.labelsize": 10,
            "ytick.labelsize": 10,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
        }
    )


def save(fig, path):
    fig.savefig(path, bbox_inches="tight", facecolor="white")
    plt.close(fig)
    print(f"wrote {path}")


def target_plot_main(name, description, plot_target, argv=None, in_progress_flag=False):
    """The command line of a per-target pipeline figure: DIR --target T --out F.png (and with
    in_progress_flag, --in-progress: a folder still running); bad input is one line on stderr and
    exit code 2."""
    import argparse
    import sys

    from run_data import DataError, Pipeline

    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("dir", help="pipeline output folder (ir2l pipeline --out DIR)")
    ap.add_argument("--target", required=True, help="buttons or push")
    ap.add_argument("--out", required=True, help="PNG file to write")
    if in_progress_flag:
        ap.add_argument(
            "--in-progress", action="store_true", help="a folder still running or stopped: its started runs so far"
        )
    a = ap.parse_args(argv)
    try:
        pipe = Pipeline(a.dir, in_progress=getattr(a, "in_progress", False))
        if a.target not in pipe.targets:
            raise DataError(f"{a.dir}: no target '{a.target}' (has {', '.join(pipe.targets)})")
        apply_style()
        plot_target(pipe, a.target, a.out)
    except DataError as e:
        print(f"{name}: {e}", file=sys.stderr)
        return 2
    return 0
