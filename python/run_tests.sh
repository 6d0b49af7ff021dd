#!/usr/bin/env bash
# The Python package's tests: creates (or reuses) a venv, installs the pinned test
# requirements and the package from this checkout (`pip install ./python`, which builds the
# FMUs and the extension), builds the `thermoreg` command line tool the tests compare
# against, and runs pytest. Extra arguments go to pytest.
#
#   bash python/run_tests.sh [-k PATTERN ...]
#   THERMOREG_VENV=/path/to/venv bash python/run_tests.sh   # another venv
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
venv="${THERMOREG_VENV:-$here/.venv}"

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet -r "$here/requirements-test.txt"
"$venv/bin/python" -m pip install --quiet "$here"
(cd "$repo" && cargo build --release --bin thermoreg)
export THERMOREG_CLI="${THERMOREG_CLI:-${CARGO_TARGET_DIR:-$repo/target}/release/thermoreg}"
# From the tests folder, so that `import thermoreg` is the installed package, not the
# sources in python/thermoreg (which have no compiled extension).
cd "$here/tests"
exec "$venv/bin/python" -m pytest -q "$@"
