"""PEP 517 backend: maturin's, after one step of its own.

The wheel ships the four FMUs and the system files, but they are not Python
sources: they are built by the repository's `fmu-build` (`cargo run --release -p fmu-build`
writes `<target>/fmu/*.fmu`). Before maturin packs, this backend runs that build and copies
`target/fmu/*.fmu` and `systems/*.ssd` into `thermoreg/_data/`, which maturin's `include`
puts into the wheel. Set THERMOREG_SKIP_FMU_BUILD=1 to use FMUs already in `_data/` (e.g.
built on another machine).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import maturin

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DATA = HERE / "thermoreg" / "_data"
FMUS = ["SpikingRegulator", "ThermalPlant", "PeltierPlant", "AmbientProfile"]


def _target_dir() -> Path:
    # fmu-build writes to the root workspace's target directory, which CARGO_TARGET_DIR moves.
    target = os.environ.get("CARGO_TARGET_DIR")
    return Path(target) if target else REPO / "target"


def _stage_data() -> None:
    if os.environ.get("THERMOREG_SKIP_FMU_BUILD") == "1":
        missing = [f for f in FMUS if not (DATA / "fmu" / f"{f}.fmu").exists()]
        if missing:
            raise RuntimeError(f"THERMOREG_SKIP_FMU_BUILD=1 but {DATA}/fmu lacks {missing}")
        return
    if not (REPO / "fmu-build").is_dir():
        raise RuntimeError(
            f"{REPO}/fmu-build not found: build the package from a checkout of the repository"
            " (pip install ./python), or stage thermoreg/_data and set THERMOREG_SKIP_FMU_BUILD=1"
        )
    cmd = ["cargo", "run", "--release", "-p", "fmu-build"]
    print("thermoreg build: " + " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, cwd=REPO, check=True, stdout=sys.stderr)
    (DATA / "fmu").mkdir(parents=True, exist_ok=True)
    (DATA / "systems").mkdir(parents=True, exist_ok=True)
    for name in FMUS:
        shutil.copy2(_target_dir() / "fmu" / f"{name}.fmu", DATA / "fmu" / f"{name}.fmu")
    for ssd in sorted((REPO / "systems").glob("*.ssd")):
        shutil.copy2(ssd, DATA / "systems" / ssd.name)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _stage_data()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _stage_data()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)


def build_sdist(sdist_directory, config_settings=None):
    return maturin.build_sdist(sdist_directory, config_settings)


get_requires_for_build_wheel = maturin.get_requires_for_build_wheel
get_requires_for_build_editable = getattr(
    maturin, "get_requires_for_build_editable", maturin.get_requires_for_build_wheel
)
get_requires_for_build_sdist = maturin.get_requires_for_build_sdist
prepare_metadata_for_build_wheel = maturin.prepare_metadata_for_build_wheel
if hasattr(maturin, "prepare_metadata_for_build_editable"):
    prepare_metadata_for_build_editable = maturin.prepare_metadata_for_build_editable
