#!/usr/bin/env bash
# Runs the three shipped studies and their analyses (tables, PNGs, summary.json next to each
# spec, in results*/). Needs the Python package (pip install ./python). Each study resumes
# where an interrupted run of this script stopped. Extra arguments go to thermoreg-study
# (e.g. --workers 2, or --scheduler tcp://HOST:8786).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
study() { thermoreg-study "$1" --out "$2" "${@:3}"; }
study k-sweep/spec.toml k-sweep/results "$@"
python k-sweep/analyse.py
study tolerance/spec.toml tolerance/results "$@"
study tolerance/closed-loop.toml tolerance/results-closed-loop "$@"
python tolerance/analyse.py
study plant/thermal.toml plant/results-thermal "$@"
study plant/peltier.toml plant/results-peltier "$@"
python plant/analyse.py
