"""Type stubs of the Rust extension ``uavmilp._core`` (re-exported by ``uavmilp``)."""

import os
import pathlib
from typing import Any, Literal, Optional, Sequence, Union, final

import numpy.typing as npt

__all__ = [
    "Error",
    "ScenarioError",
    "FrontError",
    "Scenario",
    "Report",
    "FrontPoint",
    "plan",
    "sweep",
    "front",
    "plot_trajectories",
    "plot_risk_maps",
    "plot_front",
    "__version__",
]

__version__: str

_Path = Union[str, "os.PathLike[str]"]
_Status = Literal[
    "optimal", "time_limit", "interrupted", "infeasible", "unbounded", "error", "receding"
]
_FormulationName = Literal["decomposed", "canonical", "paper"]

class Error(Exception):
    """Anything that stops a run before it has a result (the library's ``uavmilp::Error``):
    an export that cannot be made, an output that cannot be written, a solver that cannot
    start."""

class ScenarioError(Error):
    """A scenario that cannot be read or breaks an invariant (``uavmilp::ScenarioError``).

    The message is the library's, e.g. ``<dict>: time.dt_s = -1.0: expected a positive
    number``; for a broken invariant ``field`` is the dotted path, ``value`` the value as
    given and ``expected`` what would have been accepted (all None for parse errors, whose
    message quotes the offending ``key = value`` line)."""

    source_name: str
    field: Optional[str]
    value: Optional[str]
    expected: Optional[str]

class FrontError(Error):
    """A Pareto front that cannot be computed: one of its solves did not end optimal."""

@final
class Scenario:
    """A validated scenario (the TOML file's fields, units in the names). Immutable:
    :meth:`replace` returns a new one. Picklable (as its TOML text and ``base_dir``)."""

    @staticmethod
    def from_toml(path: _Path) -> "Scenario":
        """Reads and validates a TOML scenario file; tables it names are read relative to
        the file's directory. Raises :class:`ScenarioError`."""
    @staticmethod
    def from_toml_str(
        text: str, *, source_name: str = "<string>", base_dir: Optional[_Path] = None
    ) -> "Scenario":
        """Parses and validates TOML text; ``source_name`` names it in error messages."""
    @staticmethod
    def from_dict(
        d: dict[str, Any], *, source_name: str = "<dict>", base_dir: Optional[_Path] = None
    ) -> "Scenario":
        """Builds a scenario from a dict of the TOML's fields (nested dicts for tables,
        lists for arrays; None means absent; NumPy values accepted), with exactly the
        file's checks: unknown fields (with the nearest known name suggested), types and
        every invariant. Raises :class:`ScenarioError`."""
    @staticmethod
    def paper_fig6() -> "Scenario":
        """The built-in scenario of the paper's Figure 6."""
    def to_dict(self) -> dict[str, Any]:
        """The scenario as a dict of the TOML's fields; ``from_dict`` reads it back into an
        equal scenario."""
    def to_toml(self) -> str:
        """The scenario as TOML text."""
    def replace(self, **changes: Any) -> "Scenario":
        """A new scenario with fields replaced by dotted path, validated again, e.g.
        ``s.replace(**{"objective.mu_risk": 50.0, "radars[0].position_km": [1.0, 2.0]})``.
        None removes an optional field; missing tables are created."""
    @property
    def name(self) -> str:
        """The scenario's ``name`` ("scenario" where it has none)."""
    @property
    def base_dir(self) -> pathlib.Path:
        """The directory its tables (``detection.rcs_table``, ``pd_table``) are read from."""
    def __eq__(self, other: object, /) -> bool: ...

