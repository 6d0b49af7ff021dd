#!/usr/bin/env bash
# Instructions per call inside each FMU library for the three calls of the co-simulation hot
# path (fmi2SetReal, fmi2GetReal, fmi2DoStep), from callgrind profiles of the master's ramp
# (systems/thermoregulator-k-paper.ssd, Jacobi, 1 ms, output every 0.05 s, CSV to /dev/null).
# Each figure is the difference of a 30 s and a 10 s run divided by the calls between them,
# so loading, unzipping and instantiation cancel out.
#
#   benches/glue.sh                  (GLUE_KEEP=DIR keeps the two profiles there)
#
# Per FMU and function it prints the calls per step, the values per call, the instructions per
# call inside the library (the entry point and everything it calls, `__tls_get_addr` of the
# loader included) and, for fmi2DoStep, the glue alone: that minus the model's own step
# (`<Model as fmi2_export::Model>::do_step` and what it calls). The split is computed by
# benches/cg_glue.py. Needs valgrind; builds what it measures (release FMUs, the thermoreg
# binary).
set -euo pipefail
cd "$(dirname "$0")/.."
export THERMOREG_FMU_DIR=${THERMOREG_FMU_DIR:-$PWD/target/fmu}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo run --release -q -p fmu-build -- --platform linux64 >/dev/null
cargo build --release -q --bin thermoreg

for stop in 10 30; do
    valgrind --tool=callgrind --dump-instr=no --callgrind-out-file="$work/master.$stop" \
        target/release/thermoreg cosim systems/thermoregulator-k-paper.ssd --step 0.001 \
        --stop "$stop" --output-interval 0.05 -q -o /dev/null >/dev/null 2>"$work/log.$stop"
done
python3 benches/cg_glue.py "$work/master.10" "$work/master.30" 20000
if [ -n "${GLUE_KEEP:-}" ]; then
    mkdir -p "$GLUE_KEEP" && cp "$work"/master.* "$GLUE_KEEP"/
fi
