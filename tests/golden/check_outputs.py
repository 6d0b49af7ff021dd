#!/usr/bin/env python3
"""The study outputs stay bit-identical across refactorings.

Runs `thermoreg paper`, `reproduce` and `coupling` into a temporary directory and compares
every CSV (by SHA-256 of its bytes) and every value of `summary.json` / `coupling.json`
(exactly, as parsed floats) with `outputs.json` beside this script. Wall times and real-time
factors are measurements of this machine, not results, and are left out. Figures and the
Markdown tables are renderings of the same numbers (the tables hold wall times) and are not
compared.

    python3 tests/golden/check_outputs.py [--bin target/release/thermoreg] [--update]

Exits 1 and names every differing file or JSON path when an output changed. `--update`
rewrites `outputs.json` (do that only for a change that is meant to change results, and say
so in the commit).
"""
import argparse
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "outputs.json"
# Measurements of the machine, not of the model.
UNSTABLE = re.compile(r"(wall|real_time_factor)")
RUNS = {
    "paper": ["paper", "--out"],
    "reproduce": ["reproduce", "--out"],
    "coupling": ["coupling", "--out"],
}


def flatten(value, path=""):
    if isinstance(value, dict):
        for key, sub in value.items():
            yield from flatten(sub, f"{path}/{key}")
    elif isinstance(value, list):
        for i, sub in enumerate(value):
            yield from flatten(sub, f"{path}[{i}]")
    elif not UNSTABLE.search(path):
        yield path, value


def collect(binary, workdir):
    out = {}
    for name, args in RUNS.items():
        target = workdir / name
        run = subprocess.run([binary, *args, str(target)], capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"{binary} {' '.join(args)} failed ({run.returncode}):\n{run.stderr}")
        for f in sorted(target.iterdir()):
            key = f"{name}/{f.name}"
            if f.suffix == ".csv":
                out[key] = hashlib.sha256(f.read_bytes()).hexdigest()
            elif f.suffix == ".json":
                out[key] = dict(flatten(json.loads(f.read_text())))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.environ.get("THERMOREG_BIN", "target/release/thermoreg"))
    ap.add_argument("--update", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        got = collect(a.bin, Path(tmp))
    if a.update:
        GOLDEN.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
        return 0
    want = json.loads(GOLDEN.read_text())
    problems = []
    for key in sorted(set(want) | set(got)):
        if key not in got:
            problems.append(f"{key}: no longer written")
        elif key not in want:
            problems.append(f"{key}: new output, not in {GOLDEN.name}")
        elif isinstance(want[key], dict):
            w, g = want[key], got[key]
            for path in sorted(set(w) | set(g)):
                if w.get(path, "<absent>") != g.get(path, "<absent>"):
                    problems.append(f"{key}{path}: {w.get(path, '<absent>')!r} -> {g.get(path, '<absent>')!r}")
        elif want[key] != got[key]:
            problems.append(f"{key}: bytes differ (sha256 {want[key][:12]} -> {got[key][:12]})")
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        print(f"{len(problems)} output(s) changed against {GOLDEN}", file=sys.stderr)
        return 1
    print(f"all {len(got)} outputs of paper, reproduce and coupling unchanged")
    return 0


if __name__ == "__main__":
    sys.exit(main())
