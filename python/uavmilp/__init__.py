"""UAV trajectory planning by MILP under radar detection risk, from Python.

A thin layer over the Rust library ``uavmilp``: scenarios are read and validated by the
library, plans are solved by it (HiGHS) with the GIL released, and every trajectory is
re-checked by its independent verifier. Campaigns of many plans run on Dask
(:func:`uavmilp.campaign`).

>>> import uavmilp
>>> s = uavmilp.Scenario.from_toml("scenarios/paper-fig6.toml")   # doctest: +SKIP
>>> r = uavmilp.plan(s, time_limit_s=60)                           # doctest: +SKIP
>>> r.status, r.objective, r.verified                              # doctest: +SKIP
"""

import copyreg as _copyreg
from os import fspath as _fspath

from uavmilp._core import (
    Error,
    FrontError,
    FrontPoint,
    Report,
    Scenario,
    ScenarioError,
    __version__,
    front,
    plan,
    plot_front,
    plot_risk_maps,
    plot_trajectories,
    sweep,
)

__all__ = [
    "Error",
    "FrontError",
    "FrontPoint",
    "Report",
    "Scenario",
    "ScenarioError",
    "__version__",
    "campaign",
    "front",
    "plan",
    "plot_front",
    "plot_risk_maps",
    "plot_trajectories",
    "sweep",
]


def _scenario_from_state(toml_text, source_name, base_dir):
    return Scenario.from_toml_str(toml_text, source_name=source_name, base_dir=base_dir)


def _reduce_scenario(s):
    # Pickled as its TOML text and the directory its tables are read from, so that a
    # scenario travels to Dask workers and is validated again there.
    return _scenario_from_state, (s.to_toml(), s.name, _fspath(s.base_dir))


_copyreg.pickle(Scenario, _reduce_scenario)


def campaign(scenarios, **kwargs):
    """Runs many plans on Dask and returns one row per plan; see
    :func:`uavmilp.campaigns.run` for the arguments. Dask is imported on first use, so that
    ``import uavmilp`` does not need it."""
    from uavmilp import campaigns

    return campaigns.run(scenarios, **kwargs)
