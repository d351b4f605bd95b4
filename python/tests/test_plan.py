"""plan and its Report against the library's JSON, overrides, outputs, GIL and Ctrl-C."""

import json
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import uavmilp


def test_tiny_plan_is_verified_optimal(tiny_report, tiny):
    r = tiny_report
    assert r.status == "optimal"
    assert r.verified
    assert r.formulation == "decomposed"
    # J = μ1·t_arrival + μ2·Σ e_t (docs/model.md, Eqn 6), recomputed from the report's own figures.
    obj = tiny.to_dict()["objective"]
    assert r.objective == pytest.approx(
        obj["mu_time"] * r.arrival_time_s + obj["mu_risk"] * r.exposure_linear, rel=1e-6
    )
    assert r.best_bound <= r.objective * (1 + 1e-6)
    assert r.exposure_true > 0.0
    # Straight-line distance at top speed bounds the arrival time from below.
    assert r.arrival_time_s >= math.hypot(3.0, 3.0) / (144.0 / 3600.0) - 1e-6


def test_report_matches_the_cli_json(tiny_report):
    j = json.loads(tiny_report.to_json())
    r = tiny_report
    assert j["status"] == r.status
    for k in ("objective", "best_bound", "arrival_time_s", "exposure_linear", "exposure_true"):
        assert j[k] == getattr(r, k), k
    assert j["verification"]["passed"] is r.verified
    assert tiny_report.to_dict() == j


def test_trajectory_arrays_match_the_json_rows(tiny_report):
    rows = json.loads(tiny_report.to_json())["trajectory"]
    tr = tiny_report.trajectory
    assert tr["t"].dtype == np.int64
    assert len(rows) == len(tr["t"]) == tiny_report.arrival_step + 1
    for name in ("t", "time_s", "x_km", "y_km", "vx_kmh", "vy_kmh", "ux_ms2", "uy_ms2", "cell"):
        want = np.array([np.nan if row[name] is None else row[name] for row in rows], dtype=float)
        np.testing.assert_array_equal(tr[name].astype(float), want, err_msg=name)
    assert tr["time_s"][-1] == tiny_report.arrival_time_s
    assert tr["x_km"][0] == -1.5 and tr["y_km"][0] == -1.5
    assert np.isnan(tr["ux_ms2"][-1]) and np.isnan(tr["cell"][0])


def test_to_pandas_has_the_trajectory_columns(tiny_report):
    df = tiny_report.to_pandas()
    assert list(df.columns) == list(tiny_report.trajectory)
    assert len(df) == tiny_report.arrival_step + 1


def test_mu_risk_override_equals_replace(tiny):
    a = uavmilp.plan(tiny, mu_risk=0.0)
    b = uavmilp.plan(tiny.replace(**{"objective.mu_risk": 0.0}))
    assert a.status == b.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=1e-9)
    # μ2 = 0: the objective is the arrival time alone.
    assert a.objective == pytest.approx(a.arrival_time_s, rel=1e-9)
    assert a.scenario.to_dict()["objective"]["mu_risk"] == 0.0


def test_formulations_agree(tiny, tiny_report):
    r = uavmilp.plan(tiny, formulation="canonical")
    assert r.formulation == "canonical"
    assert r.status == "optimal" and r.verified
    assert r.objective == pytest.approx(tiny_report.objective, rel=1e-5)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"mu_risk": -1.0}, "objective.mu_risk"),
        ({"mu_risk": float("nan")}, "objective.mu_risk"),
        ({"time_limit_s": 0.0}, "solver.time_limit_s"),
        ({"gap": 1.5}, "solver.mip_rel_gap"),
    ],
)
def test_bad_override_names_the_field(tiny, kwargs, field):
    with pytest.raises(uavmilp.ScenarioError) as e:
        uavmilp.plan(tiny, **kwargs)
    assert e.value.field == field


def test_bad_formulation_is_a_value_error(tiny):
    with pytest.raises(ValueError, match=r'formulation = "fast"'):
        uavmilp.plan(tiny, formulation="fast")


