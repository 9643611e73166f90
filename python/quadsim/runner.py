"""A small co-simulation master on fmpy's FMU2Slave.

It couples any number of FMUs: by default every output of one unit whose name is an input
of another is connected to it ("connect equal names", the project's interface contract),
and extra connections can be given explicitly (for example the external battery, whose
``voltage`` goes to the plant's ``ext_battery.voltage``). It steps them with a fixed
communication step, Gauss-Seidel (each unit reads the outputs its predecessors in ``order``
produced this step) or Jacobi (every unit reads the outputs of the previous step), and
records chosen variables into a :class:`Table`.

Example::

    from quadsim import run
    table = run(
        {"controller": "target/fmu/QuadController.fmu", "plant": "target/fmu/QuadPlant.fmu"},
        t_end=60.0, h=0.002,
        parameters={"controller": {"controller": 4}},
        record=["plant.pos.z", "controller.thrust_loss_est"],
    )
    table["plant.pos.z"]  # numpy array, one value per recorded step
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

#: Connections of the external-battery coupling (docs/interface.md), beyond equal names.
EXT_BATTERY_CONNECTIONS = [
    ("pack", "voltage", "plant", "ext_battery.voltage"),
    ("pack", "soe", "plant", "ext_battery.soe"),
]


class FmuError(RuntimeError):
    """An FMI call returned an error status; the message names the unit and the call."""


@dataclass
class Unit:
    """One FMU instance with its variables by name."""

    name: str
    path: Path
    slave: FMU2Slave
    variables: dict  # name -> fmpy ScalarVariable
    unzipdir: str
    initialized: bool = False

    def vr(self, var: str) -> int:
        try:
            return self.variables[var].valueReference
        except KeyError:
            raise KeyError(f"{self.name} ({self.path.name}) has no variable '{var}'") from None

    def type_of(self, var: str) -> str:
        return self.variables[var].type

    def set(self, values: Mapping[str, object]) -> None:
        """Sets variables by name with the type the description declares."""
        for k, x in values.items():
            v = self.variables.get(k)
            if v is None:
                raise KeyError(f"{self.name} has no variable '{k}'")
            t = v.type
            if t == "Real":
                self.slave.setReal([v.valueReference], [float(x)])
            elif t == "Integer":
                self.slave.setInteger([v.valueReference], [int(x)])
            elif t == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(x)])
            else:
                self.slave.setString([v.valueReference], [str(x)])

    def get(self, var: str):
        v = self.variables[var]
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        return getter([v.valueReference])[0]


@dataclass
class _Link:
    """Values of one type moved from one unit to another with one get and one set."""

    src: Unit
    dst: Unit
    type: str
    src_vrs: list
    dst_vrs: list

    def move(self) -> None:
        s, d = self.src.slave, self.dst.slave
        if self.type == "Real":
            d.setReal(self.dst_vrs, s.getReal(self.src_vrs))
        elif self.type == "Integer":
            d.setInteger(self.dst_vrs, s.getInteger(self.src_vrs))
        elif self.type == "Boolean":
            d.setBoolean(self.dst_vrs, s.getBoolean(self.src_vrs))


class Table(dict):
    """Recorded signals: ``table["time"]`` and ``table["unit.var"]``, numpy arrays.

    ``types`` gives the FMI type of each recorded variable (``"Real"``, ``"Integer"``,
    ``"Boolean"``); a column without an entry is Real."""

    def __init__(self, *args, types: Mapping[str, str] | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        self.types = dict(types or {})

    def type_of(self, column: str) -> str:
        return self.types.get(column, "Real")

    def to_csv(self, path) -> None:
        """One header line, then one row per sample: Integer columns as integers, Boolean
        columns as 0/1, Real columns with 9 significant digits (``%.9g``)."""
        cols = list(self.keys())
        data = np.column_stack([np.asarray(self[c], dtype=float) for c in cols])
        fmt = ["%.9g" if self.type_of(c) == "Real" else "%d" for c in cols]
        np.savetxt(path, data, fmt=fmt, delimiter=",", header=",".join(cols), comments="")

    @classmethod
    def read_parquet(cls, path) -> "Table":
        """A table written by :meth:`to_parquet`, with its column types."""
        import pyarrow.parquet as pq

        arrow = pq.read_table(path)
        types = {}
        t = cls()
        for name, col in zip(arrow.column_names, arrow.columns):
            kind = str(col.type)
            if name != "time":
                types[name] = ("Integer" if kind.startswith("int") else
                               "Boolean" if kind == "bool" else "Real")
            t[name] = col.to_numpy().astype(float)
        t.types = types
        return t

    def to_parquet(self, path) -> None:
        """The same columns as a Parquet file: Real as float64, Integer as int32, Boolean
        as bool."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrow = {"Real": pa.float64(), "Integer": pa.int32(), "Boolean": pa.bool_()}
        cols = {}
        for c in self:
            a = np.asarray(self[c], dtype=float)
            t = self.type_of(c)
            if t == "Integer":
                a = a.astype(np.int32)
            elif t == "Boolean":
                a = a != 0
            cols[c] = pa.array(a, type=arrow.get(t, pa.float64()))
        pq.write_table(pa.table(cols), path)


