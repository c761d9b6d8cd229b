#!/usr/bin/python3
"""Per-figure medians (and min..max) over several `ir2l bench --csv` runs of one machine.

    /usr/bin/python3 bench/median_runs.py RUN1.csv RUN2.csv ... [--out MACHINE.csv] [--markdown]

These shared VMs vary by tens of percent from one minute to the next (the measured FMA peak itself
moved between 271 and 384 GFLOP/s within 15 minutes here), so the committed per-machine CSV is the
median of whole bench runs, figure by figure; --markdown prints the table of bench/README.md.
A figure missing from some runs (older binaries) is the median of the runs that have it.
"""
import argparse
import csv
import statistics
import sys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="CSV files written by `ir2l bench --csv`")
    ap.add_argument("--out", help="write the medians in the same CSV format")
    ap.add_argument("--markdown", action="store_true", help="print a markdown table: median (min..max)")
    a = ap.parse_args(argv)
    figures = {}  # name -> {"rows": [...], "limit": ..., "threads": ..., "cpu": ...}
    for path in a.runs:
        try:
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            print(f"median_runs: {path}: {e.strerror}", file=sys.stderr)
            return 2
        for i, r in enumerate(rows, start=2):
            try:
                vals = {k: float(r[k]) for k in ("fast", "plain", "ratio", "fraction_of_limit")}
            except (KeyError, ValueError, TypeError):
                print(f"median_runs: {path}:{i}: not a row of `ir2l bench --csv`", file=sys.stderr)
                return 2
            e = figures.setdefault(r["figure"], {"rows": [], "limit": r["limit"], "threads": r["threads"], "cpu": r["cpu"]})
            e["rows"].append(vals)
    if a.out:
        with open(a.out, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["figure", "fast", "plain", "ratio", "fraction_of_limit", "limit", "threads", "cpu", "runs"])
            for name, e in figures.items():
                med = [statistics.median(v[k] for v in e["rows"]) for k in ("fast", "plain", "ratio", "fraction_of_limit")]
                w.writerow([name, *med, e["limit"], e["threads"], e["cpu"], len(e["rows"])])
    if a.markdown:
        def cell(e, k, fmt):
            v = [r[k] for r in e["rows"]]
            return f"{fmt(statistics.median(v))} ({fmt(min(v))}..{fmt(max(v))})"
        num = lambda x: f"{x:.3g}"  # noqa: E731
        pct = lambda x: f"{100 * x:.0f} %"  # noqa: E731
        print("| figure | fast | plain twin | ratio | of limit | limit | runs |")
        print("|---|---|---|---|---|---|---|")
        for name, e in figures.items():
            print(f"| {name} | {cell(e, 'fast', num)} | {cell(e, 'plain', num)} | {cell(e, 'ratio', num)} | "
                  f"{cell(e, 'fraction_of_limit', pct)} | {e['limit']} | {len(e['rows'])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
