"""Campaigns: many plans on Dask distributed, one row per plan.

A campaign is a list of :class:`Member` (an id, a base scenario and the fields that vary),
written by hand or generated from a spec file (:func:`load_spec`). :func:`run` sends one
task per member to a Dask cluster (an in-process ``LocalCluster`` by default, or any
``dask.distributed.Client``); each task is the pure function :func:`plan_row` of its inputs,
so a task retried after a lost worker gives the same row (timings aside), and the campaign
keeps exactly one row per member. A plan that is infeasible, hits its limit or fails is a
row with its status and message, never an exception.

Spec files (TOML; paths relative to the spec)::

    base = "../scenarios/paper-fig6.toml"
    seed = 7            # the random draws depend on (seed, sample) only
    samples = 200       # random draws; each is combined with every grid point

    [plan]              # keyword overrides of uavmilp.plan
    time_limit_s = 30.0
    gap = 1e-4

    [grid]              # every combination of these values (dotted paths of the scenario)
    "objective.mu_risk" = [1.0e4, 2.7e4]
    "vehicle.altitude_km" = [5.0, 10.0]

    [random]
    radar_x_km = [-3.0, 3.0]      # every radar's position drawn uniformly in this box
    radar_y_km = [-3.0, 3.0]
    [random.uniform]              # any number field drawn uniformly in [low, high]
    "objective.mu_risk" = [0.0, 5.0e4]
"""

from __future__ import annotations

import itertools
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from uavmilp._core import Scenario, ScenarioError, plan

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on 3.9 and 3.10 only
    import tomli as tomllib

__all__ = [
    "Member",
    "Spec",
    "load_spec",
    "members_of",
    "plan_row",
    "run",
    "COLUMNS",
]

#: The columns of every campaign row, in order (parameter columns come after
#: ``scenario_id`` and ``sample``; trajectory columns at the end when asked for).
COLUMNS = [
    "scenario_id",
    "sample",
    "status",
    "message",
    "objective",
    "best_bound",
    "mip_gap",
    "arrival_time_s",
    "exposure_linear",
    "exposure_true",
    "detection_probability",
    "verified",
    "solve_time_s",
    "build_time_s",
    "wall_time_s",
    "cpu_time_s",
    "nodes",
]

#: Statuses of rows whose plan never ran: the member's scenario is invalid ("invalid"), the
#: task raised ("failed"), or the cluster gave up on it ("lost").
STATUS_INVALID = "invalid"
STATUS_FAILED = "failed"
STATUS_LOST = "lost"


@dataclass(frozen=True)
class Member:
    """One plan of a campaign: ``base`` with the fields at the dotted paths of ``params``
    replaced (validated on the worker, so that a bad member is a row, not a crash)."""

    scenario_id: str
    base: Scenario
    params: Mapping[str, Any] = field(default_factory=dict)
    sample: int | None = None


@dataclass(frozen=True)
class Spec:
    """A campaign spec: a base scenario, grid and random variations, plan overrides."""

    base: Scenario
    seed: int = 0
    samples: int = 1
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    radar_x_km: tuple[float, float] | None = None
    radar_y_km: tuple[float, float] | None = None
    uniform: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    plan: Mapping[str, Any] = field(default_factory=dict)

    def members(self) -> list[Member]:
        """Every member, in a fixed order: samples outer, grid points inner. The draws of
        sample k come from a generator seeded by (seed, k) alone, so that growing
        ``samples`` or the grid keeps the earlier members as they were, and all grid points
        of one sample share its draws (common random numbers)."""
        keys = list(self.grid)
        points = list(itertools.product(*(self.grid[k] for k in keys)))
        n_radars = len(self.base.to_dict().get("radars", []))
        out = []
        for k in range(self.samples):
            rng = np.random.default_rng([self.seed, k])
            drawn: dict[str, Any] = {}
            if self.radar_x_km is not None:
                for i in range(n_radars):
                    x = float(rng.uniform(*self.radar_x_km))
                    y = float(rng.uniform(*self.radar_y_km))
                    drawn[f"radars[{i}].position_km"] = [x, y]
            for path, (low, high) in self.uniform.items():
                drawn[path] = float(rng.uniform(low, high))
            for g, point in enumerate(points):
                params = dict(drawn)
                params.update(zip(keys, point))
                out.append(
                    Member(
                        scenario_id=f"{k:05d}-{g:03d}",
                        base=self.base,
                        params=params,
                        sample=k,
                    )
                )
        return out


