"""Shared fixtures of the Python package's tests (python/run_tests.sh runs them)."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `thermoreg` command line tool: $THERMOREG_CLI, else target/release/thermoreg
    (run_tests.sh builds it with `cargo build --release --bin thermoreg`). Missing is a
    failure, not a skip: the comparison with the shell is one of the package's promises."""
    path = Path(os.environ.get("THERMOREG_CLI", REPO / "target" / "release" / "thermoreg"))
    assert path.exists(), f"{path} not found: cargo build --release --bin thermoreg"
    return path


def run_cli(cli, *args, cwd=REPO):
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, cwd=cwd)
