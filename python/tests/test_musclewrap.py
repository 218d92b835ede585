"""The Python module against the command line's own outputs, its dtypes and shapes, its errors,
pickling, threads and the GIL.

The command line is the release binary the set-up builds (target/release/musclewrap, or
$MUSCLEWRAP_CLI); DAS3 is read from ../shared/models/das3 (or $MUSCLEWRAP_DAS3).
"""

from __future__ import annotations

import csv
import json
import os
import pickle
import shutil
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import musclewrap as mw

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("MUSCLEWRAP_CLI", ROOT / "target" / "release" / "musclewrap"))
DAS3 = Path(os.environ.get("MUSCLEWRAP_DAS3", ROOT.parent / "shared" / "models" / "das3"))

# The K2 sweep's poses, fed back, leave some girdle ranges (as the command line warns too):
# the warning itself is tested where it is meant.
pytestmark = pytest.mark.filterwarnings("ignore:musclewrap.*outside its range:UserWarning")

# Lines whose answer comes from a closed form agree to 1e-12 of their length, those with an
# iterative solve (the ellipsoid's geodesics, the double and capped cylinders) to 1e-9.
CLOSED_FORM = 1e-12
ITERATIVE = 1e-9


def cli(*args: str) -> subprocess.CompletedProcess:
    if not CLI.exists():
        pytest.fail(f"{CLI} is missing: build it first (cargo build --release --locked), or set MUSCLEWRAP_CLI")
    done = subprocess.run([str(CLI), *args], capture_output=True, text=True)
    assert done.returncode == 0, f"musclewrap {' '.join(args)} failed:\n{done.stderr}"
    return done


def cli_sweep(out: Path, *args: str) -> Path:
    cli("sweep", *args, "--device", "cpu", "--out", str(out), "--no-plots", "--quiet")
    return out


def tolerances(lines_csv: Path) -> np.ndarray:
    """Per line, the relative tolerance its obstacle set allows."""
    with open(lines_csv, newline="") as f:
        sets = [row["obstacle_set"] for row in csv.DictReader(f)]
    iterative = ("ellipsoid", "double_cylinder", "capped_cylinder")
    return np.array([ITERATIVE if any(k in s for k in iterative) else CLOSED_FORM for s in sets])


def assert_lengths(ours: np.ndarray, theirs: np.ndarray, rtol: np.ndarray) -> None:
    assert ours.shape == theirs.shape
    err = np.abs(ours - theirs) / np.maximum(np.abs(theirs), 1e-300)
    assert np.all(err <= rtol[None, :]), f"largest relative difference {err.max():.3e}"


@pytest.fixture(scope="module")
def k2() -> mw.Model:
    return mw.Model.load("k2_shoulder")


@pytest.fixture(scope="module")
def k2_cli(tmp_path_factory) -> Path:
    return cli_sweep(tmp_path_factory.mktemp("k2"))


def test_the_default_sweep_equals_the_command_lines(k2, k2_cli):
    r = k2.sweep(device="cpu")
    rtol = tolerances(k2_cli / "lines.csv")
    assert_lengths(r.lengths, np.load(k2_cli / "lengths.npy"), rtol)
    assert np.array_equal(r.status, np.load(k2_cli / "status.npy"))
    assert np.array_equal(r.flags, np.load(k2_cli / "flags.npy"))
    arms = np.load(k2_cli / "moment_arms.npy")
    assert r.moment_arms.shape == arms.shape
    assert np.allclose(r.moment_arms, arms, rtol=1e-9, atol=1e-12)
    # poses.npy holds the same poses, rounded to 1e-9 degree.
    assert np.allclose(r.poses, np.load(k2_cli / "poses.npy"), rtol=0, atol=1e-9)
    assert np.allclose(r.rhythm, np.load(k2_cli / "rhythm.npy"), rtol=1e-9, atol=1e-15)
    summary = json.loads((k2_cli / "summary.json").read_text())
    assert r.moment_arm_coordinates == ("th_elevation",)
    assert len(r) == summary["counts"]["poses"] == 116


