"""The FMU Compliance Checker (modelica-tools/FMUComplianceChecker, in ../shared/peers/) on
every FMU of the project, as Co-Simulation and as Model Exchange: it simulates each for 2 s
and must report no warning and no error, neither of its own nor from the FMU.

It is a weaker check than `fmpy validate` (it accepted Integer outputs declared continuous,
which fmpy refuses; ../shared/peers/README.md), so test_fmu_description.py runs both. The
test skips with a message where ../shared is absent.
"""

import pathlib
import re
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
_CANDIDATES = (REPO.parent / "shared" / "peers", pathlib.Path("/work/shared/peers"))
PEERS = next((p for p in _CANDIDATES if p.is_dir()), _CANDIDATES[0])
FMU_CHECK = PEERS / "fmu-compliance-checker" / "fmuCheck.linux64"
FMU_NAMES = ["SpikingRegulator", "ThermalPlant", "PeltierPlant", "AmbientProfile"]


@pytest.fixture(scope="module")
def checker():
    if not FMU_CHECK.is_file():
        pytest.skip(f"the FMU Compliance Checker is not at {FMU_CHECK} (../shared/peers absent)")
    FMU_CHECK.chmod(FMU_CHECK.stat().st_mode | 0o111)
    return FMU_CHECK


@pytest.mark.parametrize("kind", ["cs", "me"])
@pytest.mark.parametrize("name", FMU_NAMES)
def test_compliance_checker_reports_nothing(checker, fmu_dir, tmp_path, name, kind):
    fmu = pathlib.Path(fmu_dir) / f"{name}.fmu"
    run = subprocess.run(
        [str(checker), "-k", kind, "-h", "1e-3", "-s", "2", "-o", str(tmp_path / "out.csv"),
         str(fmu)],
        capture_output=True, text=True, cwd=tmp_path, timeout=300)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "Simulation finished successfully at time 2" in log, log
    # The summary's three counts: what the FMU logged, and the checker's own findings.
    fmu_reported = re.search(r"FMU reported:\s*(\d+) warning\(s\) and error\(s\)", log)
    warnings = re.search(r"Checker reported:\s*(\d+) Warning\(s\)", log)
    errors = re.search(r"(\d+) Error\(s\)", log)
    assert fmu_reported and warnings and errors, log
    assert (int(fmu_reported[1]), int(warnings[1]), int(errors[1])) == (0, 0, 0), log
    # The output file holds the 2 s run.
    rows = (tmp_path / "out.csv").read_text().splitlines()
    assert len(rows) > 100, rows[:3]
