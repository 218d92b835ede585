"""A musclewrap sweep mapped over a Dask cluster.

The poses are cut into chunks; each chunk is evaluated on a worker with the model (pickled:
it travels as its name or its file's text, not its arrays), and the chunks' evaluations are
joined in order with ``musclewrap.concatenate``: the same numbers as one ``evaluate`` of all
the poses.

    python examples/dask/sweep_dask.py                        # a LocalCluster of 2 workers
    python examples/dask/sweep_dask.py --scheduler tcp://host:8786 --chunks 64 --step 1

Needs ``pip install dask distributed`` beside the module (tools/setup.sh installs both in .venv).
"""

from __future__ import annotations

import argparse
import time
from typing import Sequence

import numpy as np
import pandas as pd

import musclewrap


def grid(step: float) -> pd.DataFrame:
    """The K2 shoulder's humerus over elevation and plane of elevation, ``step`` degrees apart."""
    elevation, plane = np.meshgrid(np.arange(5.0, 120.0 + 1e-9, step), np.arange(-30.0, 90.0 + 1e-9, step), indexing="ij")
    return pd.DataFrame({"th_elevation": elevation.ravel(), "th_plane_of_elevation": plane.ravel()})


def evaluate_chunk(poses: pd.DataFrame, model: musclewrap.Model) -> musclewrap.Evaluation:
    """One worker's chunk (moment arms about the coordinates the poses give), on the CPU: a
    worker process has threads of its own, and a GPU per worker is the cluster's to give."""
    return model.evaluate(poses, moment_arms="swept", device="cpu")


def sweep_on_dask(client, model: musclewrap.Model, poses: pd.DataFrame, chunks: int) -> musclewrap.Evaluation:
    """Evaluates ``poses`` in ``chunks`` contiguous chunks on ``client``'s workers and joins them
    in order."""
    bounds = np.linspace(0, len(poses), chunks + 1).astype(int)
    parts: Sequence[pd.DataFrame] = [poses.iloc[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    # Sent once to every worker; a key of its own (hash=False), since scattering the same
    # model again under its hashed key while an earlier call's future is being released makes
    # Dask lose it ("lost dependencies").
    shipped = client.scatter(model, broadcast=True, hash=False)
    futures = client.map(evaluate_chunk, parts, model=shipped)
    return musclewrap.concatenate(client.gather(futures))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", default="k2_shoulder", help="an embedded model's name or a model file")
    parser.add_argument("--scheduler", help="a running Dask scheduler's address (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=2, help="the LocalCluster's worker processes")
    parser.add_argument("--chunks", type=int, default=8, help="pose chunks to map")
    parser.add_argument("--step", type=float, default=5.0, help="the grid's step, degrees")
    args = parser.parse_args()

    from dask.distributed import Client, LocalCluster

    model = musclewrap.Model.load(args.model)
    poses = grid(args.step)
    if args.scheduler:
        client, cluster = Client(args.scheduler), None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        started = time.perf_counter()
        result = sweep_on_dask(client, model, poses, args.chunks)
        seconds = time.perf_counter() - started
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{len(result)} poses x {result.lengths.shape[1]} lines in {args.chunks} chunks: {seconds:.3f} s")
    print(f"moment arms about {list(result.moment_arm_coordinates)}; adapter {result.adapter or 'CPU (f64)'}")
    wrapped = (result.status == musclewrap.STATUS.index("wrapped")).mean()
    print(f"wrapped: {100 * wrapped:.1f} % of the (pose, line) pairs")


if __name__ == "__main__":
    main()