def test_poses_fed_back_equal_the_command_line_fed_the_same_file(k2, k2_cli, tmp_path):
    poses = np.load(k2_cli / "poses.npy")
    theirs = cli_sweep(tmp_path / "back", "--poses", str(k2_cli / "poses.npy"))
    r = k2.evaluate(poses, moment_arms="swept", device="cpu")
    rtol = tolerances(theirs / "lines.csv")
    assert_lengths(r.lengths, np.load(theirs / "lengths.npy"), rtol)
    assert np.allclose(r.moment_arms, np.load(theirs / "moment_arms.npy"), rtol=1e-9, atol=1e-12)
    assert r.moment_arm_coordinates == tuple(k2.coordinate_names)
    # An array gives every coordinate: the rhythm replaces none of them.
    assert np.allclose(r.poses, poses, rtol=0, atol=1e-12)
    # ... and the lengths of the sweep they came from, to the rounding of poses.npy.
    assert np.allclose(r.lengths, np.load(k2_cli / "lengths.npy"), rtol=1e-9, atol=0)


def test_named_columns_equal_a_csv_pose_file_on_das3(tmp_path):
    if not (DAS3 / "das3.osim").exists():
        pytest.fail(f"{DAS3 / 'das3.osim'} is missing (CI has it in ../shared; set MUSCLEWRAP_DAS3)")
    model = mw.Model.load(DAS3 / "das3.osim")
    assert isinstance(model.notes, list) and model.source.endswith("das3.osim")
    columns = {"GH_y": [10.0, 30.0, 50.0, 70.0, 90.0], "EL_x": [5.0, 30.0, 60.0, 90.0, 110.0]}
    path = tmp_path / "poses.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns.keys())
        w.writerows(zip(*columns.values()))
    theirs = cli_sweep(tmp_path / "out", str(DAS3 / "das3.osim"), "--poses", str(path))
    r = model.evaluate(columns, moment_arms="swept", device="cpu")
    assert_lengths(r.lengths, np.load(theirs / "lengths.npy"), tolerances(theirs / "lines.csv"))
    assert np.array_equal(r.status, np.load(theirs / "status.npy"))
    assert np.allclose(r.moment_arms, np.load(theirs / "moment_arms.npy"), rtol=1e-9, atol=1e-12)
    assert r.moment_arm_coordinates == ("GH_y", "EL_x")


def test_dtypes_shapes_and_what_the_result_says(k2):
    r = k2.evaluate({"th_elevation": np.linspace(10, 100, 7)}, moment_arms=["th_elevation", "gh_elevation"])
    n, lines = 7, len(k2.lines)
    assert r.lengths.dtype == np.float64 and r.lengths.shape == (n, lines)
    assert r.status.dtype == np.uint8 and r.status.shape == (n, lines)
    assert r.flags.dtype == np.uint8 and r.flags.shape == (n, lines)
    assert r.moment_arms.dtype == np.float64 and r.moment_arms.shape == (n, lines, 2)
    assert r.poses.shape == (n, len(k2.coordinates)) and r.poses.dtype == np.float64
    assert r.rhythm is not None and r.rhythm.shape == (n, 4)
    assert np.allclose(r.poses[:, k2.coordinate_names.index("th_elevation")], np.linspace(10, 100, 7))
    assert set(np.unique(r.status)) <= {0, 1, 2} and np.all(np.isfinite(r.lengths))
    assert r.coordinates == tuple(k2.coordinate_names) and len(r.on_gpu) == lines
    assert r.moment_arm_coordinates == ("th_elevation", "gh_elevation")
    none = k2.evaluate({"th_elevation": [30.0]})
    assert none.moment_arms.shape == (1, lines, 0)
    empty = k2.evaluate(np.zeros((0, len(k2.coordinates))))
    assert empty.lengths.shape == (0, lines) and empty.moment_arms.shape == (0, lines, 0)
    assert k2.evaluate(np.array(k2.sweep().poses[3])).lengths.shape == (1, lines)  # one pose


def test_a_pandas_data_frame_is_named_columns(k2):
    import pandas as pd

    frame = pd.DataFrame({"th_elevation": [20.0, 40.0, 80.0], "th_plane_of_elevation": [10.0, 30.0, 50.0]})
    a = k2.evaluate(frame, moment_arms="swept")
    b = k2.evaluate({k: frame[k].to_numpy() for k in frame.columns}, moment_arms="swept")
    assert np.array_equal(a.lengths, b.lengths) and a.moment_arm_coordinates == ("th_elevation", "th_plane_of_elevation")


