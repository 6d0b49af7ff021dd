#!/usr/bin/env bash
# Instructions per communication step, counted by callgrind, which is stable where
# wall-clock time on a shared machine is not. Each figure is the difference of a 150 s and a
# 50 s run divided by the 100,000 steps between them, so loading, unzipping, instantiation
# and the reference loop's set-up cancel out.
#
#   (a) the single-file reference loop (benches/reference_loop.rs: the exact engine's model B,
#       the exact plant, the ramp, no FMI), K = 0.9 as in systems/thermoregulator-k-paper.ssd, so it
#       computes the same closed loop as (b);
#   (b) the master's Jacobi run of systems/thermoregulator-k-paper.ssd at 1 ms, output every 0.05 s,
#       CSV to /dev/null, with the FMUs of `cargo run --release -p fmu-build`.
#
#   benches/instructions.sh [--split]     (--split: also the split by function of each)
#
# INSTRUCTIONS_KEEP=DIR keeps the four callgrind profiles there.
#
# Needs valgrind. Builds what it measures (release FMUs, the thermoreg binary, the bench).
set -euo pipefail
cd "$(dirname "$0")/.."
split=${1:-}
export THERMOREG_FMU_DIR=${THERMOREG_FMU_DIR:-$PWD/target/fmu}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo run --release -q -p fmu-build >/dev/null
cargo build --release -q --bin thermoreg
reference=$(cargo bench --bench reference_loop --no-run --message-format=json 2>/dev/null |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("target", {}).get("name") == "reference_loop" and m.get("executable"):
        print(m["executable"])')

# Total instructions of one command under callgrind (the profile is kept for --split).
count() {
    local out=$1
    shift
    valgrind --tool=callgrind --dump-instr=no --callgrind-out-file="$out" "$@" \
        >/dev/null 2>"$out.log"
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out.log"
}

for stop in 50 150; do
    ref[$stop]=$(count "$work/ref.$stop" "$reference" --k 0.9 --runs 0 --stop "$stop")
    master[$stop]=$(count "$work/master.$stop" target/release/thermoreg cosim \
        systems/thermoregulator-k-paper.ssd --step 0.001 --stop "$stop" --output-interval 0.05 \
        -q -o /dev/null)
done

steps=100000
python3 - "${ref[50]}" "${ref[150]}" "${master[50]}" "${master[150]}" "$steps" <<'EOF'
import sys
r50, r150, m50, m150, steps = map(int, sys.argv[1:])
ref = (r150 - r50) / steps
master = (m150 - m50) / steps
print(f"reference loop (no FMI):        {ref:8.1f} instructions per step")
print(f"master + 3 FMUs (Jacobi, 1 ms): {master:8.1f} instructions per step")
print(f"ratio master / reference:       {master / ref:8.2f}")
EOF

# The regulator's fmi2DoStep alone: its inclusive cost in SpikingRegulator.so.
python3 benches/cg_split.py "$work/master.50" "$work/master.150" "$steps" --inclusive |
    awk '$2 == "fmi2DoStep" && $3 == "[SpikingRegulator.so]" {
        printf "regulator fmi2DoStep (inclusive): %8.1f instructions per step\n", $1 }'
if [ -n "${INSTRUCTIONS_KEEP:-}" ]; then
    mkdir -p "$INSTRUCTIONS_KEEP" && cp "$work"/ref.* "$work"/master.* "$INSTRUCTIONS_KEEP"/
fi

if [ "$split" = "--split" ]; then
    echo
    echo "--- reference loop, self instructions per step by function"
    python3 benches/cg_split.py "$work/ref.50" "$work/ref.150" "$steps" --min 5
    echo
    echo "--- master, self instructions per step by function"
    python3 benches/cg_split.py "$work/master.50" "$work/master.150" "$steps" --min 5
fi
