#!/bin/sh
# The README's "Radar models" table: every fit on the built-in scenario and on the
# low-altitude scenarios (the paper's at 2 km; radar-probability at 1 km with P_D models).
# Usage: docs/radar-fits.sh [path/to/uavmilp]; TABLE_ONLY=1 only re-reads the JSON.
set -e
B=${1:-target/release/uavmilp}
OUT=${OUT:-/tmp/uavmilp-radar-fits}
mkdir -p "$OUT"
run() { # name, args...
  name=$1; shift
  "$B" solve "$@" --time-limit 120 --json "$OUT/$name.json" > "$OUT/$name.txt" || true
}
if [ -z "$TABLE_ONLY" ]; then
run fig6-ls
run fig6-fp --fit five-point
run fig6-cons --fit conservative
run fig6-refined --refine 0.02
run prob-ls scenarios/radar-probability.toml
run prob-fp scenarios/radar-probability.toml --fit five-point
run prob-cons scenarios/radar-probability.toml --fit conservative
run prob-refined scenarios/radar-probability.toml --refine 0.5
run prob-cons-refined scenarios/radar-probability.toml --fit conservative --refine 0.5
L=scenarios/paper-low-altitude.toml
run low-ls $L --mu-risk 25
run low-fp $L --mu-risk 25 --fit five-point
run low-cons $L --mu-risk 25 --fit conservative
run low-refined $L --mu-risk 25 --refine 0.25
fi
python3 - "$OUT" <<'PY'
import json, sys, os
out = sys.argv[1]
print("| scenario | fit | error on path | exposure linear / true | P_detect | arrival | binaries | solve |")
print("|---|---|---|---|---|---|---|---|")
for name, scen, fit in [
    ("fig6-ls", "paper-fig6 (h = 10 km, μ2 = 2.7e4)", "least-squares"),
    ("fig6-fp", "", "five-point (at v_max)"),
    ("fig6-cons", "", "conservative"),
    ("fig6-refined", "", "least-squares, `--refine 0.02`"),
    ("low-ls", "paper-low-altitude (h = 2 km, μ2 = 25)", "least-squares"),
    ("low-fp", "", "five-point (at v_max)"),
    ("low-cons", "", "conservative"),
    ("low-refined", "", "least-squares, `--refine 0.25`"),
    ("prob-ls", "radar-probability (h = 1 km, P_detect ≤ 5 %)", "least-squares"),
    ("prob-fp", "", "five-point (at v_max)"),
    ("prob-cons", "", "conservative"),
    ("prob-refined", "", "least-squares, `--refine 0.5`"),
    ("prob-cons-refined", "", "conservative, `--refine 0.5`"),
]:
    path = os.path.join(out, name + ".json")
    if not os.path.exists(path):
        print(f"| {scen} | {fit} | (no report) | | | | | |"); continue
    r = json.load(open(path))
    def f(v, fmt): return "—" if v is None else fmt.format(v)
    err = f(r["max_rel_linearization_error"], "{:.1%}")
    lin, tru = r["exposure_linear"], r["exposure_true"]
    p = f(r["detection_probability"], "{:.2%}")
    print(f"| {scen} | {fit} | {err} | {f(lin,'{:.4e}')} / {f(tru,'{:.4e}')} | {p} | {f(r['arrival_time_s'],'{:.0f} s')} | {r['model']['binaries']} | {r['solve_time_s']:.2f} s ({r['status']}) |")
PY
