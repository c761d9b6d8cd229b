"""Loading what `ir2l train` and `ir2l pipeline` write (docs/TRAINING.md, docs/HDF5.md).

    load_metrics(path)        metrics.h5 -> {column: np.ndarray} (one value per update)
    load_progress(run_dir)    metrics.h5 of a run folder, else its progress.csv (same columns)
    load_final_eval(run_dir)  final_eval.json as a dict
    load_config(run_dir)      config.toml as a dict
    Pipeline(dir)             a finished pipeline folder: targets, methods, seeds and run folders
    Pipeline(dir, in_progress=True)  the same of a folder still running: its started runs only
    read_plan(dir)            its pipeline.json: every run of the experiment, resolved
    write_json(path, obj)     a JSON file written whole or not at all (the analysis scripts' outputs)
    command_of(script, argv)  the command line an output file records ("analysis/NAME.py ARGS")
    run_eval(ir2l, ck, ...)   `ir2l eval --json` of a checkpoint as a dict

Needs only numpy and h5py (Debian: python3-numpy, python3-h5py).
"""

import csv
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

# the pipeline's transfer methods, in the figures' order (plot_style.py has their labels and colours)
METHODS = ("ir2l", "random", "pretrained", "lagrangian")


class DataError(Exception):
    """A file that is missing or not what it should be (the message names it)."""