@final
class Report:
    """Everything a planning run found (the CLI's JSON report). Figures are None where they
    do not exist (e.g. no trajectory)."""

    @property
    def status(self) -> _Status:
        """How it ended, the JSON's status word. Only "optimal" is proven optimal."""
    @property
    def message(self) -> Optional[str]:
        """Why, in words, where the status needs it (infeasibility causes, …)."""
    @property
    def objective(self) -> Optional[float]:
        """Objective J = μ1·t + μ2·E of the trajectory."""
    @property
    def best_bound(self) -> Optional[float]:
        """Best proven lower bound on J."""
    @property
    def mip_gap(self) -> Optional[float]:
        """Relative MIP gap."""
    @property
    def arrival_step(self) -> Optional[int]: ...
    @property
    def arrival_time_s(self) -> Optional[float]:
        """Arrival time, seconds."""
    @property
    def exposure_linear(self) -> Optional[float]:
        """Linearised exposure Σ max(0, D_L)·Δt (D × s)."""
    @property
    def exposure_true(self) -> Optional[float]:
        """True exposure Σ D·Δt with the exact D (D × s)."""
    @property
    def detection_probability(self) -> Optional[float]:
        """Mission probability of detection, where the radars have P_D models."""
    @property
    def verified(self) -> bool:
        """True when there is a trajectory and the independent verifier passed it."""
    @property
    def solve_time_s(self) -> float: ...
    @property
    def build_time_s(self) -> float: ...
    @property
    def nodes(self) -> int: ...
    @property
    def formulation(self) -> _FormulationName: ...
    @property
    def scenario(self) -> Scenario:
        """The scenario planned, with the overrides of :func:`plan` applied."""
    @property
    def trajectory(self) -> dict[str, npt.NDArray[Any]]:
        """The trajectory from t = 0 to arrival as NumPy arrays (the JSON's ``trajectory``
        rows as columns): ``t`` (int64), ``time_s``, ``x_km``, ``y_km``, ``vx_kmh``,
        ``vy_kmh``, ``ux_ms2``, ``uy_ms2`` (NaN at arrival), ``cell`` (NaN at t = 0).
        Empty arrays without a trajectory."""
    def to_pandas(self) -> Any:
        """The trajectory as a pandas DataFrame, one row per step."""
    def to_json(self) -> str:
        """The CLI's ``--json`` report (same schema)."""
    def to_dict(self) -> dict[str, Any]:
        """The JSON report, parsed."""
    def to_csv(self) -> str:
        """The CLI's ``--csv`` trajectory."""
    def export(self, path: _Path) -> None:
        """Writes the trajectory in the format of the extension: ``.geojson``, ``.kml``,
        ``.plan``, ``.waypoints`` or ``.csv`` (as the CLI's ``--export``). Raises
        :class:`Error` where the format cannot be made (e.g. no ``[geo]`` table)."""

@final
class FrontPoint:
    """One Pareto point of :func:`front`."""

    budget: Optional[float]
    arrival_time_s: float
    exposure_linear: float
    exposure_true: float
    supported: bool
    report: Report

def plan(
    scenario: Scenario,
    *,
    mu_risk: Optional[float] = None,
    time_limit_s: Optional[float] = None,
    gap: Optional[float] = None,
    formulation: Optional[_FormulationName] = None,
    threads: int = 1,
    log: bool = False,
) -> Report:
    """Plans the scenario (fit the risk, build, solve, verify), as the CLI's ``solve``.

    The keywords override ``objective.mu_risk``, ``solver.time_limit_s``,
    ``solver.mip_rel_gap`` and ``model.formulation`` and are validated as those fields
    (:class:`ScenarioError` names the field). The GIL is released while solving. Ctrl-C
    stops the solve and returns its best trajectory with status "interrupted", as in the
    CLI; a second Ctrl-C raises ``KeyboardInterrupt`` at once."""

def sweep(
    scenario: Scenario,
    mu_risk: Sequence[float],
    *,
    time_limit_s: Optional[float] = None,
    gap: Optional[float] = None,
    formulation: Optional[_FormulationName] = None,
) -> list[tuple[float, Report]]:
    """One plan per risk weight μ2, in parallel on the cores (the CLI's ``sweep``), in the
    order of ``mu_risk``."""

def front(
    scenario: Scenario,
    inner: int = 5,
    *,
    time_limit_s: Optional[float] = None,
    gap: Optional[float] = None,
    formulation: Optional[_FormulationName] = None,
) -> list[FrontPoint]:
    """The Pareto front of arrival time against linearised exposure by the ε-constraint
    method, with ``inner`` budgets between the two extremes (the CLI's ``front``), sorted
    by arrival time. Raises :class:`FrontError` if a solve is not optimal."""

def plot_trajectories(
    scenario: Scenario,
    reports: Sequence[Report],
    path: _Path,
    labels: Optional[Sequence[str]] = None,
) -> None:
    """Draws the scenario (heat map of the exact D, cells, obstacles, radars) and the
    trajectories into ``path`` (``.svg`` or ``.png``), as the CLI's ``--plot``."""

def plot_risk_maps(scenario: Scenario, dir: _Path, ext: str = "png") -> list[pathlib.Path]:
    """Draws D, D_L and their relative error (the paper's Figures 4 and 5) into ``dir``."""

def plot_front(points: Sequence[FrontPoint], path: _Path, title: str = ...) -> None:
    """Draws a Pareto front (linearised and true exposure against arrival time)."""
