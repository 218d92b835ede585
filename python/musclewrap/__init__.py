"""musclewrap: muscle paths wrapping over bones, evaluated in huge batches.

The obstacle-set method of Garner & Pandy (2000) and the shoulder of van der Helm et al. (1992),
from Python: numpy arrays in, numpy arrays out. The work is done by the musclewrap Rust crate
(the same code as the ``musclewrap`` command line), with the GIL released.

>>> import musclewrap
>>> model = musclewrap.Model.load("k2_shoulder")
>>> result = model.sweep()                       # the model's own sweep, as `musclewrap sweep`
>>> result.lengths.shape                         # (poses, lines)
(116, 79)
>>> result = model.evaluate({"th_elevation": [30.0, 60.0, 90.0]}, moment_arms="swept")
>>> result.moment_arms.shape                     # (poses, lines, moment-arm coordinates)
(3, 79, 1)

Angles are in degrees unless ``degrees=False``; lengths in the model's unit (``model.units``);
moment arms in the model's unit per radian, r = -dL/dq, positive when the muscle shortens as
the coordinate grows.
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _musclewrap
from ._musclewrap import GpuError, ModelError, __version__

__all__ = [
    "Model",
    "Evaluation",
    "concatenate",
    "evaluate_cases",
    "ModelError",
    "GpuError",
    "STATUS",
    "PIERCES",
    "NOT_CONVERGED",
    "FALLBACK",
    "__version__",
]

#: What the codes of ``Evaluation.status`` mean: 0 straight, 1 wrapped, 2 inside (P or S inside
#: an obstacle; the straight length is given).
STATUS: Tuple[str, ...] = ("straight", "wrapped", "inside")
#: Bit of ``Evaluation.flags``: a straight piece cuts an obstacle.
PIERCES = 1
#: Bit of ``Evaluation.flags``: an iterative solve did not converge.
NOT_CONVERGED = 4
#: Bit of ``Evaluation.flags``: the capped cylinder's fall-back path.
FALLBACK = 8

#: Poses a chunk of an evaluation holds (as the command line's ``--chunk``); the answers do not
#: depend on it.
CHUNK_POSES = 16384

Poses = Union[np.ndarray, Sequence[Sequence[float]], Mapping[str, Any]]
MomentArms = Union[None, str, Sequence[str]]


class Evaluation:
    """Every line of a model at a batch of poses.

    Attributes:
        lengths: (poses, lines) float64, path length in the model's unit. Lines evaluated on
            the GPU carry f32 precision (``on_gpu``).
        status: (poses, lines) uint8, codes of ``STATUS``.
        flags: (poses, lines) uint8, bits ``PIERCES``, ``NOT_CONVERGED``, ``FALLBACK``.
        moment_arms: (poses, lines, len(moment_arm_coordinates)) float64, r = -dL/dq in the
            model's unit per radian; about a rhythm's driver or a coupler's coordinate, the
            total derivative along them (as ``musclewrap sweep`` takes it).
        moment_arm_coordinates: the coordinates of the last axis of ``moment_arms``.
        poses: (poses, coordinates) float64, every coordinate as evaluated (locked ones at
            their defaults, couplers and the shoulder rhythm applied), in the model's
            coordinate order, degrees for an angle unless the call said ``degrees=False``.
        coordinates: the coordinate names of the columns of ``poses``.
        lines: one dict a line (as ``lines.csv``): line, muscle, line_in_muscle,
            obstacle_set, origin_body, insertion_body.
        rhythm: (poses, 4) float64 where the model's rhythm ran, else None: the trigonum
            spinae's and the angulus inferior's distance from their ellipsoids, the scapula's
            turn from the regression (degrees), the kept ligament's length error.
        adapter: the GPU adapter the GPU lines ran on, or None when everything ran on the CPU.
        on_gpu: for each line, whether it ran on the GPU.
        gpu_kernel: "lean", "full" or None; gpu_fallbacks: GPU answers evaluated again on the
            CPU (outside what f32 holds).
        notes: what the caller should know: where the lines ran, and where the poses leave a
            coordinate's range (each also given as a UserWarning).
        degrees: whether the angles of ``poses`` are in degrees (else radians), as the call
            gave them.
        model_fingerprint: the model's ``Model.fingerprint`` (``concatenate`` joins the
            evaluations of one model only).
    """

    __slots__ = (
        "lengths",
        "status",
        "flags",
        "moment_arms",
        "moment_arm_coordinates",
        "poses",
        "coordinates",
        "lines",
        "rhythm",
        "adapter",
        "on_gpu",
        "gpu_kernel",
        "gpu_fallbacks",
        "notes",
        "degrees",
        "model_fingerprint",
    )

    def __init__(self, raw: Dict[str, Any], model: "Model", moments: Sequence[int], degrees: bool):
        names = model.coordinate_names
        self.lengths: np.ndarray = raw["lengths"]
        self.status: np.ndarray = raw["status"]
        self.flags: np.ndarray = raw["flags"]
        self.moment_arms: np.ndarray = raw["moment_arms"]
        self.moment_arm_coordinates: Tuple[str, ...] = tuple(names[m] for m in moments)
        self.poses: np.ndarray = raw["poses"]
        self.coordinates: Tuple[str, ...] = tuple(names)
        self.lines: List[Dict[str, Any]] = model.lines
        self.rhythm: Optional[np.ndarray] = raw["rhythm"]
        self.adapter: Optional[str] = raw["adapter"]
        self.on_gpu: List[bool] = list(raw["on_gpu"])
        self.gpu_kernel: Optional[str] = raw["gpu_kernel"]
        self.gpu_fallbacks: int = raw["gpu_fallbacks"]
        self.notes: List[str] = list(raw["notes"]) + list(raw["warnings"])
        self.degrees: bool = degrees
        self.model_fingerprint: str = model.fingerprint

    def __len__(self) -> int:
        return int(self.lengths.shape[0])

    def __repr__(self) -> str:
        where = self.adapter if self.adapter is not None else "CPU (f64)"
        return (
            f"musclewrap.Evaluation({self.lengths.shape[0]} poses x {self.lengths.shape[1]} lines, "
            f"moment arms about {list(self.moment_arm_coordinates)}, on {where})"
        )


def concatenate(evaluations: Sequence[Evaluation]) -> Evaluation:
    """One Evaluation of the poses of ``evaluations``, one after another: what one ``evaluate``
    of all their poses returns (a pose's answer does not depend on the poses around it), for
    the chunks a Dask, Ray or multiprocessing map hands back in order. Its ``notes`` are each
    chunk's, once each (a range warning counts that chunk's poses).

    Raises ValueError for an empty sequence, or evaluations that cannot be one: of another
    model (``Model.fingerprint``: other lines or coordinates among it), other moment-arm
    coordinates, angles in degrees in one and radians in another, the rhythm in one and not
    another, or lines run on other devices or kernels (float32 in one, float64 in another),
    naming the first that differs.
    """
    evaluations = list(evaluations)
    if not evaluations:
        raise ValueError("concatenate: no evaluations to join")
    for k, e in enumerate(evaluations):
        if not isinstance(e, Evaluation):
            raise TypeError(f"concatenate: evaluations[{k}] is a {type(e).__name__}, not a musclewrap.Evaluation")
    first = evaluations[0]
    for k, e in enumerate(evaluations[1:], start=1):
        # One model's fingerprint means its lines and coordinates too.
        for what in ("model_fingerprint", "moment_arm_coordinates", "degrees", "on_gpu", "gpu_kernel"):
            if getattr(e, what) != getattr(first, what):
                raise ValueError(
                    f"concatenate: evaluations[{k}].{what} is {getattr(e, what)!r}, evaluations[0]'s "
                    f"{getattr(first, what)!r}: they are not one evaluation's chunks"
                )
        if (e.rhythm is None) != (first.rhythm is None):
            raise ValueError(f"concatenate: the rhythm ran in evaluations[{k}] but not in evaluations[0], or the other way")
    joined = Evaluation.__new__(Evaluation)
    for name in ("lengths", "status", "flags", "moment_arms", "poses"):
        setattr(joined, name, np.concatenate([getattr(e, name) for e in evaluations]))
    joined.rhythm = None if first.rhythm is None else np.concatenate([e.rhythm for e in evaluations])
    for name in ("moment_arm_coordinates", "coordinates", "lines", "on_gpu", "gpu_kernel", "degrees", "model_fingerprint"):
        setattr(joined, name, getattr(first, name))
    adapters = [e.adapter for e in evaluations if e.adapter is not None]
    joined.adapter = "; ".join(dict.fromkeys(adapters)) if adapters else None
    joined.gpu_fallbacks = sum(e.gpu_fallbacks for e in evaluations)
    joined.notes = list(dict.fromkeys(n for e in evaluations for n in e.notes))
    return joined


class Model:
    """A musculoskeletal model: its coordinates, muscles and their lines.

    Made by :meth:`Model.load`. Models pickle (they are made again from their source: the
    embedded name, or the text of the file as it was read), so multiprocessing, Dask and Ray
    can ship them to workers; one model may be evaluated from several threads at once. A
    process forked from one that had evaluated makes its own threads (and, for the GPU, opens
    its own device); multiprocessing's "spawn" and "forkserver" start methods need nothing.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: "_musclewrap.Model"):
        if not isinstance(inner, _musclewrap.Model):
            raise TypeError(f"Model({inner!r}): models are made by musclewrap.Model.load(name_or_path)")
        self._inner = inner

    @classmethod
    def load(cls, name_or_path: Union[str, "os.PathLike[str]"], *, skip_unsupported: bool = False) -> "Model":
        """Loads a model: ``"k2_shoulder"`` or ``"garner_elbow"`` (embedded), a model file
        (``.toml``, docs/model-format.md) or an OpenSim model (``.osim``).

        ``skip_unsupported`` (OpenSim models) leaves out of the paths the wrap objects musclewrap
        cannot wrap (with a note each, ``model.notes``) instead of refusing the model.

        A name is read as the command line reads MODEL: an embedded name first, then a file
        (``.osim`` OpenSim's, any other extension musclewrap's TOML); a path that is not there
        and has no extension is taken for a misspelt embedded name.

        Raises FileNotFoundError for a missing file, ModelError (a ValueError) for a model that
        is not valid, naming the file and the line, ValueError for an unknown embedded name.
        """
        return cls(_musclewrap.Model.load(name_or_path, skip_unsupported))

    def __getstate__(self) -> "_musclewrap.Model":
        return self._inner

    def __setstate__(self, inner: "_musclewrap.Model") -> None:
        self._inner = inner

    def __repr__(self) -> str:
        return repr(self._inner)

    @property
    def name(self) -> str:
        """The model's own name."""
        return self._inner.name

    @property
    def source(self) -> str:
        """Where it came from: the embedded name or the file as given."""
        return self._inner.source

    @property
    def fingerprint(self) -> str:
        """A fingerprint of the model as musclewrap read it (every number of it): two models
        with one fingerprint give the same answers. ``sweep --shard`` records it for ``merge``."""
        return self._inner.fingerprint

    @property
    def units(self) -> str:
        """The length unit of every length: "m", "cm" or "mm"."""
        return self._inner.units

    @property
    def notes(self) -> List[str]:
        """What the OpenSim reader noted (elements left out, assumptions, where OpenSim's own
        answer differs by design); empty for other models."""
        return self._inner.notes

    @property
    def coordinates(self) -> List[Dict[str, Any]]:
        """One dict a coordinate, in the model's order: name, kind ("rotational",
        "translational", "coupled"), unit ("deg", the length unit, or "1"), default, min, max
        (in that unit), locked, clamped, driver (a shoulder rhythm's driver), body."""
        return self._inner.coordinates

    @property
    def coordinate_names(self) -> List[str]:
        """The coordinates' names, in the model's order (the columns of a pose array)."""
        return self._inner.coordinate_names

    @property
    def lines(self) -> List[Dict[str, Any]]:
        """One dict a line, as ``lines.csv`` has them: line, muscle, line_in_muscle,
        obstacle_set, origin_body, insertion_body."""
        return self._inner.lines

    @property
    def muscles(self) -> List[str]:
        """The muscles' names, in the model's order."""
        return self._inner.muscles

    def _index(self, name: Any, what: str) -> int:
        names = self.coordinate_names
        if isinstance(name, str) and name in names:
            return names.index(name)
        raise ValueError(f"{what} = {name!r}: not a coordinate of the model (it has: {', '.join(names)})")

    def _moments(self, spec: MomentArms, swept: Sequence[int]) -> List[int]:
        if spec is None:
            return []
        if isinstance(spec, str):
            return list(swept) if spec == "swept" else [self._index(spec, "moment_arms")]
        return [self._index(name, f"moment_arms[{k}]") for k, name in enumerate(spec)]

    def evaluate(
        self,
        poses: Poses,
        *,
        degrees: bool = True,
        moment_arms: MomentArms = None,
        device: str = "auto",
    ) -> Evaluation:
        """Every line of the model at each pose.

        ``poses``: an array of shape (n, coordinates), one column per coordinate in the model's
        order (``coordinate_names``; a single pose of shape (coordinates,) is one row); or a
        dict (or a pandas DataFrame) of named columns, each of n values, the other coordinates
        at their defaults. Angles in degrees (radians with ``degrees=False``), lengths in the
        model's unit.

        What a pose means is the command line's rule: a coordinate the poses give is taken as
        given; a locked one stays at its default; a coupler's dependent follows; where the model
        has a shoulder rhythm and the poses give one of its drivers, the rhythm computes the
        girdle's coordinates they do not give. An array gives every coordinate, each taken as
        given (as ``musclewrap sweep --poses poses.npy``): a rhythm replaces none of them, so
        to move the shoulder by its rhythm give its drivers as named columns.

        ``moment_arms``: None (none), ``"swept"`` (about the coordinates the poses give: the
        dict's columns, or every coordinate for an array), a coordinate's name, or a list of
        names.

        ``device``: "auto" (a hardware GPU when there is one, else the CPU), "cpu" or "gpu".

        Raises ValueError for a wrong shape, a value that is not finite or beyond 1e6 degrees
        (naming its row and column), an unknown coordinate or device; GpuError when "gpu" finds
        no adapter. Poses outside a coordinate's range are evaluated, with a UserWarning that
        says how many and where (as the command line warns).
        """
        names = _column_names(poses)
        if names is not None:
            columns = [self._index(name, "poses column") for name in names]
            if not columns:
                raise ValueError("poses: no columns (name at least one coordinate, or give an array)")
            values_list = []
            for name in names:
                try:
                    col = np.asarray(poses[name], dtype=np.float64)
                except (TypeError, ValueError) as e:
                    raise ValueError(f"poses[{name!r}]: not numbers ({e})") from None
                if col.ndim > 1:
                    raise ValueError(f"poses[{name!r}] has shape {col.shape}: expected one value a pose, (n,)")
                values_list.append(col)
            if all(c.ndim == 0 for c in values_list):
                values_list = [c.reshape(1) for c in values_list]  # one pose: a dict of numbers, a Series
            sizes = {c.shape[0] if c.ndim else -1 for c in values_list}
            if len(sizes) > 1:
                shown = ", ".join(f"{n!r}: {c.shape[0] if c.ndim else 'one number'}" for n, c in zip(names, values_list))
                raise ValueError(f"poses: the columns differ in length ({shown})")
            values = np.column_stack(values_list)
        else:
            n_c = len(self.coordinate_names)
            try:
                values = np.asarray(poses, dtype=np.float64)
            except (TypeError, ValueError) as e:
                raise ValueError(f"poses: not an array of numbers ({e})") from None
            if values.ndim == 1 and values.shape[0] == n_c and n_c > 0:
                values = values.reshape(1, n_c)
            if values.ndim != 2 or values.shape[1] != n_c:
                raise ValueError(
                    f"poses has shape {values.shape}: expected (n, {n_c}), one column per coordinate in "
                    f"the model's order ({', '.join(self.coordinate_names)}), or a dict of named columns"
                )
            columns = list(range(n_c))
        moments = self._moments(moment_arms, columns)
        raw = self._inner._evaluate(columns, values, bool(degrees), moments, device, CHUNK_POSES)
        _warn(raw)
        return Evaluation(raw, self, moments, bool(degrees))

    def sweep(
        self,
        grid: Optional[Mapping[str, Tuple[float, float, float]]] = None,
        *,
        moment_arms: MomentArms = "swept",
        device: str = "auto",
    ) -> Evaluation:
        """Every line over a grid of poses, as ``musclewrap sweep --grid`` makes it.

        ``grid``: {coordinate: (start, stop, step)}, degrees for an angle, the last axis
        varying fastest, the other coordinates at their defaults; None for the model's own
        ``[sweep]`` (the command line's default sweep). ``moment_arms``: ``"swept"`` (about the
        grid's coordinates), None, or a list of coordinate names. ``poses`` of the result hold
        every coordinate as evaluated, degrees for an angle.
        """
        if grid is None:
            axes = None
            swept = list(self._inner.sweep_coordinates)
        else:
            axes = []
            for name, spec in grid.items():
                self._index(name, "grid")
                try:
                    start, stop, step = (float(v) for v in spec)
                except (TypeError, ValueError):
                    raise ValueError(f"grid[{name!r}] = {spec!r}: expected (start, stop, step)") from None
                axes.append((name, start, stop, step))
            swept = [self._index(a[0], "grid") for a in axes]
        moments = self._moments(moment_arms, swept)
        raw = self._inner._sweep(axes, moments, device, CHUNK_POSES)
        _warn(raw)
        return Evaluation(raw, self, moments, True)