def _pair(spec_path: Path, name: str, value: Any) -> tuple[float, float]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not value[0] <= value[1]
    ):
        raise ValueError(f"{spec_path}: {name} = {value!r}: expected [low, high] with low ≤ high")
    return (float(value[0]), float(value[1]))


_SPEC_KEYS = {"base", "seed", "samples", "plan", "grid", "random"}
_RANDOM_KEYS = {"radar_x_km", "radar_y_km", "uniform"}
_PLAN_KEYS = {"mu_risk", "time_limit_s", "gap", "formulation"}


def load_spec(path: str | os.PathLike) -> Spec:
    """Reads a campaign spec (see the module's docs); the base scenario is read and
    validated now, relative to the spec's directory."""
    path = Path(path)
    with open(path, "rb") as f:
        raw = tomllib.load(f)
    unknown = set(raw) - _SPEC_KEYS
    if unknown:
        raise ValueError(
            f"{path}: unknown key(s) {sorted(unknown)}: expected some of {sorted(_SPEC_KEYS)}"
        )
    if "base" not in raw or not isinstance(raw["base"], str):
        raise ValueError(f"{path}: base: expected the path of the base scenario (a string)")
    base = Scenario.from_toml(path.parent / raw["base"])
    seed, samples = raw.get("seed", 0), raw.get("samples", 1)
    for name, v, low in (("seed", seed, 0), ("samples", samples, 1)):
        if not isinstance(v, int) or isinstance(v, bool) or v < low:
            raise ValueError(f"{path}: {name} = {v!r}: expected an integer ≥ {low}")
    grid = raw.get("grid", {})
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ValueError(f"{path}: grid.{k} = {values!r}: expected a non-empty list")
    plan_kwargs = raw.get("plan", {})
    unknown = set(plan_kwargs) - _PLAN_KEYS
    if unknown:
        raise ValueError(
            f"{path}: plan: unknown key(s) {sorted(unknown)}: expected some of {sorted(_PLAN_KEYS)}"
        )
    random = raw.get("random", {})
    unknown = set(random) - _RANDOM_KEYS
    if unknown:
        raise ValueError(
            f"{path}: random: unknown key(s) {sorted(unknown)}: "
            f"expected some of {sorted(_RANDOM_KEYS)}"
        )
    box = [random.get("radar_x_km"), random.get("radar_y_km")]
    if (box[0] is None) != (box[1] is None):
        raise ValueError(f"{path}: random: give both radar_x_km and radar_y_km, or neither")
    rx = _pair(path, "random.radar_x_km", box[0]) if box[0] is not None else None
    ry = _pair(path, "random.radar_y_km", box[1]) if box[1] is not None else None
    uniform = {
        k: _pair(path, f"random.uniform.{k}", v) for k, v in random.get("uniform", {}).items()
    }
    return Spec(
        base=base,
        seed=seed,
        samples=samples,
        grid=grid,
        radar_x_km=rx,
        radar_y_km=ry,
        uniform=uniform,
        plan=plan_kwargs,
    )


