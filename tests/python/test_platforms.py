"""The binaries every FMU ships (docs/platforms.md): linux64 and win64, without debug info,
the linux64 one loading on glibc 2.17 and later, the win64 one needing only DLLs that
stock Windows has; the debug info split off into the FMU directory's debug/ folder."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import FMUS
from quadsim.fmus import fmu_dir, fmu_path

PLATFORMS = {"linux64": "so", "win64": "dll"}
#: Each FMU, the whole archive (binaries for both platforms, documentation, resources).
MAX_FMU = 1_000_000
#: The oldest glibc the linux64 binary must load on.
GLIBC_FLOOR = (2, 17)
#: The libraries of glibc itself.
GLIBC_LIBRARIES = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1",
                   "ld-linux-x86-64.so.2"}
#: DLLs of every Windows 10 and later install (lower case).
SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "ucrtbase.dll", "bcryptprimitives.dll",
    "bcrypt.dll", "advapi32.dll", "ws2_32.dll", "userenv.dll", "user32.dll", "shell32.dll",
    "ole32.dll", "oleaut32.dll", "secur32.dll", "api-ms-win-core-synch-l1-2-0.dll",
}


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is not installed: scripts/bootstrap.sh installs it")
    return path


def _run(*cmd: str) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, f"{' '.join(cmd)} failed: {r.stderr}"
    return r.stdout


def _objdump(ext: str) -> str:
    return _tool("objdump" if ext == "so" else "x86_64-w64-mingw32-objdump")


def _section_names(path: Path, ext: str) -> set[str]:
    out = _run(_objdump(ext), "-h", str(path))
    return {m.group(1) for m in re.finditer(r"^\s*\d+\s+(\S+)\s", out, re.M)}


@pytest.fixture(scope="module")
def binaries(tmp_path_factory) -> dict:
    """(FMU, platform) -> (extracted binary, its compressed size in the archive)."""
    out = {}
    for name in FMUS:
        d = tmp_path_factory.mktemp(name)
        with zipfile.ZipFile(fmu_path(name)) as z:
            for platform, ext in PLATFORMS.items():
                entry = f"binaries/{platform}/{name}.{ext}"
                assert entry in z.namelist(), f"{name}.fmu has no {entry}"
                out[name, platform] = (Path(z.extract(entry, d)), z.getinfo(entry).compress_size)
    return out


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_shipped_binary_is_lean_and_its_debug_info_is_kept(binaries, name, platform, tmp_path):
    path, _ = binaries[name, platform]
    ext = PLATFORMS[platform]
    sections = _section_names(path, ext)
    assert ".text" in sections
    assert not {s for s in sections if s.startswith(".debug_")}, sections
    assert ".gnu_debuglink" in sections
    # The link names the split debug info, which has what the shipped binary lost.
    objcopy = _tool("objcopy" if ext == "so" else "x86_64-w64-mingw32-objcopy")
    link = tmp_path / "debuglink"
    _run(objcopy, f"--dump-section=.gnu_debuglink={link}", str(path), str(tmp_path / "copy"))
    debug_name = f"{name}.{ext}.debug"
    assert link.read_bytes().split(b"\0")[0] == debug_name.encode()
    debug = fmu_dir() / "debug" / debug_name
    assert debug.is_file(), f"{debug} is missing"
    assert ".debug_info" in _section_names(debug, ext)


@pytest.mark.parametrize("name", FMUS)
def test_each_fmu_is_at_most_1_mb(name):
    size = fmu_path(name).stat().st_size
    assert size <= MAX_FMU, f"{name}.fmu is {size} bytes"


def _guid(name: str) -> bytes:
    with zipfile.ZipFile(fmu_path(name)) as z:
        xml = z.read("modelDescription.xml").decode()
    return re.search(r'guid="([^"]+)"', xml).group(1).encode()


@pytest.mark.parametrize("name", FMUS)
@pytest.mark.parametrize("platform", PLATFORMS)
def test_each_binary_holds_its_own_model_only(binaries, name, platform):
    """One library per FMU: the binary knows its own description's GUID (fmi2Instantiate
    checks it) and no other FMU's, so no other model was linked into it."""
    data = binaries[name, platform][0].read_bytes()
    assert _guid(name) in data, f"{name}: its own GUID is not in the binary"
    others = [o for o in FMUS if o != name and _guid(o) in data]
    assert not others, f"{name}'s {platform} binary holds the model of {others}"


@pytest.mark.parametrize("name", FMUS)
def test_linux64_binary_needs_glibc_2_17_at_most(binaries, name):
    path, _ = binaries[name, "linux64"]
    out = _run(_tool("objdump"), "-T", str(path))
    versions = {tuple(int(x) for x in m.group(1).split("."))
                for m in re.finditer(r"\bGLIBC_(\d+(?:\.\d+)+)\b", out)}
    assert versions, f"{path.name} names no GLIBC symbol version:\n{out[:2000]}"
    # Only glibc's own libraries: nothing (libstdc++, libgcc_s) with versions of its own.
    dynamic = _run(_tool("objdump"), "-p", str(path))
    needed = set(re.findall(r"NEEDED\s+(\S+)", dynamic))
    assert "libc.so.6" in needed
    assert needed <= GLIBC_LIBRARIES, sorted(needed - GLIBC_LIBRARIES)
    newest = max(versions)
    assert newest[:2] <= GLIBC_FLOOR, (
        f"{path.name} needs GLIBC_{'.'.join(map(str, newest))}: "
        + ", ".join(sorted(line.split()[-1] for line in out.splitlines()
                           if f"GLIBC_{'.'.join(map(str, newest))}" in line)))


