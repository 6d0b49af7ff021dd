#!/usr/bin/env bash
# Wall time of the 800 s ramp: the master with its three FMUs against the single-file
# reference loop (benches/reference_loop.rs), measured in the same run, interleaved, so that
# load from other processes hits both alike. The same work on both sides: K = 0.9
# (systems/thermoregulator-k-paper.ssd), 1 ms Jacobi steps, output every 0.05 s (the master's
# CSV to /dev/null; the reference loop keeps T and V_out in a buffer).
#
#   benches/wall_ratio.sh [ROUNDS]     (default 5; best of ROUNDS for each side)
#
# The master's time is its own report of the stepping loop (loading, unzipping and
# initializing excluded); the reference loop's is its best of 3 runs per round. Wall time on a
# shared machine varies from minute to minute: benches/instructions.sh is the stable measure.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
export THERMOREG_FMU_DIR=${THERMOREG_FMU_DIR:-$PWD/target/fmu}

cargo run --release -q -p fmu-build -- --platform linux64 >/dev/null
cargo build --release -q --bin thermoreg
reference=$(cargo bench --bench reference_loop --no-run --message-format=json 2>/dev/null |
    python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("target", {}).get("name") == "reference_loop" and m.get("executable"):
        print(m["executable"])')

ref_best=inf
master_best=inf
for _ in $(seq 1 "$rounds"); do
    r=$("$reference" --k 0.9 --runs 3 --stop 800 | sed -n 's/.*best \([0-9.]*\) ms.*/\1/p')
    m=$(target/release/thermoreg cosim systems/thermoregulator-k-paper.ssd --step 0.001 \
        --stop 800 --output-interval 0.05 -o /dev/null 2>&1 |
        sed -n 's/.* \([0-9.]*\) times faster than real time.*/\1/p')
    # Simulated time over the real-time factor: more digits than the printed seconds.
    m=$(python3 -c "print(800 / $m)")
    ref_best=$(python3 -c "print(min(float('$ref_best'), $r))")
    master_best=$(python3 -c "print(min(float('$master_best'), $m * 1e3))")
    echo "round: reference $r ms, master $(python3 -c "print(round($m * 1e3, 1))") ms"
done
python3 -c "
r, m = $ref_best, $master_best
print(f'best: reference loop {r:.1f} ms, master + 3 FMUs {m:.1f} ms, ratio {m / r:.2f}')
print(f'load average: ' + open('/proc/loadavg').read().split()[0])
"
