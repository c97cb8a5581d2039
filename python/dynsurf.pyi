"""dynsurf for Python: exact symbolic derivatives of flight-dynamics models, from NumPy."""

from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike

class DynsurfError(Exception):
    """A model error (with its file:line:column), a bad argument, or a failure of the tool."""

def generate(model: str, lang: str = "rust", float: str = "f64") -> str:
    """Generated code for a model (a path to a model file, or its text): lang "rust" (one
    file, f64) or "c" (the source; the header is generate_header), float "f64" or "f32"."""

def generate_header(model: str, float: str = "f64") -> str:
    """The C header of a model (see generate)."""

def verify(model: str, points: int = 1000, seed: int = 1) -> Dict[str, Any]:
    """Verifies every generated function of a model (a built-in name or a model file) at
    `points` random points of its envelope; the report as `dynsurf verify` writes it in
    JSON (report["passed"] is the verdict)."""

def simulate(scenario: str, controller: str = "dsc") -> Dict[str, Any]:
    """A closed-loop run of the winged cone on a scenario (a built-in name or a TOML file):
    {column: array} of its time series (docs/results.md) and "summary"."""

def trim(V: float, h: float, gamma: float = 0.0) -> Dict[str, Any]:
    """The trim of the winged cone: {"x", "u", "residual", "iterations"}."""

class Model:
    """A model: names, units, envelope, nominal values, and its generated functions."""

    name: str
    state_names: List[str]
    state_units: List[str]
    input_names: List[str]
    input_units: List[str]
    param_names: List[str]
    x_nominal: List[float]
    u_nominal: List[float]
    params_nominal: List[float]
    envelope: List[Optional[Tuple[float, float]]]
    """(lo, hi) of each state, None where the model declares no envelope."""
    functions: Dict[str, Dict[str, List[int]]]
    """{function: {block: shape}}."""

    @staticmethod
    def builtin(name: str) -> "Model":
        """A model built into dynsurf (any file of generated/models/), by name."""

    @staticmethod
    def load(path: str) -> "Model":
        """A model file: its functions are the C the generator emits for it, compiled with
        the system C compiler ($CC, else cc)."""

    def eval(
        self,
        name: str,
        x: ArrayLike,
        u: Optional[ArrayLike] = None,
        params: Optional[ArrayLike] = None,
    ) -> Dict[str, np.ndarray]:
        """Function `name` at x of shape (nx,), or (n, nx) for n points at once (the GIL
        released), with inputs u ((nu,) or (n, nu); default nominal) and parameters
        ((np,); default nominal). Returns {block: array of the block's shape, or
        (n, *shape) for a stack}."""
