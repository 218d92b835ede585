"""Type stubs of the compiled half of musclewrap (python/src/lib.rs). The public API is
musclewrap.Model and musclewrap.evaluate_cases, built on these."""

import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class ModelError(ValueError):
    """A model (TOML or .osim) that does not describe a valid model; the message names the file,
    and the line where the file has one."""

class GpuError(RuntimeError):
    """The GPU could not do what was asked."""

class Model:
    @staticmethod
    def load(name_or_path: Union[str, os.PathLike[str]], skip_unsupported: bool = False) -> Model: ...
    @staticmethod
    def _rebuild(kind: str, source: str, text: str, skip_unsupported: bool) -> Model: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str, str, str, bool]]: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def fingerprint(self) -> str: ...
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def kind(self) -> str: ...
    @property
    def units(self) -> str: ...
    @property
    def notes(self) -> List[str]: ...
    @property
    def coordinates(self) -> List[Dict[str, Any]]: ...
    @property
    def lines(self) -> List[Dict[str, Any]]: ...
    @property
    def muscles(self) -> List[str]: ...
    @property
    def sweep_coordinates(self) -> List[int]: ...
    def _evaluate(
        self,
        columns: List[int],
        values: npt.NDArray[np.float64],
        degrees: bool,
        moments: List[int],
        device: str,
        chunk_poses: int,
    ) -> Dict[str, Any]: ...
    def _sweep(
        self,
        axes: Optional[List[Tuple[str, float, float, float]]],
        moments: List[int],
        device: str,
        chunk_poses: int,
    ) -> Dict[str, Any]: ...

def _eval_json(cases: List[str], device: str = "cpu") -> List[str]: ...