@dataclass
class CoSimulation:
    """Coupled FMUs with a fixed-step master. Use as a context manager, or call close()."""

    fmus: Mapping[str, str | Path]
    parameters: Mapping[str, Mapping[str, object]] = field(default_factory=dict)
    connections: Iterable[tuple] = ()
    equal_names: bool = True
    scheme: str = "gauss-seidel"
    order: Iterable[str] | None = None
    start_time: float = 0.0
    debug_logging: bool = False

    def __post_init__(self) -> None:
        if self.scheme not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"scheme must be 'gauss-seidel' or 'jacobi', not {self.scheme!r}")
        self.units: dict[str, Unit] = {}
        self.time = self.start_time
        # The Jacobi scheme keeps libcosim's clock: integer nanoseconds, converted to seconds
        # at each communication point, so that both pass the FMUs the same h, bit for bit.
        self._time_ns = round(self.start_time * 1e9)
        # The Gauss-Seidel clock counts steps: the k-th step of size h since the last change
        # of h starts at base + k h, so no rounding accumulates over a long mission.
        self._h, self._base, self._k = None, self.start_time, 0
        try:
            for name, path in self.fmus.items():
                self.units[name] = self._instantiate(name, Path(path))
            self.order = list(self.order or self.units)
            unknown = set(self.order) ^ set(self.units)
            if unknown:
                raise ValueError(f"order must name every unit exactly once; differs on {unknown}")
            self.links = self._links()
            for name, u in self.units.items():
                self._check(u, "fmi2SetupExperiment",
                            u.slave.setupExperiment, startTime=self.start_time)
                self._check(u, "fmi2EnterInitializationMode", u.slave.enterInitializationMode)
                u.set(self.parameters.get(name, {}))
                self._check(u, "fmi2ExitInitializationMode", u.slave.exitInitializationMode)
                u.initialized = True
            # Inputs at the start time from the outputs at the start time.
            for l in self.links:
                l.move()
        except Exception:
            self.close()
            raise

    # -- setup ---------------------------------------------------------------------------
    def _instantiate(self, name: str, path: Path) -> Unit:
        md = read_model_description(str(path))
        unzipdir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix=f"{name}-"))
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        slave.instantiate(loggingOn=self.debug_logging)
        variables = {v.name: v for v in md.modelVariables}
        return Unit(name, path, slave, variables, unzipdir)

    def _links(self) -> list[_Link]:
        conns = []
        if self.equal_names:
            for a in self.units.values():
                outs = {n for n, v in a.variables.items() if v.causality == "output"}
                for b in self.units.values():
                    if a is b:
                        continue
                    for n, v in b.variables.items():
                        if v.causality == "input" and n in outs:
                            conns.append((a.name, n, b.name, n))
        for c in self.connections:
            conns.append(tuple(c))
        # Every input connected once at most.
        seen = {}
        for s, sv, d, dv in conns:
            if (d, dv) in seen and seen[(d, dv)] != (s, sv):
                raise ValueError(f"{d}.{dv} is connected twice: from {seen[(d, dv)]} and {(s, sv)}")
            seen[(d, dv)] = (s, sv)
        groups: dict = {}
        for (d, dv), (s, sv) in seen.items():
            src, dst = self.units[s], self.units[d]
            t = src.type_of(sv)
            if dst.type_of(dv) != t:
                raise ValueError(f"{s}.{sv} ({t}) cannot feed {d}.{dv} ({dst.type_of(dv)})")
            if src.variables[sv].causality != "output" or dst.variables[dv].causality != "input":
                raise ValueError(f"{s}.{sv} -> {d}.{dv} must go from an output to an input")
            g = groups.setdefault((s, d, t), ([], []))
            g[0].append(src.vr(sv))
            g[1].append(dst.vr(dv))
        self.connection_list = sorted((s, sv, d, dv) for (d, dv), (s, sv) in seen.items())
        return [_Link(self.units[s], self.units[d], t, a, b) for (s, d, t), (a, b) in groups.items()]

    @staticmethod
    def _check(unit: Unit, call: str, f, *args, **kwargs):
        try:
            return f(*args, **kwargs)
        except Exception as e:  # fmpy raises on fmi2Error/fmi2Fatal
            raise FmuError(f"{unit.name}: {call} failed: {e}") from e

    # -- stepping ------------------------------------------------------------------------
    def step(self, h: float) -> None:
        """One communication step of every unit."""
        if self.scheme == "jacobi":
            # As libcosim: h is the difference of the two communication points, each an
            # integer number of nanoseconds in seconds (not h itself: 0.002 s steps give 16
            # different h within the last bits over 150 s).
            t0 = self._time_ns / 1e9
            self._time_ns += round(h * 1e9)
            t1 = self._time_ns / 1e9
            for l in self.links:
                l.move()
            for n in self.order:
                u = self.units[n]
                self._check(u, "fmi2DoStep", u.slave.doStep, t0, t1 - t0)
            self.time = t1
            return
        if h != self._h:
            self._h, self._base, self._k = h, self.time, 0
        for n in self.order:
            u = self.units[n]
            for l in self.links:
                if l.dst is u:
                    l.move()
            self._check(u, "fmi2DoStep", u.slave.doStep, self.time, h)
        self._k += 1
        self.time = self._base + self._k * h

    def run(self, t_end: float, h: float, record: Iterable[str] = (), every: int = 1,
            callback: Callable | None = None) -> Table:
        """Steps until ``t_end`` and returns the recorded signals (``"unit.var"`` names),
        sampled after every ``every``-th step and at the start."""
        record = list(record)
        getters = []
        for r in record:
            unit, _, var = r.partition(".")
            if unit not in self.units:
                raise KeyError(f"record: no unit '{unit}' in {list(self.units)}")
            self.units[unit].vr(var)  # a clear error for a name the unit does not have
            getters.append((self.units[unit], var))
        n = int(round((t_end - self.time) / h))
        if n < 0:
            raise ValueError(f"t_end {t_end} is before the current time {self.time}")
        rows = (n // every) + 1
        data = {r: np.empty(rows) for r in record}
        times = np.empty(rows)

        def sample(i):
            times[i] = self.time
            for r, (u, var) in zip(record, getters):
                data[r][i] = u.get(var)

        sample(0)
        k = 1
        for i in range(1, n + 1):
            self.step(h)
            if callback is not None:
                callback(self)
            if i % every == 0:
                sample(k)
                k += 1
        t = Table(time=times[:k], types={r: u.type_of(var) for r, (u, var) in zip(record, getters)})
        for r in record:
            t[r] = data[r][:k]
        return t

    def close(self) -> None:
        for u in self.units.values():
            if u.initialized:
                try:
                    u.slave.terminate()
                except Exception:
                    pass
            try:
                u.slave.freeInstance()
            except Exception:
                pass
            shutil.rmtree(u.unzipdir, ignore_errors=True)
        self.units = {}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def run(fmus, t_end, h=0.002, record=(), **kwargs) -> Table:
    """Builds a :class:`CoSimulation`, runs it to ``t_end`` and closes it."""
    every = kwargs.pop("every", 1)
    with CoSimulation(fmus, **kwargs) as sim:
        return sim.run(t_end, h, record, every=every)
