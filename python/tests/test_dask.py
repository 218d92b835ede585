"""The module under Dask: pose chunks mapped over a dask.distributed LocalCluster with the
pickled model, joined with ``musclewrap.concatenate``, equal to one ``evaluate`` of all the
poses; examples/dask/sweep_dask.py run as a user runs it; what ``concatenate`` refuses."""

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import musclewrap

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "dask" / "sweep_dask.py"

if os.environ.get("CI") == "true":
    import distributed  # python/requirements-test.txt has it: in CI its absence fails
else:
    distributed = pytest.importorskip("distributed", reason="pip install -r python/requirements-test.txt")


def load_example():
    spec = importlib.util.spec_from_file_location("sweep_dask", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


FIELDS = ("lengths", "status", "flags", "moment_arms", "poses", "rhythm")


def test_chunks_mapped_over_a_local_cluster_equal_one_evaluate(client):
    example = load_example()
    model = musclewrap.Model.load("k2_shoulder")
    poses = example.grid(10.0)
    whole = model.evaluate(poses, moment_arms="swept", device="cpu")
    mapped = example.sweep_on_dask(client, model, poses, chunks=7)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(mapped, name), getattr(whole, name), err_msg=name)
    # Again on the same cluster, as a user's later sweeps (the model scattered anew each time:
    # under one hashed key, Dask lost it on the second call of a loop).
    for chunks in (3, 5, 8):
        again = example.sweep_on_dask(client, model, poses, chunks=chunks)
        np.testing.assert_array_equal(again.lengths, whole.lengths)
    assert mapped.moment_arm_coordinates == whole.moment_arm_coordinates == ("th_elevation", "th_plane_of_elevation")
    assert len(mapped) == len(poses) == 156
    # The chunks ran in the workers' processes, not this one.
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids


def test_an_osim_model_travels_to_the_workers_as_its_text(client):
    das3 = ROOT.parent / "shared" / "models" / "das3" / "das3.osim"
    if not das3.exists():
        assert os.environ.get("CI") != "true", "CI must have ../shared/models/das3"
        pytest.skip(f"{das3} is not here")
    model = musclewrap.Model.load(das3)
    poses = {"EL_x": np.linspace(10.0, 120.0, 30), "GH_z": np.linspace(10.0, 60.0, 30)}
    whole = model.evaluate(poses, moment_arms="swept", device="cpu")
    chunks = [{n: v[a:b] for n, v in poses.items()} for a, b in ((0, 11), (11, 12), (12, 30))]
    futures = client.map(lambda p, m: m.evaluate(p, moment_arms="swept", device="cpu"), chunks, m=model)
    mapped = musclewrap.concatenate(client.gather(futures))
    for name in ("lengths", "status", "flags", "moment_arms", "poses"):
        np.testing.assert_array_equal(getattr(mapped, name), getattr(whole, name), err_msg=name)


def test_the_example_runs_as_a_script():
    env = dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), "--step", "20", "--chunks", "3"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert "42 poses x 79 lines in 3 chunks" in done.stdout, done.stdout


def test_concatenate_joins_chunks_of_one_evaluation_only(tmp_path):
    model = musclewrap.Model.load("garner_elbow")
    a = model.evaluate({"elbow_flexion": [10.0, 20.0]}, moment_arms="swept", device="cpu")
    b = model.evaluate({"elbow_flexion": [30.0]}, moment_arms="swept", device="cpu")
    whole = model.evaluate({"elbow_flexion": [10.0, 20.0, 30.0]}, moment_arms="swept", device="cpu")
    joined = musclewrap.concatenate([a, b])
    for name in ("lengths", "status", "flags", "moment_arms", "poses"):
        np.testing.assert_array_equal(getattr(joined, name), getattr(whole, name), err_msg=name)
    assert joined.rhythm is None and len(joined) == 3
    no_arms = model.evaluate({"elbow_flexion": [30.0]}, device="cpu")
    with pytest.raises(ValueError, match=r"evaluations\[1\]\.moment_arm_coordinates"):
        musclewrap.concatenate([a, no_arms])
    radians = model.evaluate({"elbow_flexion": [0.5]}, moment_arms="swept", degrees=False, device="cpu")
    with pytest.raises(ValueError, match=r"evaluations\[1\]\.degrees"):
        musclewrap.concatenate([a, radians])
    other = musclewrap.Model.load("k2_shoulder").evaluate({"th_elevation": [30.0]}, device="cpu")
    with pytest.raises(ValueError, match=r"evaluations\[1\]\.model_fingerprint"):
        musclewrap.concatenate([no_arms, other])
    # The same lines and coordinates, another model: refused by its fingerprint.
    text = (ROOT / "tests" / "data" / "arm.toml").read_text()
    moved = tmp_path / "arm.toml"
    moved.write_text(re.sub(r"radius = (-?[0-9.]+)", lambda m: f"radius = {float(m.group(1)) * 1.01!r}", text, count=1))
    arm, arm2 = musclewrap.Model.load(ROOT / "tests" / "data" / "arm.toml"), musclewrap.Model.load(moved)
    assert arm.fingerprint != arm2.fingerprint and arm.lines == arm2.lines
    name = arm.coordinate_names[-1]
    x, y = arm.evaluate({name: [10.0]}, device="cpu"), arm2.evaluate({name: [20.0]}, device="cpu")
    with pytest.raises(ValueError, match=r"evaluations\[1\]\.model_fingerprint"):
        musclewrap.concatenate([x, y])
    with pytest.raises(ValueError, match="no evaluations"):
        musclewrap.concatenate([])
    with pytest.raises(TypeError, match=r"evaluations\[1\] is a dict"):
        musclewrap.concatenate([a, {}])
