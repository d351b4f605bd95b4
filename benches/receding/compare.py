#!/usr/bin/env python3
"""Receding-horizon cost against the full-horizon optimum (issue #6).

For every scenario: the ordinary exact solve (its optimum J*), then `--receding H:E` with and
without the cost-to-go, H = max(6, ceil(arrival*/2)), E = 2. Prints a Markdown table and
writes benches/receding/compare.json. Run from the repository root after
`cargo build --release`:  python3 benches/receding/compare.py [BINARY]
"""
import json, math, subprocess, sys, tempfile, os

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/uavmilp"
SCENARIOS = [
    "benches/scenarios/richards-how-3.toml",
    "benches/scenarios/paper-mu0.toml",
    "benches/scenarios/paper-mu27000.toml",
    "benches/scenarios/paper-mu28000.toml",
    "benches/scenarios/cells-4x4.toml",
    "benches/scenarios/obstacles-1.toml",
    "benches/scenarios/horizon-20.toml",
]


def run(args):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "r.json")
        subprocess.run([BIN, "solve", *args, "--json", path, "--quiet"], check=False)
        with open(path) as f:
            return json.load(f)


rows = []
for sc in SCENARIOS:
    full = run([sc, "--time-limit", "120"])
    arrival = full["arrival_step"]
    h = max(6, math.ceil(arrival / 2))
    row = {"scenario": full["scenario"], "status": full["status"], "optimum": full["objective"],
           "arrival": arrival, "H": h, "E": 2}
    for ctg in (True, False):
        args = [sc, "--receding", f"{h}:2", "--time-limit", "30"] + ([] if ctg else ["--no-cost-to-go"])
        r = run(args)
        rec = r["receding"]
        key = "ctg" if ctg else "no_ctg"
        row[key] = {
            "status": rec["status"],
            "objective": r["objective"] if rec["status"] == "arrived" else None,
            "verified": bool(r["verification"] and r["verification"]["passed"]),
            "iterations": len(rec["iterations"]),
            "median_s": rec["solve_time_median_s"],
            "max_s": rec["solve_time_max_s"],
        }
    rows.append(row)
    print(json.dumps(row), file=sys.stderr)

with open("benches/receding/compare.json", "w") as f:
    json.dump(rows, f, indent=1)


def cell(r, opt):
    if r["objective"] is None:
        return f"{r['status']} (no arrival)"
    return f"{r['objective']:.2f} ({100 * (r['objective'] / opt - 1):+.2f} %)"


print("| scenario | full optimum J* (status) | H:E | receding, cost-to-go | receding, no cost-to-go | solve per re-plan median / max (s) |")
print("|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['scenario']} | {r['optimum']:.2f} ({r['status']}) | {r['H']}:{r['E']} | {cell(r['ctg'], r['optimum'])} | "
          f"{cell(r['no_ctg'], r['optimum'])} | {r['ctg']['median_s']:.2f} / {r['ctg']['max_s']:.2f} |")