def _column_names(poses: Any) -> Optional[List[str]]:
    """The column names of named poses (a dict or other mapping, a pandas DataFrame or Series,
    a table with ``columns`` or ``column_names``, a structured array), or None for an array."""
    if isinstance(poses, np.ndarray):
        return list(poses.dtype.names) if poses.dtype.names else None
    for attribute in ("keys", "columns", "column_names"):
        if hasattr(poses, attribute):
            names = getattr(poses, attribute)
            return [str(n) for n in (names() if callable(names) else names)]
    return None


def _warn(raw: Dict[str, Any]) -> None:
    for message in raw["warnings"]:
        warnings.warn(f"musclewrap: {message}", UserWarning, stacklevel=3)


def _plain(value: Any) -> Any:
    """numpy values as JSON takes them (for evaluate_cases)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def evaluate_cases(cases: Sequence[Mapping[str, Any]], *, device: str = "cpu") -> List[Dict[str, Any]]:
    """Single wrapping cases, as ``musclewrap eval`` takes them, as Python dicts in and out.

    Each case: ``{"id": ..., "obstacle": {"type": "sphere", "radius": 0.02, "frame": {...}},
    "p": [x, y, z], "s": [x, y, z]}`` (README, "musclewrap eval"). Each answer, in order:
    ``{"id", "length", "status", "pierces", "points", "segments", ...}``, or
    ``{"id", "error"}`` naming the field and the value for a case that cannot be evaluated: one
    bad case never stops the others. numpy arrays and numbers may stand for lists and numbers.
    ``device``: "cpu" (the f64 reference) or "gpu" (the sphere and cylinder cases on the GPU in
    f32, the others on the reference), as ``musclewrap eval --device``.
    """
    answers: List[Optional[Dict[str, Any]]] = [None] * len(cases)
    texts, where = [], []
    for k, case in enumerate(cases):
        try:
            texts.append(json.dumps(case, allow_nan=True, default=_plain))
            where.append(k)
        except (TypeError, ValueError) as e:
            case_id = case.get("id") if isinstance(case, Mapping) else None
            answers[k] = {"id": case_id, "error": f"cases[{k}]: not a JSON case ({e})"}
    for k, text in zip(where, _musclewrap._eval_json(texts, device)):
        answers[k] = json.loads(text)
    return answers  # type: ignore[return-value]
