"""``python -m uavmilp campaign SPEC.toml --out results.parquet``: a campaign from a spec."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uavmilp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("campaign", help="run the plans of a campaign spec on Dask")
    c.add_argument("spec", help="the campaign spec (TOML)")
    c.add_argument("--out", required=True, help="the Parquet file of the rows")
    c.add_argument("--scheduler", help="address of a Dask scheduler (default: a LocalCluster)")
    c.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core)")
    c.add_argument("--time-limit", type=float, help="solver time limit per plan, seconds")
    c.add_argument(
        "--trajectories", action="store_true", help="add the trajectories as list columns"
    )
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)

    import uavmilp
    from uavmilp import campaigns

    try:
        spec = campaigns.load_spec(args.spec)
    except (OSError, ValueError, uavmilp.Error) as e:
        print(f"uavmilp: {e}", file=sys.stderr)
        return 2
    client = None
    if args.scheduler:
        from dask.distributed import Client

        client = Client(args.scheduler)
    df = campaigns.run(
        spec,
        client=client,
        n_workers=args.workers,
        out=args.out,
        trajectories=args.trajectories,
        progress=not args.quiet,
        time_limit_s=args.time_limit,
    )
    counts = df["status"].value_counts().to_dict()
    summary = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    print(f"{len(df)} plans ({summary}) → {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