def members_of(scenarios: Any) -> tuple[list[Member], dict[str, Any]]:
    """The members of a campaign and the spec's plan overrides, from a spec path, a
    :class:`Spec`, a mapping id → Scenario, or a sequence of Scenario or Member."""
    if isinstance(scenarios, (str, os.PathLike)):
        scenarios = load_spec(scenarios)
    if isinstance(scenarios, Spec):
        return scenarios.members(), dict(scenarios.plan)
    if isinstance(scenarios, Mapping):
        items: Iterable[tuple[str, Any]] = ((str(k), v) for k, v in scenarios.items())
    else:
        items = ((f"{i:05d}", s) for i, s in enumerate(scenarios))
    out = []
    for sid, s in items:
        if isinstance(s, Member):
            out.append(s)
        elif isinstance(s, Scenario):
            out.append(Member(scenario_id=sid, base=s))
        else:
            raise TypeError(f"campaign member {sid}: expected a Scenario or a Member, got {s!r}")
    ids = [m.scenario_id for m in out]
    if len(set(ids)) != len(ids):
        dup = sorted({i for i in ids if ids.count(i) > 1})
        raise ValueError(f"campaign: scenario ids {dup[:5]} appear more than once")
    return out, {}


def _param_columns(params: Mapping[str, Any]) -> dict[str, Any]:
    # A list value (a position) becomes one column per entry: `radars[0].position_km[1]`.
    cols: dict[str, Any] = {}
    for k, v in params.items():
        if isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                cols[f"{k}[{i}]"] = x
        else:
            cols[k] = v
    return cols