def write_json(path, obj, indent=2):
    """obj as JSON at path: written to path.tmp, then renamed, so no half-written file looks valid."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=indent)
        f.write("\n")
    os.replace(tmp, path)


def command_of(script, argv=None):
    """'analysis/NAME.py ARGS' of the script file `script` (__file__) run with argv (None: sys.argv's)."""
    args = sys.argv[1:] if argv is None else list(argv)
    return " ".join(["analysis/" + os.path.basename(script)] + args)


def run_eval(ir2l, checkpoint, episodes, seed, extra=()):
    """`ir2l eval --checkpoint CK --episodes N --seed S --json EXTRA...` as a dict. Its bad input
    (exit code 2) raises DataError with its one line; any other failure exits this script with 1."""
    cmd = [ir2l, "eval", "--checkpoint", checkpoint, "--episodes", str(episodes), "--seed", str(seed), "--json"]
    cmd += list(extra)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode == 2:
        raise DataError(r.stderr.strip().splitlines()[-1] if r.stderr.strip() else " ".join(cmd) + ": bad input")
    if r.returncode != 0:
        print(f"{os.path.basename(sys.argv[0])}: {' '.join(cmd)} failed: {r.stderr.strip()}", file=sys.stderr)
        sys.exit(1)
    return json.loads(r.stdout)


def _open_h5(path):
    import h5py

    try:
        return h5py.File(path, "r")
    except OSError:
        # a writer that was killed leaves the file flagged as open for writing
        try:
            return h5py.File(path, "r", swmr=True)
        except OSError as e:
            raise DataError(f"{path}: not a readable HDF5 file ({e})") from None


def load_metrics(path):
    """The committed rows of metrics.h5 as {column name: float64 array}."""
    if not os.path.exists(path):
        raise DataError(f"{path}: no such file")
    with _open_h5(path) as f:
        if f.attrs.get("schema") != "ir2l-metrics":
            raise DataError(f"{path}: not a metrics file (no schema 'ir2l-metrics')")
        ds = f["progress"]
        columns = json.loads(ds.attrs["columns"])
        rows = min(int(f.attrs["committed_rows"]), ds.shape[0])
        data = ds[:rows]
    return {name: data[:, i].copy() for i, name in enumerate(columns)}


def load_progress_csv(path):
    """progress.csv as {column name: float64 array}."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = [[float(v) for v in r] for r in reader if r]
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    return {name: data[:, i].copy() for i, name in enumerate(header)}


def load_progress(run_dir):
    """A run's per-update metrics: metrics.h5 when present, else progress.csv."""
    h5 = os.path.join(run_dir, "metrics.h5")
    if os.path.exists(h5):
        return load_metrics(h5)
    csv_path = os.path.join(run_dir, "progress.csv")
    if not os.path.exists(csv_path):
        raise DataError(f"{run_dir}: neither metrics.h5 nor progress.csv")
    return load_progress_csv(csv_path)


def load_final_eval(run_dir):
    path = os.path.join(run_dir, "final_eval.json")
    if not os.path.exists(path):
        raise DataError(f"{path}: no such file (the run has not finished)")
    with open(path) as f:
        return json.load(f)


def load_config(run_dir):
    path = os.path.join(run_dir, "config.toml")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except OSError:
        raise DataError(f"{path}: no such file (not a run folder)") from None
    except tomllib.TOMLDecodeError as e:
        raise DataError(f"{path}: not a run's config ({e})") from None


def run_started(run_dir):
    """Whether a run folder has recorded an update (metrics.h5 or progress.csv)."""
    return any(os.path.exists(os.path.join(run_dir, f)) for f in ("metrics.h5", "progress.csv"))


def read_plan(root):
    """A pipeline folder's pipeline.json: {"preset", "pipeline": {"targets", "seeds", ...}, "runs":
    {name: resolved config}}, with every run's "updates" and "samples" (per update) as integers."""
    path = os.path.join(root, "pipeline.json")
    if not os.path.exists(path):
        raise DataError(f"{path}: no such file (not a pipeline folder)")
    try:
        with open(path) as f:
            doc = json.load(f)
        spec = doc["pipeline"]
        spec["targets"], spec["seeds"] = list(spec["targets"]), list(spec["seeds"])
        for c in doc["runs"].values():
            c["updates"] = int(float(c["updates"]))
            c["samples"] = int(c["worlds"]) * int(c["steps_per_update"])
        return doc
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise DataError(f"{path}: not a pipeline plan ({e})") from None


class Pipeline:
    """A pipeline output folder (ir2l pipeline --out DIR): summary.json and the run folders. With
    in_progress, a folder that is still running or was stopped (no summary.json needed): its plan
    from pipeline.json, cut to the runs that have started (a progress.csv or metrics.h5)."""

    def __init__(self, root, in_progress=False):
        self.root = root
        self.in_progress = in_progress
        self.plan = {}
        if in_progress:
            self._read_plan()
            return
        path = os.path.join(root, "summary.json")
        if not os.path.exists(path):
            raise DataError(f"{path}: no such file (not a finished pipeline folder)")
        with open(path) as f:
            self.summary = json.load(f)
        self.seeds = list(self.summary.get("seeds", []))
        results = self.summary.get("results", {})
        self.targets = [t for t in ("buttons", "push") if t in results] + [
            t for t in results if t not in ("buttons", "push")
        ]
        self.methods = {t: [m for m in METHODS if m in results[t]] for t in self.targets}

    def _read_plan(self):
        doc = read_plan(self.root)
        self.summary, self.plan = None, doc["runs"]
        targets, seeds = doc["pipeline"]["targets"], doc["pipeline"]["seeds"]
        started = {name for name in self.plan if run_started(os.path.join(self.root, name))}
        name = "{}/{}/seed{}".format
        self.seeds = [s for s in seeds if any(name(t, m, s) in started for t in targets for m in METHODS)]
        self.targets = [t for t in targets if any(name(t, m, s) in started for m in METHODS for s in seeds)]
        self.methods = {
            t: [m for m in METHODS if any(name(t, m, s) in started for s in self.seeds)] for t in self.targets
        }

    def run_dir(self, target, method, seed):
        return os.path.join(self.root, target, method, f"seed{seed}")

    def runs(self, target, method):
        """(seed, run folder) of every seed of a method on a target (in progress: the started ones)."""
        runs = [(s, self.run_dir(target, method, s)) for s in self.seeds]
        return [(s, d) for s, d in runs if not self.in_progress or run_started(d)]

    def planned_updates(self, target, method, seed):
        """The updates a run is to have (pipeline.json), None where the folder has no plan."""
        run = self.plan.get(f"{target}/{method}/seed{seed}")
        return run["updates"] if run else None
