#!/usr/bin/env bash
# The Python package's CI: builds it from this checkout into a fresh virtual environment
# (`pip install ./python[test]`, maturin through pip) and runs its tests.
#
#   CARGO_TARGET_DIR=/path/to/target python/ci.sh
#
# CARGO_TARGET_DIR is honoured (cargo reads it), so a cached HiGHS is not rebuilt.
# UAVMILP_VENV chooses the environment's directory (default: a fresh temporary one).
# Extra arguments go to pytest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
python="${PYTHON:-python3}"
venv="${UAVMILP_VENV:-$(mktemp -d)/venv}"

start=$(date +%s)
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "$here[test]"
built=$(date +%s)
echo "python/ci.sh: built and installed in $((built - start)) s ($venv)"

# From the tests directory, so that `import uavmilp` finds the installed package and not
# the sources next to it (which have no compiled extension in a fresh clone).
cd "$here/tests"
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
echo "python/ci.sh: tests passed in $(($(date +%s) - built)) s"
