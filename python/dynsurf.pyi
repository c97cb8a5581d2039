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

def simulate(scenario: str, controller: str = "dsc", model: Optional[str] = None) -> Dict[str, Any]:
    """A closed-loop run of `model` (any controlled model, e.g. "two_link_arm" or
    "quadruple_tank"; default the built-in scenario's, else the winged cone) on a scenario (a
    built-in name such as "xu2004", "arm-step" or "step-dist", or a TOML file) with controller "dsc", "dsc-plain" or "feedback-linearization": {column: array} of its
    time series (the columns of timeseries.csv, docs/results.md), "summary" (as
    summary.json), and, when pandas is installed, "frame": the time series as a
    pandas.DataFrame. Ctrl-C raises KeyboardInterrupt."""

def trim(V: float, h: float, gamma: float = 0.0) -> Dict[str, Any]:
    """The trim of the winged cone: {"x", "u", "residual", "iterations"}."""

def campaign(
    scenario: str,
    runs: int,
    seed: int = 0,
    spread: Optional[str] = None,
    controller: str = "dsc",
    worst: int = 5,
    threads: Optional[int] = None,
    out: Optional[str] = None,
    model: Optional[str] = None,
) -> Dict[str, Any]:
    """A Monte Carlo campaign of `model` (default the built-in scenario's, else the winged
    cone; dynsurf campaign): `runs` runs over the
    plant's scale factors drawn from `spread` (a spread TOML file; defaults when None), run i
    seeded with `seed` on stream i, on `threads` workers (default one per core). Returns the
    summary as `dynsurf campaign --json` prints it (docs/schemas/campaign.schema.json). With
    `out`, also writes the campaign's files there (summary.json, runs.csv, histograms.svg,
    parameters.svg, worst/*.toml); without, the worst cases' scenario_file and command are
    None. Ctrl-C stops the workers after the runs in flight and raises KeyboardInterrupt."""

def stability(
    scenario: Optional[str] = None,
    controller: Optional[str] = None,
    spread: Optional[str] = None,
    model: Optional[str] = None,
) -> List[Dict[str, Any]]:
    """The closed loop of `model` (default the built-in scenario's, else the winged cone) on
    `scenario` (default "xu2004", or "step" for another model) linearised at its equilibrium
    (dynsurf stability --json): one analysis
    per controller (default all three): eigenvalues, dominant and least-damped modes, gain
    margins, the networks' integrator gains (docs/schemas/stability.schema.json); with
    `spread` (a spread TOML file) every corner of its box and the worst
    (stability-corners.schema.json)."""

def gains(query: Optional[str] = None, check: Optional[str] = None) -> Any:
    """Gain feasibility (dynsurf gains --json, docs/gains.md): the answer of `query` (a query
    TOML file or its text; None for the defaults; gains-query.schema.json), or the check of
    the gain set `check` (a file or its text) under each certificate
    (gains-check.schema.json; a list), or for a partial set the region of its missing tau_i,
    eta_i (gains-region.schema.json; a list). The closed-loop confirmation of
    `dynsurf gains --simulate` is not offered here."""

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
        (n, *shape) for a stack}. Ctrl-C raises KeyboardInterrupt between chunks of 16384
        points."""
