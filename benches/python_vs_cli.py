"""The Python module against the command line on the same poses, one run after the other on
the same machine: wall time of each, median of --reps runs.

    .venv/bin/python benches/python_vs_cli.py [--reps 5] [--model k2_shoulder] [--grid th_elevation=5:120:0.05]

The command line runs `musclewrap sweep MODEL --grid ... --device cpu --check 0 --no-plots
--no-results-csv --quiet` (its whole run: load, evaluate, write the .npy files; its summary's
evaluate-and-write seconds are reported too); the module `Model.load(MODEL).sweep(grid=...,
device="cpu")` and `model.evaluate` of the same poses given as named columns.
"""

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import musclewrap as mw

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--model", default="k2_shoulder")
    ap.add_argument("--grid", default="th_elevation=5:120:0.05")
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "musclewrap"))
    args = ap.parse_args()
    name, spec = args.grid.split("=")
    start, stop, step = (float(v) for v in spec.split(":"))

    cli_wall, cli_eval, py_sweep, py_eval = [], [], [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(args.reps):
            t = time.perf_counter()
            subprocess.run(
                [args.cli, "sweep", args.model, "--grid", args.grid, "--device", "cpu", "--check", "0",
                 "--no-plots", "--no-results-csv", "--quiet", "--out", out],
                check=True, capture_output=True,
            )
            cli_wall.append(time.perf_counter() - t)
            cli_eval.append(json.loads((Path(out) / "summary.json").read_text())["seconds"]["evaluate_and_write"])
            cli_lengths = np.load(Path(out) / "lengths.npy")

            t = time.perf_counter()
            model = mw.Model.load(args.model)
            r = model.sweep(grid={name: (start, stop, step)}, device="cpu")
            py_sweep.append(time.perf_counter() - t)

            column = r.poses[:, model.coordinate_names.index(name)]
            t = time.perf_counter()
            e = model.evaluate({name: column}, moment_arms="swept", device="cpu")
            py_eval.append(time.perf_counter() - t)
    assert np.allclose(r.lengths, cli_lengths, rtol=1e-9, atol=0) and np.allclose(e.lengths, cli_lengths, rtol=1e-9, atol=0)
    n, lines = r.lengths.shape
    med = statistics.median
    print(f"{args.model}, {args.grid}: {n} poses x {lines} lines = {n * lines} evaluations, median of {args.reps} runs, CPU")
    print(f"  command line, whole run        {med(cli_wall):8.3f} s")
    print(f"  command line, evaluate + write {med(cli_eval):8.3f} s (summary.json)")
    print(f"  Model.load + sweep             {med(py_sweep):8.3f} s   {med(py_sweep) / med(cli_wall):.3f} x the command line's whole run")
    print(f"  evaluate (named columns)       {med(py_eval):8.3f} s   {med(py_eval) / med(cli_eval):.3f} x its evaluate + write")


if __name__ == "__main__":
    main()