def test_any_array_layout_and_one_pose_in_any_form(k2):
    poses = k2.sweep().poses[::20]
    a = k2.evaluate(poses, device="cpu")
    assert np.array_equal(k2.evaluate(np.asfortranarray(poses), device="cpu").lengths, a.lengths)
    assert np.array_equal(k2.evaluate(poses.tolist(), device="cpu").lengths, a.lengths)
    assert np.array_equal(k2.evaluate(poses[::-1], device="cpu").lengths, a.lengths[::-1])
    whole_degrees = np.round(poses)
    assert np.array_equal(
        k2.evaluate(whole_degrees.astype(np.int64), device="cpu").lengths, k2.evaluate(whole_degrees).lengths
    )
    import pandas as pd

    one = k2.evaluate({"th_elevation": 45.0, "th_plane_of_elevation": 20.0})
    series = k2.evaluate(pd.Series({"th_elevation": 45.0, "th_plane_of_elevation": 20.0}))
    assert one.lengths.shape == (1, len(k2.lines)) and np.array_equal(one.lengths, series.lengths)
    table = np.array([(45.0, 20.0)], dtype=[("th_elevation", "f8"), ("th_plane_of_elevation", "f8")])
    assert np.array_equal(k2.evaluate(table).lengths, one.lengths)  # a structured array's fields are names


def test_out_of_range_poses_are_evaluated_with_a_warning(k2):
    with pytest.warns(UserWarning, match="th_elevation goes from 100.000 to 200.000 degrees \\(1 of 2 poses\\)"):
        r = k2.evaluate({"th_elevation": [100.0, 200.0]})
    assert any("outside its range" in n for n in r.notes) and np.all(np.isfinite(r.lengths))


def test_lengths_and_numbers_are_never_converted(tmp_path):
    model = mw.Model.load(ROOT / "tests" / "data" / "opensim" / "elements.osim")
    kinds = np.array([c["kind"] for c in model.coordinates])
    assert {"rotational", "translational", "coupled"} <= set(kinds)
    rng = np.random.default_rng(4)
    deg = np.array([[rng.uniform(c["min"], c["max"]) for c in model.coordinates] for _ in range(5)])
    rad = np.where(kinds[None, :] == "rotational", np.radians(deg), deg)
    a = model.evaluate(deg, moment_arms="swept", device="cpu")
    b = model.evaluate(rad, degrees=False, moment_arms="swept", device="cpu")
    assert np.allclose(a.lengths, b.lengths, rtol=1e-12, atol=0)
    assert np.allclose(b.poses[:, kinds != "rotational"], deg[:, kinds != "rotational"], rtol=0, atol=0)


def test_the_model_describes_itself(k2):
    c = k2.coordinates
    assert [x["name"] for x in c] == k2.coordinate_names and len(c) == 12
    th = c[k2.coordinate_names.index("th_elevation")]
    assert th["unit"] == "deg" and th["kind"] == "rotational" and th["driver"]
    assert k2.lines[0].keys() == {"line", "muscle", "line_in_muscle", "obstacle_set", "origin_body", "insertion_body"}
    assert len(k2.muscles) == 23 and k2.units == "mm" and len(k2.lines) == 79
    assert {l["muscle"] for l in k2.lines} == set(k2.muscles)


def test_radians_and_degrees_give_the_same_answer(k2):
    deg = k2.sweep().poses[::10]
    a = k2.evaluate(deg, device="cpu")
    kinds = np.array([c["kind"] == "rotational" for c in k2.coordinates])
    rad = np.where(kinds[None, :], np.radians(deg), deg)
    b = k2.evaluate(rad, degrees=False, device="cpu")
    assert np.allclose(a.lengths, b.lengths, rtol=1e-12, atol=0)
    assert np.allclose(b.poses, rad, rtol=1e-15, atol=1e-15)


def test_answers_do_not_depend_on_the_chunks(k2, monkeypatch):
    whole = k2.sweep(grid={"th_elevation": (5, 120, 3), "th_plane_of_elevation": (0, 90, 30)})
    monkeypatch.setattr(mw, "CHUNK_POSES", 7)
    chunked = k2.sweep(grid={"th_elevation": (5, 120, 3), "th_plane_of_elevation": (0, 90, 30)})
    assert np.array_equal(whole.lengths, chunked.lengths)
    assert np.array_equal(whole.moment_arms, chunked.moment_arms)
    assert whole.moment_arm_coordinates == ("th_elevation", "th_plane_of_elevation")


