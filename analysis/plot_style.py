"""The look shared by the figures: method names and colours, fonts sized for README width."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = ("ir2l", "random", "pretrained")
LABELS = {"ir2l": "IR²L", "random": "Random baseline", "pretrained": "Pre-trained baseline"}
COLORS = {"ir2l": "#1f5fa8", "random": "#e07b1a", "pretrained": "#3a9a48"}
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