def test_infeasible_is_a_status_not_an_error(tiny):
    r = uavmilp.plan(tiny.replace(**{"time.horizon_steps": 3}))
    assert r.status == "infeasible"
    assert r.message  # the cause, in words
    assert r.objective is None and r.arrival_time_s is None and r.exposure_true is None
    assert not r.verified
    assert all(len(v) == 0 for v in r.trajectory.values())


def test_csv_and_export(tiny_report, tmp_path):
    path = tmp_path / "t.csv"
    tiny_report.export(path)
    assert path.read_text() == tiny_report.to_csv()
    assert tiny_report.to_csv().count("\n") == tiny_report.arrival_step + 2  # header + rows
    with pytest.raises(uavmilp.Error, match=r"\[geo\]"):
        tiny_report.export(tmp_path / "t.geojson")
    with pytest.raises(ValueError, match=r"\.geojson"):
        tiny_report.export(tmp_path / "t.txt")


def test_plots_write_pictures(tiny, tiny_report, tmp_path):
    path = tmp_path / "t.png"
    uavmilp.plot_trajectories(tiny, [tiny_report], path, labels=["μ2 = 2e3"])
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    maps = uavmilp.plot_risk_maps(tiny, tmp_path / "maps", "svg")
    assert [os.path.basename(p) for p in maps] == [
        "detection.svg",
        "linearised.svg",
        "relative-error.svg",
    ]
    with pytest.raises(ValueError, match="labels"):
        uavmilp.plot_trajectories(tiny, [tiny_report], path, labels=["a", "b"])


def test_sweep_matches_single_plans(tiny):
    points = uavmilp.sweep(tiny, [0.0, 2.0e3])
    assert [mu for mu, _ in points] == [0.0, 2.0e3]
    for mu, r in points:
        single = uavmilp.plan(tiny, mu_risk=mu)
        assert r.status == single.status == "optimal"
        assert r.objective == pytest.approx(single.objective, rel=1e-6)
    with pytest.raises(uavmilp.ScenarioError, match=r"mu_risk\[1\]"):
        uavmilp.sweep(tiny, [0.0, -1.0])


def test_front_is_sorted_and_monotone(tiny, tmp_path):
    points = uavmilp.front(tiny, 2)
    assert len(points) >= 2
    times = [p.arrival_time_s for p in points]
    assert times == sorted(times)
    # Pareto: later arrival never costs more exposure.
    for a, b in zip(points, points[1:]):
        assert b.exposure_linear <= a.exposure_linear * (1 + 1e-6)
    assert all(p.report.verified for p in points)
    uavmilp.plot_front(points, tmp_path / "front.svg")
    assert (tmp_path / "front.svg").read_text().startswith("<svg")


def _slow(scenarios_dir, time_limit_s):
    # The paper's example in the paper's encoding with no gap: far beyond a minute to prove
    # optimal, so that the solve lasts until its limit or the interrupt.
    s = uavmilp.Scenario.from_toml(scenarios_dir / "paper-fig6.toml")
    return dict(scenario=s, formulation="paper", gap=0.0, time_limit_s=time_limit_s)


def test_gil_is_released_while_solving(scenarios_dir):
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    kw = _slow(scenarios_dir, 1.5)
    t.start()
    start = time.perf_counter()
    r = uavmilp.plan(kw.pop("scenario"), **kw)
    end = time.perf_counter()
    done.set()
    t.join()
    assert end - start > 0.3, "the solve must last long enough to tell"
    during = [x for x in ticks if start + 0.1 < x < end - 0.1]
    # With the GIL held the whole call, the other thread could not have ticked at all; with
    # it released it ticks about once a millisecond (far fewer on a loaded machine).
    assert len(during) >= 20, len(during)
    assert r.status == "time_limit"


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals")
def test_ctrl_c_interrupts_the_solve(scenarios_dir):
    kw = _slow(scenarios_dir, 60.0)
    # A process started from a background job inherits SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler: install it, as an interactive Python has it.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        start = time.perf_counter()
        r = uavmilp.plan(kw.pop("scenario"), **kw)
        elapsed = time.perf_counter() - start
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert r.status == "interrupted", (r.status, elapsed)
    assert elapsed < 30.0
