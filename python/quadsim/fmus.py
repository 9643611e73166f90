"""Where the FMUs are and what variables they have."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NAMES = ("QuadPlant", "QuadController", "RintBattery")


def fmu_dir() -> Path:
    """The directory fmu_build writes to (``$QUADFMU_FMU_DIR`` or target/fmu)."""
    return Path(os.environ.get("QUADFMU_FMU_DIR", ROOT / "target" / "fmu"))


def fmu_path(name: str) -> Path:
    """Path of ``<name>.fmu``; a clear error if it has not been built."""
    p = fmu_dir() / f"{name}.fmu"
    if not p.is_file():
        raise FileNotFoundError(
            f"{p} does not exist: build the FMUs first (scripts/build-fmus.sh)"
        )
    return p
