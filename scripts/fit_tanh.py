#!/usr/bin/python3
"""Fits the rational tanh of kernels/simd_tanh.h and prints its coefficients.

tanh(x) ~ x * P(x^2) / Q(x^2) on [0, C], C = 7.90531110763549805, P of degree 5 and Q of degree 3
with Q(0) = 1, minimizing the maximum relative error: linearized least squares on the relative
residual (x P - tanh(x) Q) / tanh(x), reweighted by 1 / |Q| of the previous iterate (Loeb's
iteration), on a dense grid with extra points near 0 and near C. Prints the coefficients of P and Q
in the variable t = x^2 (highest degree first, as the Horner code in simd_tanh.h uses them) and the
fit's maximum relative error in double precision. Usage: scripts/fit_tanh.py [deg_P deg_Q]
"""
import sys

import numpy as np

C = 7.90531110763549805


def fit(deg_p, deg_q, iterations=40):
    x = np.sort(np.concatenate([np.linspace(1e-4, C, 20000),
                                np.cos(np.linspace(0, np.pi / 2, 5000)) * C,
                                np.geomspace(1e-6, 1, 2000)]))
    s = (x / C) ** 2  # scaled variable for a well-conditioned system
    f = np.tanh(x)
    q_prev = np.ones_like(x)
    best = None
    for _ in range(iterations):
        a = np.hstack([x[:, None] * s[:, None] ** np.arange(deg_p + 1),
                       -(f[:, None] * s[:, None] ** np.arange(1, deg_q + 1))])
        w = 1.0 / (f * np.abs(q_prev))
        sol, *_ = np.linalg.lstsq(a * w[:, None], f * w, rcond=None)
        p, q = sol[:deg_p + 1], np.concatenate([[1.0], sol[deg_p + 1:]])
        qv = np.polyval(q[::-1], s)
        err = np.abs((x * np.polyval(p[::-1], s) / qv - f) / f).max()
        if best is None or err < best[2]:
            best = (p, q, err)
        q_prev = qv
    p, q, err = best
    # back to t = x^2: coefficient k is divided by C^(2k)
    p_t = [p[k] / C ** (2 * k) for k in range(len(p))]
    q_t = [q[k] / C ** (2 * k) for k in range(len(q))]
    return p_t, q_t, err


def main():
    deg_p, deg_q = (int(sys.argv[1]), int(sys.argv[2])) if len(sys.argv) == 3 else (5, 3)
    p, q, err = fit(deg_p, deg_q)
    print(f"P (t^{deg_p} .. t^0):", ", ".join(f"{v:.9e}f" for v in reversed(p)))
    print(f"Q (t^{deg_q} .. t^0):", ", ".join(f"{v:.9e}f" for v in reversed(q)))
    print(f"max relative error of the fit (double): {err:.3g}")


if __name__ == "__main__":
    main()
