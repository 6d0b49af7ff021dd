#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: the Rust workspace tests, then the FMUs
# built by fmu-build, then the Python suite (fmpy, hypothesis, pythonfmu, Ecos) in a virtual
# environment that this script creates. Exits non-zero on any failure.
#
#   bash tests/run_all.sh
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy"
cargo clippy --workspace --all-targets --release -q -- -D warnings

echo "== cargo doc (every intra-doc link resolves)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps -q

echo "== cross toolchain for the win64 and valgrind tests (.ci/install_cross.sh)"
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    bash .ci/install_cross.sh
else
    echo "(not root or no apt-get: the win64 and valgrind tests skip unless mingw-w64, wine64 and valgrind are installed)"
fi

echo "== fmu-build (the FMUs are needed by the master's tests and the Python suite)"
cargo run --release -q -p fmu-build
target_dir=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
export THERMOREG_FMU_DIR="${THERMOREG_FMU_DIR:-$target_dir/fmu}"
export THERMOREG_BIN="${THERMOREG_BIN:-$target_dir/release/thermoreg}"

echo "== python test environment (.venv)"
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$python" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -r tests/python/requirements.txt

echo "== cargo test (release: the numerical tests simulate hundreds of seconds)"
# Includes cli/tests/layers.rs: the FMU crates link neither cosim, clap nor plotters.
# The master runs a pythonfmu plant too: it needs the Python that has pythonfmu.
export THERMOREG_PYTHON="${THERMOREG_PYTHON:-$(pwd)/.venv/bin/python}"
cargo test --workspace --release

echo "== the exact engine's and the master's unit tests with debug assertions (their invariants are debug_assert!s)"
cargo test -q -p thermoreg --lib exact::
cargo test -q -p cosim --lib  # the master's (t_n, the exchange's indices): 6 s of tests

echo "== the thermoreg binary (target/release/thermoreg, package thermoreg-cli)"
cargo build --release -q -p thermoreg-cli

echo "== study outputs unchanged (tests/golden/outputs.json)"
.venv/bin/python tests/golden/check_outputs.py --bin "$THERMOREG_BIN"

echo "== fuzzing: the .ssd and modelDescription.xml parsers and the archive reader, 60 s each"
bash fuzz/run.sh "${FUZZ_SECONDS:-60}"

echo "== pytest"
.venv/bin/python -m pytest tests/python -q -p no:cacheprovider

echo "== the Python package (python/): pip install ./python in its own venv, then its pytest suite"
bash python/run_tests.sh
