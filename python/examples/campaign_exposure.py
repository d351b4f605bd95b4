"""The distribution of true exposure over a Monte-Carlo campaign (random radar positions).

    python python/examples/campaign_exposure.py --out docs/campaign-exposure.png
    python python/examples/campaign_exposure.py --rows rows.parquet --out docs/campaign-exposure.png

Without `--rows`, runs the campaign of `monte-carlo.toml` (200 plans of the paper's
Figure 6 scenario, its radar drawn uniformly in a 6 × 6 km box) on a LocalCluster and keeps
its rows in `--save` (Parquet). Left: histogram of the true exposure of the verified optimal
plans; right: where the radar was, coloured by that exposure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import uavmilp

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spec", default=str(HERE / "monte-carlo.toml"))
    ap.add_argument("--rows", help="read the campaign's rows from this Parquet file")
    ap.add_argument(
        "--save", default="campaign-rows.parquet", help="where a new campaign's rows go"
    )
    ap.add_argument("--workers", type=int, help="LocalCluster workers (default: one per core)")
    ap.add_argument("--out", default="campaign-exposure.png")
    args = ap.parse_args()

    if args.rows:
        df = pd.read_parquet(args.rows)
    else:
        df = uavmilp.campaign(args.spec, n_workers=args.workers, out=args.save)
    ok = df[(df["status"] == "optimal") & df["verified"]]
    print(f"{len(df)} plans: {df['status'].value_counts().to_dict()}; {len(ok)} verified optimal")
    e = ok["exposure_true"].to_numpy()
    print(
        f"true exposure: median {np.median(e):.3e}, 5–95 % [{np.quantile(e, 0.05):.3e}, "
        f"{np.quantile(e, 0.95):.3e}], max {e.max():.3e} (D·s)"
    )

    base = uavmilp.Scenario.from_toml(HERE / "../../scenarios/paper-fig6.toml").to_dict()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    # Log bins where the exposures span orders of magnitude, even ones otherwise.
    wide = e.max() > 10 * e.min()
    bins = np.geomspace(e.min(), e.max(), 30) if wide else 25
    ax1.hist(e, bins=bins, color="#3060c0", edgecolor="white")
    if wide:
        ax1.set_xscale("log")
    else:
        ax1.ticklabel_format(axis="x", style="sci", scilimits=(-2, 2))
    ax1.set_xlabel("true exposure Σ D·Δt of the optimal trajectory (D·s)")
    ax1.set_ylabel("plans")
    ax1.set_title(f"{len(ok)} verified optimal plans, radar placed at random")
    ax1.axvline(np.median(e), color="black", lw=1, ls="--", label=f"median {np.median(e):.2e}")
    ax1.legend()

    sc = ax2.scatter(
        ok["radars[0].position_km[0]"],
        ok["radars[0].position_km[1]"],
        c=e,
        s=18,
        cmap="viridis",
        norm=matplotlib.colors.LogNorm() if wide else None,
    )
    fig.colorbar(sc, ax=ax2, label="true exposure (D·s)")
    for o in base.get("obstacles", []):
        (x0, x1), (y0, y1) = o["x_km"], o["y_km"]
        ax2.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, color="grey", alpha=0.5))
    m = base["mission"]
    ax2.plot(*m["start_km"], "k^", label="start")
    ax2.plot(*m["target_km"], "k*", ms=10, label="target")
    ax2.set_xlim(*base["region"]["x_km"])
    ax2.set_ylim(*base["region"]["y_km"])
    ax2.set_aspect("equal")
    ax2.set_xlabel("radar x (km)")
    ax2.set_ylabel("radar y (km)")
    ax2.set_title("radar position and the exposure it costs")
    ax2.legend(loc="upper left")
    fig.savefig(args.out, dpi=110)
    print(f"→ {args.out}")


if __name__ == "__main__":
    main()
