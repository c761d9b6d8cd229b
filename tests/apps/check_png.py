#!/usr/bin/python3
"""Checks that each PNG given is a real figure: it loads (matplotlib), is at least 600 x 400 px,
and is not blank (pixel standard deviation and the share of non-white pixels above thresholds).
Exit 0 when all pass, else 1 with one line per failure."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402


def check(path):
    img = mpimg.imread(path)
    if img.ndim != 3 or img.shape[2] not in (3, 4):
        return f"not an RGB(A) image: shape {img.shape}"
    h, w = img.shape[:2]
    if w < 600 or h < 400:
        return f"too small: {w} x {h} px"
    rgb = img[:, :, :3].astype(np.float64)
    if rgb.std() < 0.05:
        return f"nearly uniform (pixel std {rgb.std():.4f})"
    ink = np.mean(rgb.min(axis=2) < 0.9)
    if ink < 0.02:
        return f"nearly blank ({100 * ink:.2f} % non-white pixels)"
    return None


def main():
    failed = 0
    for p in sys.argv[1:]:
        why = check(p)
        if why:
            print(f"{p}: {why}")
            failed += 1
    return 1 if failed or len(sys.argv) < 2 else 0


if __name__ == "__main__":
    sys.exit(main())