def test_bad_input_raises_an_exception_that_names_it(k2, tmp_path):
    n = len(k2.coordinates)
    cases = [
        (np.zeros((3, 5)), ValueError, "shape (3, 5)"),
        (np.zeros((2, 3, n)), ValueError, "shape (2, 3, 12)"),
        ("not poses", ValueError, "not an array of numbers"),
        ({"th_elevation": [1.0, np.nan]}, ValueError, "poses[1, 0] (th_elevation) = NaN"),
        ({"th_elevation": [np.inf]}, ValueError, "poses[0, 0] (th_elevation) = inf"),
        ({"th_elevation": [2e6]}, ValueError, "beyond"),
        ({"elbow": [1.0]}, ValueError, "'elbow': not a coordinate"),
        ({"th_elevation": [1.0, 2.0], "th_axial_rotation": [1.0]}, ValueError, "differ in length"),
        ({"th_elevation": [[1.0]]}, ValueError, "expected one value a pose"),
    ]
    for poses, error, text in cases:
        with pytest.raises(error) as e:
            k2.evaluate(poses)
        assert text in str(e.value), (poses, str(e.value))
    with pytest.raises(ValueError, match="moment_arms\\[1\\] = 'nope'"):
        k2.evaluate({"th_elevation": [1.0]}, moment_arms=["th_elevation", "nope"])
    with pytest.raises(ValueError, match="device = \"tpu\""):
        k2.evaluate({"th_elevation": [1.0]}, device="tpu")
    with pytest.raises(ValueError, match="grid\\['th_elevation'\\]"):
        k2.sweep(grid={"th_elevation": (1, 2)})
    with pytest.raises(ValueError, match="^grid: th_elevation: step -1 must be > 0"):
        k2.sweep(grid={"th_elevation": (1, 2, -1)})
    with pytest.raises(ValueError, match="no columns"):
        k2.evaluate({})
    with pytest.raises(TypeError, match="Model.load"):
        mw.Model("k2_shoulder")
    with pytest.raises(ValueError, match="moments\\[0\\] = 40"):
        k2._inner._sweep(None, [40], "cpu", 100)
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        mw.Model.load(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="the embedded ones: k2_shoulder, garner_elbow"):
        mw.Model.load("k3_shoulder")
    # As the command line reads MODEL: a missing path without an extension, in a folder too.
    with pytest.raises(ValueError, match="the embedded ones: k2_shoulder, garner_elbow"):
        mw.Model.load(tmp_path / "k3_shoulder")
    bad = tmp_path / "bad.toml"
    bad.write_text('[model]\nname = "x"\nunits = "m"\n\n[[body]]\nname = "b"\nparent = "nowhere"\n')
    with pytest.raises(mw.ModelError, match="bad.toml"):
        mw.Model.load(bad)
    broken = tmp_path / "broken.osim"
    broken.write_text('<?xml version="1.0"?>\n<OpenSimDocument Version="40000">\n<Model name="m">\n</OpenSimDocumen>\n')
    with pytest.raises(mw.ModelError, match=r"broken.osim:4:"):
        mw.Model.load(broken)
    assert issubclass(mw.ModelError, ValueError)


def test_a_pickled_model_gives_the_same_numbers_without_its_file(tmp_path):
    path = tmp_path / "elbow.toml"
    shutil.copy(ROOT / "data" / "garner_elbow.toml", path)
    model = mw.Model.load(path)
    before = model.sweep()
    data = pickle.dumps(model)
    path.unlink()  # the pickle holds the file's text
    again = pickle.loads(data)
    after = again.sweep()
    assert again.source == model.source and again.coordinate_names == model.coordinate_names
    assert np.array_equal(before.lengths, after.lengths)
    assert np.array_equal(before.moment_arms, after.moment_arms)
    k2 = pickle.loads(pickle.dumps(mw.Model.load("k2_shoulder")))
    assert np.array_equal(k2.sweep().lengths, mw.Model.load("k2_shoulder").sweep().lengths)


def test_several_threads_at_once_give_each_its_own_answer(k2):
    grid = k2.sweep(grid={"th_elevation": (5, 120, 5), "th_plane_of_elevation": (0, 90, 15)})
    poses = grid.poses
    parts = np.array_split(np.arange(len(poses)), 6)
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda idx: k2.evaluate(poses[idx], device="cpu").lengths, parts))
    whole = k2.evaluate(poses, device="cpu").lengths
    assert np.array_equal(np.concatenate(results), whole)


def test_the_gil_is_released_while_it_runs(k2):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        step = 1.0
        while True:  # a call long enough to see the other thread run (or not) during it
            start = time.perf_counter()
            k2.sweep(grid={"th_elevation": (5, 120, step)}, device="cpu")
            end = time.perf_counter()
            if end - start > 0.2 or step < 0.01:
                break
            step /= 4
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if start < x < end]
    # Held, the other thread would not run at all while the call lasts.
    assert end - start > 0.2 and len(during) >= 20, (end - start, len(during))


def _evaluate_part(args):
    model, poses = args
    return model.evaluate(poses, device="cpu").lengths


