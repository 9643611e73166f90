"""Where the FMUs are and what variables they have."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def workspace_fmus(manifest: Path = ROOT / "Cargo.toml") -> tuple[str, ...]:
    """The modelIdentifiers of the workspace's FMUs, in order: the one list,
    ``[[workspace.metadata.fmu]]`` of the top-level Cargo.toml (fmu_build reads it too)."""
    try:
        with open(manifest, "rb") as f:
            entries = tomllib.load(f)["workspace"]["metadata"]["fmu"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as e:
        raise RuntimeError(
            f"{manifest}: cannot read the FMU list [[workspace.metadata.fmu]]: {e!r}"
        ) from e
    return tuple(e["model_identifier"] for e in entries)


NAMES = workspace_fmus()


def fmu_dir() -> Path:
    """The directory fmu_build writes to (``$QUADFMU_FMU_DIR`` or target/fmu)."""
    return Path(os.environ.get("QUADFMU_FMU_DIR", ROOT / "target" / "fmu"))


def fmu_path(name: str) -> Path:
    """Path of ``<name>.fmu``; a clear error if it is not one of the workspace's FMUs or
    has not been built."""
    if name not in NAMES:
        raise ValueError(f"no FMU named {name!r}: the workspace's FMUs are {', '.join(NAMES)}")
    p = fmu_dir() / f"{name}.fmu"
    if not p.is_file():
        raise FileNotFoundError(
            f"{p} does not exist: build the FMUs first (scripts/build-fmus.sh)"
        )
    return p
