#!/usr/bin/env bash
# fuzz/run.sh [SECONDS]: fuzzes every target (the .ssd parser, the modelDescription.xml
# parser, the archive reader) for SECONDS each (default 60), with a fixed seed, so a run is
# reproducible. Exits non-zero on a panic, an abort (a stack overflow, a signal) or an input
# that takes longer than the stall bound; the input is saved under target/fuzz/ and the
# message says how to replay it. FUZZ_SEED overrides the seed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
cargo build --release -p thermoreg-fuzz
exe="${CARGO_TARGET_DIR:-target}/release/fuzz"
exec "$exe" --seconds "$seconds" --seed "${FUZZ_SEED:-8}" ssd model-description archive