def test_worker_processes_get_the_pickled_model_and_the_same_answers(k2):
    import multiprocessing

    poses = k2.sweep(grid={"th_elevation": (5, 120, 5)}).poses  # this process has evaluated
    whole = k2.evaluate(poses, device="cpu").lengths
    parts = [(k2, p) for p in np.array_split(poses, 3)]
    for method in ["spawn", "fork"]:  # fork: a child of a process whose threads have started
        with multiprocessing.get_context(method).Pool(2) as pool:
            got = pool.map(_evaluate_part, parts)
        assert np.array_equal(np.concatenate(got), whole), method


def test_the_gpu_path_agrees_with_the_cpu_within_f32(k2):
    required = os.environ.get("CI") == "true" or os.environ.get("MUSCLEWRAP_REQUIRE_GPU") == "1"
    poses = {"th_elevation": np.linspace(5, 120, 300), "th_plane_of_elevation": np.linspace(0, 80, 300)}
    try:
        gpu = k2.evaluate(poses, moment_arms="swept", device="gpu")
    except mw.GpuError as e:
        if required:
            raise
        pytest.skip(f"NO GPU ADAPTER: the module's GPU path is not tested here ({e})")
    cpu = k2.evaluate(poses, moment_arms="swept", device="cpu")
    assert gpu.adapter is not None and cpu.adapter is None and any(gpu.on_gpu)
    assert gpu.gpu_kernel == "full"
    scale = np.abs(cpu.lengths).max()
    assert np.all(np.abs(gpu.lengths - cpu.lengths) <= np.maximum(1e-5 * cpu.lengths, 1e-6 * scale))
    assert np.allclose(gpu.moment_arms, cpu.moment_arms, rtol=0, atol=2e-6 * scale)
    again = k2.evaluate(poses, moment_arms="swept", device="gpu")  # the device opened once
    assert np.array_equal(again.lengths, gpu.lengths)
    # Threads sharing the one device at once (its error scopes are one stack: held in turn).
    with ThreadPoolExecutor(max_workers=4) as pool:
        runs = list(pool.map(lambda _: k2.evaluate(poses, moment_arms="swept", device="gpu").lengths, range(8)))
    assert all(np.array_equal(r, gpu.lengths) for r in runs)


def test_evaluate_cases_answers_as_musclewrap_eval_does(tmp_path):
    cases = [json.loads(l) for l in (ROOT / "data" / "cases.jsonl").read_text().splitlines() if l.strip()]
    ours = mw.evaluate_cases(cases)
    theirs = [json.loads(l) for l in cli("eval", str(ROOT / "data" / "cases.jsonl")).stdout.splitlines()]
    assert ours == theirs and len(ours) == len(cases)
    bad = mw.evaluate_cases(
        [
            {"id": 1, "obstacle": {"type": "sphere", "radius": 1.0}, "p": [float("nan"), 0, 0], "s": [2, 0, 0]},
            {"id": 2, "obstacle": {"type": "sphere", "radius": 0}, "p": [-2, 0.1, 0], "s": [2, 0.1, 0]},
            {"id": 3, "obstacle": {"type": "sphere", "radius": 1.0}, "p": [-2, 0.1, 0], "s": object()},
            {"id": 4, "obstacle": {"type": "sphere", "radius": 1.0}, "p": [-2, 0.1, 0], "s": [2, 0.1, 0]},
        ]
    )
    assert bad[0] == {"id": 1, "error": "p[0] = NaN: must be a finite number"}
    assert bad[1]["id"] == 2 and "obstacle.radius = 0" in bad[1]["error"]
    assert bad[2]["id"] == 3 and "cases[2]: not a JSON case" in bad[2]["error"]
    assert bad[3]["status"] == "wrapped" and bad[3]["length"] > 4.0
    arrays = mw.evaluate_cases([{"id": np.int64(5), "obstacle": {"type": "sphere", "radius": np.float64(1.0)},
                                 "p": np.array([-2, 0.1, 0]), "s": np.array([2, 0.1, 0])}])
    assert arrays[0]["id"] == 5 and arrays[0]["length"] == bad[3]["length"]


def test_the_stubs_name_what_the_module_has():
    stub = (Path(mw.__file__).parent / "_musclewrap.pyi").read_text()
    for name in ["load", "_rebuild", "_evaluate", "_sweep", "coordinates", "lines", "muscles", "sweep_coordinates"]:
        assert f"def {name}(" in stub, name
        assert hasattr(mw._musclewrap.Model, name), name
    assert "def _eval_json(" in stub and (Path(mw.__file__).parent / "py.typed").exists()
