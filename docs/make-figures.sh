#!/usr/bin/env bash
# Regenerates every figure in docs/ and prints the tables quoted in the README.
set -euo pipefail
cd "$(dirname "$0")/.."
run() { echo "\$ uavmilp $*"; cargo run --release --quiet -- "$@"; echo; }
run solve --plot docs/paper-mu27000.png
run sweep --mu-risk 0,2.7e4,2.8e4 --plot docs/fig6.png
run risk-map --out docs/risk-map --format png
run sweep scenarios/paper-low-altitude.toml --mu-risk 0,25,50 --time-limit 120 --plot docs/low-altitude-sweep.png
run front tests/data/low-altitude-small.toml --points 3 --plot docs/front.png --plot-trajectories docs/front-trajectories.png
run solve scenarios/polygon-zones.toml --plot docs/polygon-zones.png
run solve benches/scenarios/receding-polygons.toml --plot docs/receding-polygons.png
run solve benches/scenarios/region-u.toml --plot docs/region-u.png
run sweep scenarios/paper-five-point.toml --mu-risk 0,2.7e4,2.8e4 --time-limit 100 --plot docs/paper-five-point.png
# Long missions (README "Long missions"): receding horizon from the scenarios' [receding] tables.
run solve scenarios/long-corridor.toml --plot docs/long-corridor.png
run solve scenarios/long-diagonal.toml --plot docs/long-diagonal.png
# Without the cost-to-go these missions do not arrive: exit code 1, as docs/long-missions.md says.
run solve scenarios/long-corridor.toml --no-cost-to-go || echo "(exit $?: did not arrive)"
run solve scenarios/long-diagonal.toml --no-cost-to-go || echo "(exit $?: did not arrive)"
python3 benches/receding/compare.py
