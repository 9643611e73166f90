"""The workspace's one list of FMUs (``[[workspace.metadata.fmu]]`` in Cargo.toml) is
what everything else follows: every entry has its description and its FMU crate, the
build wrote exactly those FMUs, and the Python package knows no others."""

from __future__ import annotations

import re
import tomllib

import pytest

from quadsim.fmus import NAMES, ROOT, fmu_dir, fmu_path, workspace_fmus


def _entries() -> list[dict]:
    with open(ROOT / "Cargo.toml", "rb") as f:
        return tomllib.load(f)["workspace"]["metadata"]["fmu"]


@pytest.mark.parametrize("entry", _entries(), ids=lambda e: e["model_identifier"])
def test_every_listed_fmu_has_a_description_and_a_crate_that_exports_it(entry):
    ident = entry["model_identifier"]
    assert (ROOT / "modelDescription" / f"{ident}.xml").is_file()
    crates = [p.parent for p in (ROOT / "fmus").glob("*/Cargo.toml")
              if re.search(rf'^name = "{entry["crate"]}"$', p.read_text(), re.M)]
    assert len(crates) == 1, f"{entry['crate']}: {crates}"
    manifest = (crates[0] / "Cargo.toml").read_text()
    assert 'crate-type = ["cdylib"]' in manifest
    lib = (crates[0] / "src" / "lib.rs").read_text()
    exports = re.findall(r"export_fmu!\(([\w:]+)\)", lib)
    assert len(exports) == 1 and exports[0].endswith(f"::{ident}"), exports


def test_the_build_wrote_exactly_the_listed_fmus():
    built = sorted(p.stem for p in fmu_dir().glob("*.fmu"))
    assert built == sorted(NAMES)
    assert NAMES == tuple(e["model_identifier"] for e in _entries())


def test_every_fmus_crate_is_listed():
    listed = {e["crate"] for e in _entries()}
    for p in (ROOT / "fmus").glob("*/Cargo.toml"):
        name = re.search(r'^name = "([^"]+)"$', p.read_text(), re.M).group(1)
        assert name in listed, f"{p}: crate {name} is not in Cargo.toml's FMU list"


def test_an_unknown_fmu_name_is_refused_naming_the_known_ones():
    with pytest.raises(ValueError, match="no FMU named 'QuadPlnat'.*QuadPlant"):
        fmu_path("QuadPlnat")


def test_a_manifest_without_the_list_is_a_clear_error(tmp_path):
    m = tmp_path / "Cargo.toml"
    m.write_text("[workspace]\nmembers = []\n")
    with pytest.raises(RuntimeError, match=r"cannot read the FMU list \[\[workspace.metadata.fmu\]\]"):
        workspace_fmus(m)