@pytest.mark.parametrize("name", FMUS)
def test_win64_binary_imports_system_dlls_only(binaries, name):
    path, _ = binaries[name, "win64"]
    out = _run(_objdump("dll"), "-p", str(path))
    dlls = {m.group(1).lower() for m in re.finditer(r"DLL Name:\s*(\S+)", out)}
    assert "kernel32.dll" in dlls, out[:2000]
    assert dlls <= SYSTEM_DLLS, f"{path.name} imports {sorted(dlls - SYSTEM_DLLS)}"
    exports = re.findall(r"\]\s+(fmi2\w+)", out)
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal"} <= set(exports), exports


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_info_lists_both_platforms(name):
    fmpy = Path(sys.executable).parent / "fmpy"
    out = _run(str(fmpy), "info", str(fmu_path(name)))
    line = next((l for l in out.splitlines() if l.strip().startswith("Platforms")), None)
    assert line is not None, out
    listed = {p.strip() for p in line.split(None, 1)[1].split(",")}
    assert listed == set(PLATFORMS), line


def _rewrite(src: Path, dst: Path, drop: str = "", add: dict | None = None,
             change: dict | None = None) -> None:
    """A copy of an FMU without the entries under `drop`, with `add` and `change`d ones."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        for info in z.infolist():
            if drop and info.filename.startswith(drop):
                continue
            data = z.read(info)
            out.writestr(info, (change or {}).get(info.filename, data))
        for name, data in (add or {}).items():
            out.writestr(name, data)


def _fmu_build() -> Path:
    exe = fmu_dir().parent / "release" / "fmu_build"
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: scripts/build-fmus.sh builds it")
    return exe


def test_merge_adds_a_platform_built_elsewhere(tmp_path):
    src = fmu_path("QuadPlant")
    a, b, c = tmp_path / "a.fmu", tmp_path / "b.fmu", tmp_path / "c.fmu"
    _rewrite(src, a, drop="binaries/win64/")
    _rewrite(src, b, drop="binaries/linux64/",
             add={"binaries/darwin64/": b"", "binaries/darwin64/QuadPlant.dylib": b"mach-o"})
    r = subprocess.run([str(_fmu_build()), "merge", str(a), str(b), "-o", str(c)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "darwin64, linux64, win64" in r.stdout
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(c) as m:
        for name in z.namelist():
            assert m.read(name) == z.read(name), name
        assert m.read("binaries/darwin64/QuadPlant.dylib") == b"mach-o"
    out = _run(str(Path(sys.executable).parent / "fmpy"), "info", str(c))
    assert "darwin64, linux64, win64" in out


@pytest.mark.parametrize("case", ["description", "resources", "same platform"])
def test_merge_refuses_different_fmus(tmp_path, case):
    src = fmu_path("QuadController")
    a, b, c = tmp_path / "a.fmu", tmp_path / "b.fmu", tmp_path / "c.fmu"
    with zipfile.ZipFile(src) as z:
        md = z.read("modelDescription.xml")
        cal = z.read("resources/calibration.json")
        so = z.read("binaries/linux64/QuadController.so")
    if case == "description":
        _rewrite(src, b, drop="binaries/linux64/",
                 change={"modelDescription.xml": md.replace(b"<fmiModelDescription",
                                                            b"<fmiModelDescription ", 1)})
        expected = "modelDescription.xml differ"
    elif case == "resources":
        _rewrite(src, b, drop="binaries/linux64/",
                 change={"resources/calibration.json": cal.replace(b"1", b"2", 1)})
        expected = "resources/calibration.json differs"
    else:
        _rewrite(src, b, change={"binaries/linux64/QuadController.so": so + b"\0"})
        expected = "carry binaries/linux64/"
    _rewrite(src, a, drop="binaries/win64/")
    r = subprocess.run([str(_fmu_build()), "merge", str(a), str(b), "-o", str(c)],
                       capture_output=True, text=True)
    assert r.returncode != 0
    assert expected in r.stderr, r.stderr
    assert not c.exists()


def test_packaging_with_a_given_calibration_reproduces_the_fmus(tmp_path):
    """What the merge recipe relies on: another machine that ships this build's calibration
    (--calibration) packages the same archives, byte for byte."""
    with zipfile.ZipFile(fmu_path("QuadController")) as z:
        cal = z.read("resources/calibration.json")
    (tmp_path / "calibration.json").write_bytes(cal)
    out = tmp_path / "fmu"
    r = subprocess.run([str(_fmu_build()), "--calibration", str(tmp_path / "calibration.json"),
                        "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    for name in FMUS:
        assert (out / f"{name}.fmu").read_bytes() == fmu_path(name).read_bytes(), name


def test_a_bad_calibration_file_is_refused_before_building(tmp_path):
    bad = tmp_path / "calibration.json"
    bad.write_text('{"t_batt": "soon"}')
    r = subprocess.run([str(_fmu_build()), "--calibration", str(bad), "--out",
                        str(tmp_path / "fmu")], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert str(bad) in r.stderr, r.stderr
    assert "Compiling" not in r.stderr and not (tmp_path / "fmu").exists()
