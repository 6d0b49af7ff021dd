"""What the examples share: where the master (`thermoreg`) and the FMUs are, running the
master, reading its CSV, and the regulator's set point.

The binary is `$THERMOREG_BIN`, else `target/release/thermoreg` of this checkout; the FMUs are
in `$THERMOREG_FMU_DIR`, else `target/fmu`. Build both first (README):

    cargo run --release -p fmu-build && cargo build --release
"""

import csv
import os
import pathlib
import subprocess
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
SYSTEMS = REPO / "systems"

#: T_set of the regulator: the zero of its averaged output u~(T) (docs/results.md: 39.838 degC).
T_SET = 39.84


def _found(path, what):
    if not path.exists():
        sys.exit(f"{path} not found: build {what} first (cargo run --release -p fmu-build && "
                 "cargo build --release), or set THERMOREG_BIN / THERMOREG_FMU_DIR")
    return path


def thermoreg():
    env = os.environ.get("THERMOREG_BIN")
    return _found(pathlib.Path(env) if env else REPO / "target/release/thermoreg", "thermoreg")


def fmu_dir():
    env = os.environ.get("THERMOREG_FMU_DIR")
    return _found(pathlib.Path(env) if env else REPO / "target/fmu", "the FMUs")


def cosim(system, out_csv, *args):
    """`thermoreg cosim SYSTEM ... -o OUT_CSV`; returns the CSV as {column: array}."""
    cmd = [thermoreg(), "cosim", system, "--fmu-dir", fmu_dir(), "-o", out_csv, *args]
    subprocess.run([str(c) for c in cmd], check=True)
    return read_csv(out_csv)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, k] for k, name in enumerate(rows[0])}


def moving_mean(x, n):
    """Mean over the last `n` samples (fewer at the start)."""
    c = np.cumsum(np.insert(np.asarray(x, dtype=float), 0, 0.0))
    k = np.arange(1, len(x) + 1)
    lo = np.maximum(k - n, 0)
    return (c[k] - c[lo]) / (k - lo)
