"""Campaigns: spec generation, a small campaign on a 2-worker LocalCluster with an
infeasible member, an invalid one and a killed worker, Parquet, and the CLI."""

import functools
import subprocess
import sys

import chaos
import cloudpickle
import pandas as pd
import pytest

import uavmilp
from uavmilp import campaigns

# Workers import `chaos` by value: they need not see the tests directory.
cloudpickle.register_pickle_by_value(chaos)

SPEC = """
base = "{base}"
seed = 11
samples = 6

[plan]
time_limit_s = 20.0

[grid]
"objective.mu_risk" = [0.0, 2.0e3]

[random]
radar_x_km = [-1.5, 1.5]
radar_y_km = [0.0, 1.5]
"""


@pytest.fixture
def spec_path(tmp_path, tiny_path):
    p = tmp_path / "spec.toml"
    p.write_text(SPEC.format(base=tiny_path.as_posix()))
    return p


def test_spec_is_reproducible_and_in_the_box(spec_path):
    a = campaigns.load_spec(spec_path).members()
    b = campaigns.load_spec(spec_path).members()
    assert [m.params for m in a] == [m.params for m in b]
    assert len(a) == 6 * 2
    assert len({m.scenario_id for m in a}) == len(a)
    for m in a:
        x, y = m.params["radars[0].position_km"]
        assert -1.5 <= x <= 1.5 and 0.0 <= y <= 1.5
    # The grid points of one sample share its draws; samples differ.
    assert a[0].params["radars[0].position_km"] == a[1].params["radars[0].position_km"]
    assert a[0].params["radars[0].position_km"] != a[2].params["radars[0].position_km"]
    assert [m.params["objective.mu_risk"] for m in a[:2]] == [0.0, 2.0e3]


def test_seed_changes_the_draws(spec_path):
    text = spec_path.read_text().replace("seed = 11", "seed = 12")
    other = spec_path.with_name("other.toml")
    other.write_text(text)
    a = campaigns.load_spec(spec_path).members()
    b = campaigns.load_spec(other).members()
    assert a[0].params != b[0].params
    # Growing `samples` keeps the earlier members.
    more = spec_path.with_name("more.toml")
    more.write_text(spec_path.read_text().replace("samples = 6", "samples = 8"))
    c = campaigns.load_spec(more).members()
    assert [m.params for m in c[: len(a)]] == [m.params for m in a]


def test_bad_spec_is_named(tmp_path, tiny_path):
    p = tmp_path / "bad.toml"
    p.write_text(
        f'base = "{tiny_path.as_posix()}"\n'
        "[random]\nradar_x_km = [2.0, -2.0]\nradar_y_km = [0.0, 1.0]\n"
    )
    with pytest.raises(
        ValueError, match=r"random.radar_x_km = \[2.0, -2.0\]: expected \[low, high\]"
    ):
        campaigns.load_spec(p)
    p.write_text(f'base = "{tiny_path.as_posix()}"\nsample = 3\n')
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['sample'\]"):
        campaigns.load_spec(p)


def test_campaign_survives_infeasible_invalid_and_a_killed_worker(spec_path, tmp_path):
    spec = campaigns.load_spec(spec_path)
    members = spec.members()
    base = spec.base
    members.append(campaigns.Member("infeasible", base, {"time.horizon_steps": 3}))
    members.append(campaigns.Member("invalid", base, {"time.dt_s": -5.0}))
    marker = tmp_path / "killed"
    victim = members[3].scenario_id
    task = functools.partial(chaos.kill_once_then_plan, marker=str(marker), victim=victim)
    out = tmp_path / "rows.parquet"
    df = uavmilp.campaign(
        members, n_workers=2, out=out, task=task, progress=False, time_limit_s=20.0
    )

    assert marker.exists(), "the victim's first run must have killed its worker"
    assert len(df) == len(members)
    assert df["scenario_id"].is_unique
    assert sorted(df["scenario_id"]) == sorted(m.scenario_id for m in members)
    rows = df.set_index("scenario_id")
    assert rows.loc["infeasible", "status"] == "infeasible"
    assert not rows.loc["infeasible", "verified"]
    assert rows.loc["invalid", "status"] == "invalid"
    assert "time.dt_s = -5.0" in rows.loc["invalid", "message"]
    planned = rows.drop(index=["infeasible", "invalid"])
    assert (planned["status"] == "optimal").all(), planned[["status", "message"]]
    assert planned["verified"].all()
    # The parameters are columns; each row is the plan of its member (recomputed here).
    m = members[3]
    direct = uavmilp.plan(base.replace(**m.params), time_limit_s=20.0)
    assert rows.loc[victim, "objective"] == pytest.approx(direct.objective, rel=1e-9)
    assert rows.loc[victim, "radars[0].position_km[0]"] == m.params["radars[0].position_km"][0]
    assert rows.loc[victim, "objective.mu_risk"] == m.params["objective.mu_risk"]
    # Parquet holds the same table.
    pd.testing.assert_frame_equal(pd.read_parquet(out), df)


def test_each_member_runs_once_on_a_given_client(tmp_path, tiny):
    from dask.distributed import Client, LocalCluster

    log = tmp_path / "runs"
    log.mkdir()
    scenarios = {f"m{i}": tiny.replace(**{"objective.mu_risk": 500.0 * i}) for i in range(4)}
    task = functools.partial(chaos.count_runs, log_dir=str(log))
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with Client(cluster) as client:
            df = uavmilp.campaign(
                scenarios, client=client, task=task, progress=False, trajectories=True
            )
            assert client.status == "running"  # a client passed in is left open
    assert sorted(p.name.split("-")[0] for p in log.iterdir()) == sorted(scenarios)
    assert list(df["scenario_id"]) == sorted(scenarios)
    assert (df["status"] == "optimal").all()
    for x, n in zip(df["trajectory_x_km"], df["arrival_time_s"] / 20.0):
        assert len(x) == n + 1


def test_cli_writes_parquet(spec_path, tmp_path):
    small = spec_path.with_name("small.toml")
    small.write_text(spec_path.read_text().replace("samples = 6", "samples = 1"))
    out = tmp_path / "cli.parquet"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "uavmilp",
            "campaign",
            str(small),
            "--out",
            str(out),
            "--workers",
            "1",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert "2 plans (2 optimal)" in p.stdout
    df = pd.read_parquet(out)
    assert len(df) == 2 and (df["status"] == "optimal").all()


def test_cli_reports_a_bad_spec(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('base = "missing.toml"\n')
    r = subprocess.run(
        [sys.executable, "-m", "uavmilp", "campaign", str(p), "--out", str(tmp_path / "x.parquet")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert "missing.toml: cannot read the file" in r.stderr


def test_a_task_that_keeps_killing_workers_is_a_lost_row(tiny):
    import dask

    scenarios = {f"m{i}": tiny.replace(**{"objective.mu_risk": 500.0 * i}) for i in range(3)}
    task = functools.partial(chaos.kill_always, victim="m1")
    # The scheduler gives up on a task after this many lost workers (default 3).
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        df = uavmilp.campaign(scenarios, n_workers=2, task=task, progress=False)
    rows = df.set_index("scenario_id")
    assert rows.loc["m1", "status"] == "lost"
    assert "KilledWorker" in rows.loc["m1", "message"]
    assert (rows.drop(index="m1")["status"] == "optimal").all()
