"""Throughput of a campaign on a 2-worker LocalCluster against 1 worker, and the overhead per
plan against calling `uavmilp.plan` in a loop, in one run: the plans are split in blocks and
each block runs in the loop, on 1 worker and on 2 workers in turn, so that changes in the
machine's load hit the three alike.

    python python/examples/bench_campaign.py [--plans 200] [--out rows.parquet] [--instant]

The members come from `monte-carlo.toml` (random radar positions). Both clusters are started
before the clock runs (their start-up is reported on its own) and stay up between blocks.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import psutil  # a dependency of dask.distributed

import uavmilp
from uavmilp import campaigns

HERE = Path(__file__).resolve().parent


def cpu_s(procs):
    """CPU seconds (user + system) used so far by these processes."""
    total = 0.0
    for p in procs:
        t = p.cpu_times()
        total += t.user + t.system
    return total


def loop(members):
    me = psutil.Process()
    start, cpu0 = time.perf_counter(), cpu_s([me])
    statuses = [uavmilp.plan(m.base.replace(**m.params), time_limit_s=60.0).status for m in members]
    return time.perf_counter() - start, cpu_s([me]) - cpu0, statuses


def start_cluster(n_workers):
    from dask.distributed import Client, LocalCluster

    before = {p.pid for p in psutil.Process().children(recursive=True)}
    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    client = Client(cluster)
    client.wait_for_workers(n_workers)
    startup = time.perf_counter() - t0
    # This cluster's processes (nannies and workers), and this process (client, scheduler).
    procs = [p for p in psutil.Process().children(recursive=True) if p.pid not in before]
    return cluster, client, startup, [psutil.Process()] + procs


def campaign(members, client, procs):
    start, cpu0 = time.perf_counter(), cpu_s(procs)
    df = uavmilp.campaign(members, client=client, progress=False, time_limit_s=60.0)
    return time.perf_counter() - start, cpu_s(procs) - cpu0, df


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plans", type=int, default=200)
    ap.add_argument("--blocks", type=int, default=4)
    ap.add_argument("--spec", default=str(HERE / "monte-carlo.toml"))
    ap.add_argument("--out", help="the rows of the 2-worker campaign (Parquet)")
    ap.add_argument(
        "--instant",
        action="store_true",
        help="cut every horizon to 3 steps: each plan is then proven infeasible before any "
        "MILP (risk fit and diagnosis only), which isolates the campaign's cost per plan",
    )
    args = ap.parse_args()

    members = campaigns.load_spec(args.spec).members()[: args.plans]
    if args.instant:
        members = [
            campaigns.Member(m.scenario_id, m.base, {**m.params, "time.horizon_steps": 3}, m.sample)
            for m in members
        ]
    n = len(members)
    print(f"{n} plans in {args.blocks} blocks, {os.cpu_count()} cores")
    c1, client1, s1, procs1 = start_cluster(1)
    c2, client2, s2, procs2 = start_cluster(2)
    t = {"loop": 0.0, "1 worker": 0.0, "2 workers": 0.0}
    cpu = dict.fromkeys(t, 0.0)
    frames = []
    size = -(-n // args.blocks)
    for b in range(0, n, size):
        block = members[b : b + size]
        dt, dc, statuses = loop(block)
        t["loop"] += dt
        cpu["loop"] += dc
        dt1, dc1, df1 = campaign(block, client1, procs1)
        t["1 worker"] += dt1
        cpu["1 worker"] += dc1
        dt2, dc2, df2 = campaign(block, client2, procs2)
        t["2 workers"] += dt2
        cpu["2 workers"] += dc2
        assert list(df1["status"]) == list(df2["status"]) == statuses
        frames.append(df2)
        print(
            f"  block {b // size + 1}: loop {dt:.1f} s ({dc:.1f} s CPU), 1 worker {dt1:.1f} s "
            f"({dc1:.1f} s CPU), 2 workers {dt2:.1f} s ({dc2:.1f} s CPU); load "
            f"{os.getloadavg()[0]:.1f}",
            flush=True,
        )
    for client, cluster in ((client1, c1), (client2, c2)):
        client.close()
        cluster.close()

    import pandas as pd

    df = pd.concat(frames, ignore_index=True)
    if args.out:
        df.to_parquet(args.out, index=False)
    print(
        f"statuses: {df['status'].value_counts().to_dict()}, verified: {int(df['verified'].sum())}"
    )
    for k, v in t.items():
        print(
            f"{k:>10}: {v:7.1f} s wall  {n / v:6.2f} plans/s  {cpu[k]:7.1f} s CPU  "
            f"{cpu[k] / n * 1e3:6.0f} ms CPU/plan"
        )
    print(f"cluster start-up (not in the times): 1 worker {s1:.1f} s, 2 workers {s2:.1f} s")
    print(f"speed-up, 2 workers against 1: {t['1 worker'] / t['2 workers']:.2f}×")
    print(
        "overhead per plan, 1 worker against the loop: "
        f"{(t['1 worker'] - t['loop']) / n * 1e3:+.1f} ms wall, "
        f"{(cpu['1 worker'] - cpu['loop']) / n * 1e3:+.1f} ms CPU"
    )
    print(f"time in plan_row on the workers (2-worker run): {df['wall_time_s'].sum():.1f} s")


if __name__ == "__main__":
    main()
