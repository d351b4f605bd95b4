#!/usr/bin/env bash
# Compare two builds of uavmilp on the benchmark scenarios, interleaved (A B, then B A on the
# next scenario, so that noise hits both alike), one solver thread, recording the CPU seconds
# of each run besides its wall time: on a shared, loaded machine the CPU time is the steadier
# of the two. Writes one line per run: scenario build status objective build_s solve_s nodes
# cpu_s wall_s.
#
#   benches/compare-builds.sh OLD_BINARY NEW_BINARY OUT.txt [TIME_LIMIT_S] [SCENARIO.toml...]
set -euo pipefail
old=$1 new=$2 out=$3 limit=${4:-60}
shift $(($# < 4 ? $# : 4))
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=(benches/scenarios/*.toml)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
i=0
for f in "${scenarios[@]}"; do
  name=$(basename "$f" .toml)
  order=(old new)
  [ $((i % 2)) -eq 1 ] && order=(new old)
  for which in "${order[@]}"; do
    bin=$old
    [ "$which" = new ] && bin=$new
    start=$(date +%s.%N)
    /usr/bin/time -o "$work/cpu" -f "%U" "$bin" solve "$f" --time-limit "$limit" \
      --json "$work/run.json" >/dev/null 2>&1 || true
    end=$(date +%s.%N)
    python3 - "$work/run.json" "$name" "$which" "$(tail -1 "$work/cpu")" "$start" "$end" >>"$out" <<'PY'
import json, sys
path, name, which, cpu, start, end = sys.argv[1:]
d = json.load(open(path))
print(name, which, d["status"], round(d["objective"] or 0.0, 6), round(d["build_time_s"], 3),
      round(d["solve_time_s"], 3), d["nodes"], cpu, round(float(end) - float(start), 2))
PY
  done
  i=$((i + 1))
done
