"""Shared fixtures: the packaged FMUs, and FMU instances whose log is captured."""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from quadsim.fmus import NAMES, fmu_path  # noqa: E402

FMUS = NAMES  # the workspace's FMU list (Cargo.toml)

#: Every logger callback handed to fmpy's logging proxy, kept for the life of the process.
#: The proxy (fmpy.logging.addLoggerProxy) keeps the last Python logger it was given in one
#: global of its C library, and fmpy's default callbacks, which simulate_fmu uses, call
#: through that global: a callback freed with its Instance would leave it dangling, and the
#: next message from any FMU instantiated with fmpy's defaults would crash the process.
_PROXIED_CALLBACKS: list = []

#: The prebuilt masters that no package registry has (fmusim, OMSimulator): found through
#: an environment variable, else in ../shared/tools beside the repository (where CI puts
#: them). Outside CI a missing one skips its tests with what to install; with CI=true it
#: fails them, since CI has them.
TOOLS = {
    "fmusim": ("FMUSIM", "fmusim",
               "fmusim 0.8 (github.com/modelica/fmusim), or set $FMUSIM to its path"),
    "OMSimulator": ("OMSIMULATOR", "omsimulator/bin/OMSimulator",
                    "OMSimulator 3.0 (github.com/OpenModelica/OMSimulator, with Debian's "
                    "libicu72), or set $OMSIMULATOR to its path"),
}


def master_tool(name: str) -> Path:
    """The executable of the prebuilt master ``name`` (a key of :data:`TOOLS`)."""
    import os

    env, rel, install = TOOLS[name]
    where = os.environ.get(env)
    path = Path(where) if where else ROOT.parent / "shared" / "tools" / rel
    if path.is_file() and os.access(path, os.X_OK):
        return path
    msg = (f"{name} not found at {path} (${env} {'set' if where else 'unset'}): install "
           f"{install}")
    if os.environ.get("CI") == "true":
        pytest.fail(msg + "; CI must have it")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def fmus() -> dict:
    return {n: fmu_path(n) for n in FMUS}


@pytest.fixture(scope="module")
def libs(fmus, tmp_path_factory):
    """Each FMU extracted, its own copy of the library loaded (tests/harness/fmi2raw.py),
    once per test module: name -> (Fmu, Library)."""
    harness = str(ROOT / "tests" / "harness")
    if harness not in sys.path:
        sys.path.insert(0, harness)
    import fmi2raw

    return fmi2raw.load_all({n: fmus[n] for n in FMUS}, tmp_path_factory.mktemp, "hostile")


class Instance:
    """An FMU2Slave with a logger that keeps every message, and variables by name."""

    def __init__(self, name: str, instance_name: str = "inst", logging_on: bool = False):
        path = fmu_path(name)
        self.md = read_model_description(str(path))
        self.unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"{name}-"))
        self.messages: list[tuple[int, str, str]] = []

        def log(env, inst, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        from fmpy.fmi2 import calloc, free

        cb = fmi2CallbackFunctions()
        py_logger = fmi2CallbackLoggerTYPE(log)
        cb.logger = py_logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy
            from ctypes import byref

            addLoggerProxy(byref(cb))
            _PROXIED_CALLBACKS.append(py_logger)
        except Exception:  # pragma: no cover - fmpy without its proxy
            pass
        self._cb = cb
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=name, instanceName=instance_name)
        self.slave.instantiate(callbacks=cb, loggingOn=logging_on)
        self.vars = {v.name: v for v in self.md.modelVariables}

    def vr(self, name):
        return self.vars[name].valueReference

    def init(self, params=None, start_time=0.0):
        self.slave.setupExperiment(startTime=start_time)
        self.slave.enterInitializationMode()
        self.set(params or {})
        self.slave.exitInitializationMode()

    def set(self, values):
        for k, x in values.items():
            v = self.vars[k]
            {"Real": lambda: self.slave.setReal([v.valueReference], [float(x)]),
             "Integer": lambda: self.slave.setInteger([v.valueReference], [int(x)]),
             "Boolean": lambda: self.slave.setBoolean([v.valueReference], [bool(x)]),
             "String": lambda: self.slave.setString([v.valueReference], [str(x)])}[v.type]()

    def get(self, name):
        v = self.vars[name]
        return {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type](
            [v.valueReference])[0]

    def outputs(self):
        """Every output, as a tuple of raw values (for bit-exact comparisons)."""
        vals = []
        for t, getter in (("Real", self.slave.getReal), ("Integer", self.slave.getInteger),
                          ("Boolean", self.slave.getBoolean)):
            vrs = [v.valueReference for v in self.md.modelVariables
                   if v.causality == "output" and v.type == t]
            if vrs:
                vals.extend(getter(vrs))
        return tuple(vals)

    def raw(self, function: str, *args) -> int:
        """Calls an FMI function directly and returns its status (fmpy's wrappers raise)."""
        return getattr(self.slave.dll, function)(self.slave.component, *args)

    def errors(self):
        return [m for s, c, m in self.messages if s >= 3]

    def close(self):
        try:
            self.slave.freeInstance()
        finally:
            shutil.rmtree(self.unzipdir, ignore_errors=True)


@pytest.fixture
def instance():
    made = []

    def make(name, **kw):
        i = Instance(name, **kw)
        made.append(i)
        return i

    yield make
    for i in made:
        i.close()
