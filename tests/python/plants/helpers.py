"""Helpers of tests/python/test_plant_swap.py: where the master and the FMUs are, building the
pythonfmu plant, rewriting a system file to point at other FMUs, running `thermoreg cosim` and
reading its CSV, and the regulation statistics the tests compare.

The master is `$THERMOREG_BIN` (tests/run_all.sh sets it) or `release/thermoreg` under the
target directory that `cargo metadata` reports; the FMUs are in `$THERMOREG_FMU_DIR` or
`fmu/` under that target directory. Missing files fail the tests with a message saying how to
build them: a suite that silently skips the plants would prove nothing.
"""

import csv
import json
import os
import pathlib
import re
import subprocess
import sys
import sysconfig

import numpy as np
import pytest
from lxml import etree

REPO = pathlib.Path(__file__).resolve().parents[3]
PLANTS = pathlib.Path(__file__).resolve().parent
SYSTEMS = REPO / "systems"

SSD_NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}

#: T_set of the regulator: the crossing of V_G1 and V_G2 with the project's thermistor
#: (DESIGN.md 3.1: 39.83 degC; the paper quotes 39.84).
T_SET = 39.83


def _target_dir():
    try:
        out = subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        pytest.fail(f"`cargo metadata` failed ({e}); set THERMOREG_BIN and THERMOREG_FMU_DIR")
    return pathlib.Path(json.loads(out)["target_directory"])


def thermoreg_bin():
    """Path of the `thermoreg` binary (the Rust co-simulation master)."""
    env = os.environ.get("THERMOREG_BIN")
    path = pathlib.Path(env) if env else _target_dir() / "release" / "thermoreg"
    if not path.is_file():
        pytest.fail(
            f"thermoreg binary not found at {path}: build it with `cargo build --release` "
            "or set THERMOREG_BIN",
            pytrace=False,
        )
    return path


def fmu_dir(names):
    """Folder of this project's .fmu files; fails naming any of `names` that is missing."""
    env = os.environ.get("THERMOREG_FMU_DIR")
    d = pathlib.Path(env) if env else _target_dir() / "fmu"
    missing = [n for n in names if not (d / f"{n}.fmu").is_file()]
    if missing:
        pytest.fail(
            f"FMUs {missing} not found in {d}: build them with `cargo run --release -p "
            "fmu-build` (or set THERMOREG_FMU_DIR)",
            pytrace=False,
        )
    return d


def libpython():
    """The shared libpython of the running interpreter.

    A pythonfmu FMU's binary embeds Python but does not link libpython: it expects its host to
    have loaded it (fmpy, running inside Python, has). The Rust master loads it with
    `--preload`, as its help says. The venv's interpreter reports its base installation's
    LIBDIR.
    """
    libdir = sysconfig.get_config_var("LIBDIR")
    name = sysconfig.get_config_var("LDLIBRARY")
    if not libdir or not name:
        pytest.fail("sysconfig reports no LIBDIR/LDLIBRARY: cannot locate libpython")
    path = pathlib.Path(libdir) / name
    if not path.is_file() or not name.endswith(".so"):
        pytest.fail(
            f"{path} is not a shared libpython; pythonfmu FMUs need a Python built with "
            "--enable-shared",
            pytrace=False,
        )
    return path


def build_python_plant(dest, handle_state=False):
    """Builds tests/python/plants/PythonThermalPlant.py into `dest` with `pythonfmu build`
    (the command line tool of the running interpreter's environment); returns the .fmu path.
    `handle_state` adds pythonfmu's --handle-state and --serialize-state flags."""
    dest = pathlib.Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable,
        "-m",
        "pythonfmu",
        "build",
        "-f",
        str(PLANTS / "PythonThermalPlant.py"),
        "-d",
        str(dest),
    ]
    if handle_state:
        cmd += ["--handle-state", "--serialize-state"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    fmu = dest / "PythonThermalPlant.fmu"
    if done.returncode != 0 or not fmu.is_file():
        pytest.fail(f"pythonfmu build failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
    return fmu


def component(tree, name):
    """The `ssd:Component` named `name` of a parsed system file."""
    found = tree.xpath(f"//ssd:Component[@name='{name}']", namespaces=SSD_NS)
    assert len(found) == 1, f"component {name}: {len(found)} found"
    return found[0]


def write_system(src, dest, sources):
    """Copies system file `src` to `dest` with the `source` of each component named in
    `sources` (name -> path) replaced by that absolute path; nothing else changes."""
    tree = etree.parse(str(src))
    for name, path in sources.items():
        component(tree, name).set("source", str(pathlib.Path(path).resolve()))
    tree.write(str(dest), xml_declaration=True, encoding="UTF-8")
    return pathlib.Path(dest)


def run_cosim(system, out_csv, *args, check=True, quiet=True):
    """Runs `thermoreg cosim SYSTEM [-q] -o OUT_CSV ARGS...`; returns the CompletedProcess.
    Without `quiet` the master's summary line is on stderr (see `summary_counts`)."""
    cmd = [str(thermoreg_bin()), "cosim", str(system), "-o", str(out_csv), *map(str, args)]
    if quiet:
        cmd.append("-q")
    done = subprocess.run(cmd, capture_output=True, text=True)
    if check and done.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr}")
    return done


def summary_counts(stderr):
    """(steps, rejected) from the master's summary line
    `NAME: N steps (ALGORITHM, order ...), M rejected, ...`."""
    m = re.search(r": (\d+) steps \(.*?\), (\d+) rejected", stderr)
    assert m, f"no summary line in:\n{stderr}"
    return int(m.group(1)), int(m.group(2))


def read_csv(path):
    """(header, rows as a float array) of a CSV the master wrote."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def column(header, data, name):
    return data[:, header.index(name)]


def regulation_error(header, data, lo=20.0, hi=60.0):
    """Mean and max of |T - T_set| over the rows with lo <= T_amb <= hi (degC)."""
    t_amb = column(header, data, "ambient.T_amb")
    e = np.abs(column(header, data, "plant.T") - T_SET)[(t_amb >= lo) & (t_amb <= hi)]
    assert e.size > 0, f"no rows with {lo} <= T_amb <= {hi}"
    return float(e.mean()), float(e.max())