def plan_row(task: Mapping[str, Any]) -> dict[str, Any]:
    """Plans one member and returns its row; never raises for a bad member or plan.

    ``task`` holds plain data only (what :func:`run` builds): ``scenario_id``, ``sample``,
    ``base_toml``, ``base_name``, ``base_dir``, ``params`` (dotted path → value),
    ``plan`` (keyword arguments of :func:`uavmilp.plan`) and ``trajectory`` (bool)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {c: None for c in COLUMNS}
    row.update(scenario_id=task["scenario_id"], sample=task.get("sample"), verified=False)
    row.update(_param_columns(task["params"]))
    try:
        s = Scenario.from_toml_str(
            task["base_toml"], source_name=task["base_name"], base_dir=task["base_dir"]
        )
        if task["params"]:
            s = s.replace(**task["params"])
        r = plan(s, **task["plan"])
    except ScenarioError as e:
        row.update(status=STATUS_INVALID, message=str(e))
    except Exception as e:  # noqa: BLE001 - a failed plan is a row with its reason
        row.update(status=STATUS_FAILED, message=f"{type(e).__name__}: {e}")
    else:
        row.update(
            status=r.status,
            message=r.message,
            objective=r.objective,
            best_bound=r.best_bound,
            mip_gap=r.mip_gap,
            arrival_time_s=r.arrival_time_s,
            exposure_linear=r.exposure_linear,
            exposure_true=r.exposure_true,
            detection_probability=r.detection_probability,
            verified=r.verified,
            solve_time_s=r.solve_time_s,
            build_time_s=r.build_time_s,
            nodes=r.nodes,
        )
        if task.get("trajectory"):
            tr = r.trajectory
            for name in ("time_s", "x_km", "y_km", "vx_kmh", "vy_kmh"):
                row[f"trajectory_{name}"] = tr[name].tolist()
    # The worker's CPU time over the task (the solve runs on a thread of this process): on a
    # shared machine it tells the plan's cost apart from the time spent waiting for a core.
    row["wall_time_s"] = time.perf_counter() - start
    row["cpu_time_s"] = time.process_time() - cpu_start
    return row


def _tasks(members: Sequence[Member], plan_kwargs: Mapping[str, Any], trajectory: bool):
    texts: dict[int, str] = {}  # one TOML text per distinct base scenario
    for m in members:
        text = texts.setdefault(id(m.base), m.base.to_toml())
        yield {
            "scenario_id": m.scenario_id,
            "sample": m.sample,
            "base_toml": text,
            "base_name": m.base.name,
            # Absolute, for workers whose current directory is another one.
            "base_dir": os.path.abspath(m.base.base_dir),
            "params": dict(m.params),
            "plan": dict(plan_kwargs),
            "trajectory": trajectory,
        }


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the campaign extra
        return None
    return tqdm(total=total, unit="plan", desc="campaign", file=sys.stderr)


def run(
    scenarios: Any,
    *,
    client: Any = None,
    n_workers: int | None = None,
    out: str | os.PathLike | None = None,
    trajectories: bool = False,
    progress: bool = True,
    retries: int = 1,
    task: Callable[[Mapping[str, Any]], dict[str, Any]] = plan_row,
    mu_risk: float | None = None,
    time_limit_s: float | None = None,
    gap: float | None = None,
    formulation: str | None = None,
):
    """Runs the campaign on Dask and returns a pandas DataFrame, one row per member
    (sorted by ``scenario_id``; columns :data:`COLUMNS` plus one per varied parameter).

    scenarios: a spec path, a :class:`Spec`, a mapping id → Scenario, or a sequence of
        Scenario or :class:`Member`.
    client: a ``dask.distributed.Client``; by default an in-process ``LocalCluster`` with
        ``n_workers`` (default: the number of cores) single-threaded worker processes,
        closed at the end.
    out: write the table to this Parquet file (pyarrow) as well.
    trajectories: add the columns ``trajectory_time_s``, ``trajectory_x_km``, … (lists).
    retries: times Dask re-runs a task that raised (a lost worker's tasks are rescheduled
        by the scheduler on their own); a task that still fails is a row "lost".
    task: the function run per member (default :func:`plan_row`); it must be importable or
        picklable on the workers.
    mu_risk, time_limit_s, gap, formulation: overrides of :func:`uavmilp.plan` for every
        member (over those of the spec's ``[plan]`` table).
    """
    import pandas as pd
    from dask.base import tokenize
    from dask.distributed import Client, LocalCluster, as_completed

    members, plan_kwargs = members_of(scenarios)
    for k, v in (
        ("mu_risk", mu_risk),
        ("time_limit_s", time_limit_s),
        ("gap", gap),
        ("formulation", formulation),
    ):
        if v is not None:
            plan_kwargs[k] = v
    tasks = list(_tasks(members, plan_kwargs, trajectories))

    own = client is None
    cluster = None
    if own:
        cluster = LocalCluster(
            n_workers=n_workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    try:
        # Keys from the task's content: the same member gives the same key, and Dask runs
        # a key once however often it is submitted.
        keys = [f"uavmilp-plan-{t['scenario_id']}-{tokenize(t)}" for t in tasks]
        futures = client.map(task, tasks, key=keys, retries=retries, pure=True)
        by_key = dict(zip(keys, tasks))
        rows: dict[str, dict[str, Any]] = {}
        bar = _progress(len(futures), progress)
        for fut in as_completed(futures):
            t = by_key[fut.key]
            try:
                # Waits if the result was lost with its worker after it finished (the
                # scheduler recomputes it): the status alone would race with that.
                row = fut.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: a row, not a crash
                row = {c: None for c in COLUMNS}
                row.update(
                    scenario_id=t["scenario_id"],
                    sample=t["sample"],
                    verified=False,
                    status=STATUS_LOST,
                    message=f"{type(exc).__name__}: {exc}",
                )
                row.update(_param_columns(t["params"]))
            rows[row["scenario_id"]] = row
            fut.release()
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
    finally:
        if own:
            client.close()
            cluster.close()

    df = pd.DataFrame([rows[t["scenario_id"]] for t in tasks])
    params = [c for c in df.columns if c not in COLUMNS and not c.startswith("trajectory_")]
    traj = [c for c in df.columns if c.startswith("trajectory_")]
    df = df[COLUMNS[:2] + params + COLUMNS[2:] + traj]
    df = df.sort_values("scenario_id", kind="stable").reset_index(drop=True)
    for c in (
        "objective",
        "best_bound",
        "mip_gap",
        "arrival_time_s",
        "exposure_linear",
        "exposure_true",
        "detection_probability",
        "solve_time_s",
        "build_time_s",
        "wall_time_s",
        "cpu_time_s",
    ):
        df[c] = df[c].astype("float64")
    df["verified"] = df["verified"].astype(bool)
    df["nodes"] = df["nodes"].astype("Int64")
    df["sample"] = df["sample"].astype("Int64")
    if out is not None:
        df.to_parquet(out, index=False)
    return df
