#!/usr/bin/env bash
# How the master's cost grows with the number of FMUs: chains of N = 1, 3, 10, 30 ThermalPlant
# FMUs at a 1 ms Jacobi step, instructions per FMU-step counted by callgrind (the difference
# of a 30 s and a 10 s run over the 20,000 steps between them, divided by N, so loading,
# unzipping and instantiation cancel out).
#
# The chain: plant k's T drives plant k+1's T_amb (N - 1 connections; plant 1's T_amb and every
# V_out keep their start values). Output every 1 s, so the CSV rows (N columns each) cost
# next to nothing and what grows with N is the FMI calls and the master's routing.
#
#   benches/scaling.sh [N ...]        (default: 1 3 10 30)
#
# Prints per N: instructions per step, per FMU-step, and the split per FMU-step into the
# ThermalPlant library (the FMU's model and its fmi2-export glue), the master's own code
# (cosim and fmi2-import in the thermoreg binary) and the rest (libc, libm, the loader's TLS
# lookups). Needs valgrind; builds what it measures (release FMUs, the thermoreg binary).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(1 3 10 30)
export THERMOREG_FMU_DIR=${THERMOREG_FMU_DIR:-$PWD/target/fmu}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo run --release -q -p fmu-build -- --platform linux64 >/dev/null
cargo build --release -q --bin thermoreg

# The system file of a chain of $1 plants.
chain() {
    local n=$1
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo '<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="chain'"$n"'">'
    echo "  <ssd:System name=\"chain$n\">"
    echo '    <ssd:Elements>'
    for k in $(seq 1 "$n"); do
        echo "      <ssd:Component name=\"plant$k\" type=\"application/x-fmu-sharedlibrary\" source=\"ThermalPlant.fmu\"/>"
    done
    echo '    </ssd:Elements>'
    echo '    <ssd:Connections>'
    for k in $(seq 1 $((n - 1))); do
        echo "      <ssd:Connection startElement=\"plant$k\" startConnector=\"T\" endElement=\"plant$((k + 1))\" endConnector=\"T_amb\"/>"
    done
    echo '    </ssd:Connections>'
    echo '  </ssd:System>'
    echo '</ssd:SystemStructureDescription>'
}

count() {
    local out=$1
    shift
    valgrind --tool=callgrind --dump-instr=no --callgrind-out-file="$out" "$@" \
        >/dev/null 2>"$out.log"
    sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$out.log"
}

steps=20000
printf '%4s %12s %14s %10s %10s %10s\n' N per-step per-FMU-step plant master other
for n in "${sizes[@]}"; do
    chain "$n" >"$work/chain$n.ssd"
    for stop in 10 30; do
        count "$work/c$n.$stop" target/release/thermoreg cosim "$work/chain$n.ssd" \
            --fmu-dir "$THERMOREG_FMU_DIR" --step 0.001 --stop "$stop" --output-interval 1 \
            -q -o /dev/null >/dev/null
    done
    python3 benches/cg_split.py "$work/c$n.10" "$work/c$n.30" "$steps" --min 0 |
        python3 -c '
import sys
n = int(sys.argv[1])
total = plant = master = 0.0
for line in sys.stdin:
    parts = line.split()
    if len(parts) >= 2 and parts[1] == "TOTAL":
        total = float(parts[0])
        continue
    if not parts or not line.rstrip().endswith("]"):
        continue
    cost, obj = float(parts[0]), parts[-1].strip("[]")
    if obj == "ThermalPlant.so":
        plant += cost
    elif obj == "thermoreg":
        master += cost
print(f"{n:4d} {total:12.1f} {total / n:14.1f} {plant / n:10.1f} {master / n:10.1f} {(total - plant - master) / n:10.1f}")
' "$n"
done
