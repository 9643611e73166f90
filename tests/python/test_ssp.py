"""The SSP system files fmu_build writes (QuadMission.ssp, QuadMissionExtBattery.ssp): what
they contain, and that the SSP masters (fmpy, libcosim, OMSimulator, ecos) fly the mission
the Python runner flies.

Missions. The "short" mission starts with the battery at SOE 0.25 (``battery.soe_init``, the
plant's or the battery FMU's) so that the first return comes after about 56 s instead of
545 s: take-off, lawnmower tracking, return, landing on the pad, 10 s recharge, take-off,
resume tracking, all within 105 s. The one full mission (the default parameters exactly as the
SSP ships them, 600 s: one return at about 545 s and the resume at about 580 s) runs in
libcosim, the fast master; fmpy's simulate_ssp (about 0.35 ms per 2 ms step) flies the short
missions.

What "reproduces the mission" means here: the same number of returns, recharges and
landings, every landing on the pad, no crash, the same mission status; the key events
(return starts, disarms after landing, take-offs) within one sample (50 ms) of the
runner's; the thrust-loss estimate within 0.005 at each return start and within 0.01
everywhere else on the runner's 50 ms grid (outside 0.5 s around the recharges, where the
estimate is reset and a one-step shift is a jump of 0.2). The masters couple differently
from the runner (Gauss-Seidel, controller first): fmpy, libcosim, OMSimulator and ecos are
Jacobi masters (each unit sees the others' outputs of the previous step) and fmpy starts
every connector at 0.0; the measured differences of the estimate are about 0.0005 to 0.003,
of the key events up to 44 ms (the 50 ms grid).
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from conftest import ROOT
from quadsim.campaign import RECORD, summarize
from quadsim.fmus import fmu_dir, fmu_path
from quadsim.runner import EXT_BATTERY_CONNECTIONS, CoSimulation, run

H = 0.002
#: The runner's recording interval (every 25 steps): key events must agree within it.
SAMPLE = 25 * H
SHORT_T = 105.0
SHORT_SOE = 0.25
FULL_T = 600.0
SYSTEMS = {
    "QuadMission": {"controller": "QuadController", "plant": "QuadPlant"},
    "QuadMissionExtBattery": {"controller": "QuadController", "plant": "QuadPlant",
                              "pack": "RintBattery"},
}
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def ssp_path(name: str) -> Path:
    p = fmu_dir() / f"{name}.ssp"
    if not p.is_file():
        raise FileNotFoundError(f"{p} does not exist: build first (scripts/build-fmus.sh)")
    return p


def ssd_tree(name: str):
    with zipfile.ZipFile(ssp_path(name)) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def soe_override(name: str) -> dict:
    """The hierarchical parameter that starts the short mission's battery at SHORT_SOE."""
    return {"QuadMission": {"plant.battery.soe_init": SHORT_SOE},
            "QuadMissionExtBattery": {"pack.battery.soe_init": SHORT_SOE}}[name]


# -- the Python runner, the reference -------------------------------------------------------

def runner_mission(name: str, t_end: float, overrides: dict) -> dict:
    """The system's mission through quadsim.runner with the SSP's own parameter values."""
    from fmpy.ssp.ssd import read_ssv

    ssp = str(ssp_path(name))
    params: dict = {u: {} for u in SYSTEMS[name]}
    for p in read_ssv(ssp, resource=f"resources/{name}.ssv").parameters:
        unit, _, var = p.name.partition(".")
        params[unit][var] = float(p.value) if p.type == "Real" else int(p.value)
    for k, v in overrides.items():
        unit, _, var = k.partition(".")
        params[unit][var] = v
    fmus = {u: fmu_path(m) for u, m in SYSTEMS[name].items()}
    conns = EXT_BATTERY_CONNECTIONS if "pack" in fmus else []
    return run(fmus, t_end=t_end, h=H, record=RECORD, every=round(SAMPLE / H), parameters=params,
               order=list(fmus), connections=conns)


@pytest.fixture(scope="module")
def reference():
    cache = {}

    def get(name, t_end, overrides):
        key = (name, t_end, tuple(sorted(overrides.items())))
        if key not in cache:
            cache[key] = runner_mission(name, t_end, overrides)
        return cache[key]

    return get


# -- the SSP masters ------------------------------------------------------------------------

def fmpy_mission(name: str, t_end: float, overrides: dict) -> dict:
    """``fmpy.ssp.simulation.simulate_ssp`` as the user guide says: the parameter set read
    from the archive's system-level .ssv, the step size given explicitly."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    ssp = str(ssp_path(name))
    ps = read_ssv(ssp, resource=f"resources/{name}.ssv")
    for p in ps.parameters:
        if p.name in overrides:
            p.value = str(overrides[p.name])
    assert {p.name for p in ps.parameters} >= set(overrides), "override of a parameter not in the set"
    r = simulate_ssp(ssp, stop_time=t_end, step_size=H, parameter_set=ps)
    # fmpy labels each row with the time at the start of the step it just made.
    tab = {"time": r["time"] + H}
    for k in r.dtype.names[1:]:
        tab[k] = np.asarray(r[k], dtype=float)
    return tab


def libcosim_mission(name: str, t_end: float, overrides: dict, sample: float = 0.05) -> dict:
    """``libcosimpy.CosimExecution.from_ssp_file`` with the step size of the SSP's OSP
    annotation; overrides as initial values; RECORD sampled every ``sample`` seconds."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(ssp_path=str(ssp_path(name)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(observer=obs)
    idx = {i.name.decode(): i.index for i in ex.slave_infos()}
    assert set(idx) == set(SYSTEMS[name]), idx
    var = {u: {v.name.decode(): (v.reference, v.type) for v in ex.slave_variables(i)}
           for u, i in idx.items()}
    for k, v in overrides.items():
        unit, _, name_ = k.partition(".")
        ref, ty = var[unit][name_]
        assert ty == CosimVariableType.REAL.value, k
        ex.real_initial_value(idx[unit], ref, float(v))
    readers = {CosimVariableType.REAL.value: obs.last_real_values,
               CosimVariableType.INTEGER.value: obs.last_integer_values,
               CosimVariableType.BOOLEAN.value: obs.last_boolean_values}
    getters = []
    for r in RECORD:
        unit, _, name_ = r.partition(".")
        ref, ty = var[unit][name_]
        getters.append((r, idx[unit], ref, readers[ty]))
    n = int(round(t_end / sample))
    tab = {"time": np.arange(1, n + 1) * sample, **{r: np.empty(n) for r in RECORD}}
    for k in range(1, n + 1):
        assert ex.simulate_until(target_time=int(round(k * sample * 1e9)))
        for r, i, ref, read in getters:
            tab[r][k - 1] = read(slave_index=i, variable_references=[ref])[0]
    return tab


def ssp_with(name: str, overrides: dict, where: Path) -> Path:
    """A copy of the archive with the overrides written into both parameter sets (the
    components' inline ones and the system's .ssv), for the masters that take no
    parameters beside the file (OMSimulator's command line, ecos's)."""
    src = ssp_path(name)
    dst = where / src.name
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                root = etree.fromstring(data)
                for k, v in overrides.items():
                    unit, _, var = k.partition(".")
                    (val,) = root.xpath(f".//ssd:Component[@name='{unit}']//ssv:Parameter"
                                        f"[@name='{var}']/*", namespaces=NS)
                    val.set("value", str(v))
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            elif item.filename == f"resources/{name}.ssv":
                root = etree.fromstring(data)
                for k, v in overrides.items():
                    (val,) = root.xpath(f".//ssv:Parameter[@name='{k}']/*", namespaces=NS)
                    val.set("value", str(v))
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            zout.writestr(item, data)
    return dst


def omsimulator_mission(name: str, t_end: float, overrides: dict, where: Path) -> dict:
    """OMSimulator on the archive, as its user runs it: the step from the SSD's
    org.openmodelica annotation, no option but the stop time (and a result file with one
    row per step). The run must log no error and no warning of its own."""
    from conftest import master_tool

    oms = master_tool("OMSimulator")
    ssp = ssp_with(name, overrides, where)
    out = where / f"{name}_res.csv"
    p = subprocess.run([str(oms), str(ssp), f"--stopTime={t_end}", "--emitEvents=false",
                        "--stripRoot=true", f"--resultFile={out.name}", f"--tempDir={where}"],
                       cwd=where, capture_output=True, text=True, timeout=900)
    log = p.stdout + p.stderr
    # The FMUs' own warnings (thrust saturation at a take-off) are the mission's; any
    # other warning is OMSimulator's about the files.
    bad = [line for line in log.splitlines() if line.startswith("error")
           or (line.startswith("warning") and "[fmi2Warning]" not in line)]
    assert p.returncode == 0 and not bad, f"OMSimulator {name}: rc {p.returncode}\n{log[-3000:]}"
    with open(out) as f:
        header = [h.strip().strip('"') for h in f.readline().split(",")]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    # The stop time is written twice: after the last 2 ms step, and after a step of the
    # floating-point remainder (about 1e-12 s) that OMSimulator adds to reach it exactly;
    # keep the first.
    data = data[np.insert(np.diff(data[:, 0]) > 1e-9, 0, True)]
    col = {h: data[:, i] for i, h in enumerate(header)}
    missing = [r for r in RECORD if r not in col]
    assert not missing, f"OMSimulator {name}: no column for {missing}"
    return {"time": col["time"], **{r: col[r] for r in RECORD}}


def ecos_mission(name: str, t_end: float, overrides: dict, where: Path,
                 sample: float = SAMPLE) -> dict:
    """ecos (``ecospy.EcosSimulation``) on the archive: the step given explicitly, the
    parameter set applied by its name (ecos applies none without it: the set is
    ``parameter_set=<system name>`` here, ``--parameterSet <system name>`` on its command
    line); RECORD read every ``sample`` seconds by the identifiers ``component::variable``."""
    from ecospy import EcosSimulation

    ssp = ssp_with(name, overrides, where)
    getters = []
    tab = {}
    n = int(round(t_end / sample))
    with EcosSimulation(ssp_path=str(ssp), step_size=H) as sim:
        assert sim.init(parameter_set=name), f"ecos could not initialize {name}"
        for r in RECORD:
            unit, _, var = r.partition(".")
            ident = f"{unit}::{var}"
            kind = {"controller.mode": "int", "controller.return_count": "int",
                    "controller.mission_status": "int", "plant.charge_count": "int",
                    "controller.emergency": "bool", "plant.crashed": "bool",
                    "plant.on_ground": "bool"}.get(r, "real")
            read = {"int": sim.get_integer, "bool": sim.get_bool, "real": sim.get_real}[kind]
            getters.append((r, ident, read))
            tab[r] = np.empty(n)
        times = np.empty(n)
        for k in range(1, n + 1):
            # step_until(t) stops at the last step that ends before t by the floating-point
            # sum of the steps, often one step short: aim half a step past, read the time.
            sim.step_until(k * sample + H / 2)
            times[k - 1] = sim.get_time()
            for r, ident, read in getters:
                tab[r][k - 1] = read(ident)
        sim.terminate()
    return {"time": times, **tab}


# -- comparison -----------------------------------------------------------------------------

def events(tab: dict) -> dict:
    """Times of the return starts, of the disarms after a landing and of the take-offs."""
    t, m = tab["time"], np.asarray(tab["controller.mode"])
    rc = np.asarray(tab["controller.return_count"])
    return {
        "return": t[np.flatnonzero(np.diff(rc) > 0) + 1],
        "disarm": t[np.flatnonzero((m[:-1] == 3) & (m[1:] == 4)) + 1],
        "takeoff": t[np.flatnonzero((m[:-1] == 4) & (m[1:] == -1)) + 1],
    }


def assert_same_mission(ref: dict, other: dict, label: str) -> dict:
    a, b = summarize(ref), summarize(other)
    for k in ("returns", "charges", "landings", "landings_on_pad", "mission_status",
              "crashed", "emergency"):
        assert a[k] == b[k], f"{label}: {k} is {b[k]}, the runner's is {a[k]}"
    assert a["returns"] >= 1 and a["landings_on_pad"] == a["landings"] >= 1, a
    assert not a["crashed"] and a["mission_status"] == 0, a
    ea, eb = events(ref), events(other)
    for k in ea:
        assert len(ea[k]) == len(eb[k]), f"{label}: {len(eb[k])} {k} events, the runner has {len(ea[k])}"
        dt = np.abs(ea[k] - eb[k])
        # At most one sample apart. The runner counts steps, libcosim nanoseconds: the
        # times differ by rounding only (545.85 - 545.8 is 0.0500000000000682 in binary).
        assert dt.max(initial=0.0) <= SAMPLE + 1e-9, f"{label}: {k} times {eb[k]} vs the runner's {ea[k]}"
    # Estimate at each return start.
    est_a = np.asarray(ref["controller.thrust_loss_est"])
    est_b = np.interp(ref["time"], other["time"], other["controller.thrust_loss_est"])
    i_ret = np.searchsorted(ref["time"], ea["return"])
    d_ret = np.abs(est_a[i_ret] - est_b[i_ret])
    assert d_ret.max() <= 0.005, f"{label}: estimate at the returns differs by {d_ret}"
    # Everywhere else, away from the resets at the recharges (the take-offs follow them).
    t = ref["time"]
    keep = (t >= other["time"][0]) & (t <= other["time"][-1])
    for tc in np.concatenate([ea["takeoff"], eb["takeoff"]]):
        keep &= np.abs(t - tc) > 0.5
    d = np.abs(est_a - est_b)[keep]
    assert d.max() <= 0.01, f"{label}: estimate differs by up to {d.max():.4f} from the runner's"
    return {"returns": b["returns"], "landing_loss": b["landing_thrust_loss_max"],
            "max_d_est": float(d.max()), "d_est_returns": float(d_ret.max()),
            "event_dt": max(float(np.abs(ea[k] - eb[k]).max(initial=0.0)) for k in ea)}


# -- tests ----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SYSTEMS)
def test_archive_holds_the_current_fmus_and_valid_files(name):
    """The SSD and the .ssv validate against the SSP 1.0 schemas (fmpy's readers validate),
    each component's source is inside the archive under resources/, byte-identical to the
    FMU fmu_build wrote next to it."""
    from fmpy.ssp.ssd import read_ssd, read_ssv

    ssp = ssp_path(name)
    ssd = read_ssd(str(ssp))  # raises on a schema violation
    read_ssv(str(ssp), resource=f"resources/{name}.ssv")
    comps = {c.name: c.source for c in ssd.system.elements}
    assert comps == {u: f"resources/{m}.fmu" for u, m in SYSTEMS[name].items()}
    with zipfile.ZipFile(ssp) as z:
        for u, src in comps.items():
            assert z.read(src) == fmu_path(SYSTEMS[name][u]).read_bytes(), f"{src} is stale"


@pytest.mark.parametrize("name", SYSTEMS)
def test_connections_are_exactly_the_runners(name):
    """The SSD connects what the Python runner connects for the same units: equal names
    plus, with the external battery, voltage and SOE to the plant's ext_battery inputs (the
    battery's power and charge_complete come by equal names). Every connector that is an
    input is connected (fmpy would otherwise pair it with a stale connection)."""
    root = ssd_tree(name)
    ssd_conns = sorted((c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                        c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", NS))
    fmus = {u: fmu_path(m) for u, m in SYSTEMS[name].items()}
    conns = EXT_BATTERY_CONNECTIONS if "pack" in fmus else []
    with CoSimulation(fmus, connections=conns) as sim:
        assert ssd_conns == sim.connection_list
    if name == "QuadMissionExtBattery":
        assert ("plant", "charge_complete", "pack", "charge_complete") in ssd_conns
        assert ("plant", "power", "pack", "power") in ssd_conns
    ends = {(c[2], c[3]) for c in ssd_conns}
    for comp in root.iterfind(".//ssd:Component", NS):
        for con in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            if con.get("kind") == "input":
                assert (comp.get("name"), con.get("name")) in ends, con.get("name")


@pytest.mark.parametrize("name", SYSTEMS)
def test_parameter_sets_agree_with_each_other_and_the_descriptions(name):
    """The inline component sets (libcosim) and the system .ssv (fmpy) hold the same values;
    each is the description's start value except the system's choices (lawnmower, battery
    source); the default experiment declares the 2 ms step for libcosim."""
    from fmpy import read_model_description
    from fmpy.ssp.ssd import read_ssv

    root = ssd_tree(name)
    inline = {}
    for comp in root.iterfind(".//ssd:Component", NS):
        for p in comp.iterfind(".//ssv:Parameter", NS):
            (val,) = list(p)
            inline[f"{comp.get('name')}.{p.get('name')}"] = (etree.QName(val).localname, val.get("value"))
    ssv = {p.name: (p.type, p.value)
           for p in read_ssv(str(ssp_path(name)), resource=f"resources/{name}.ssv").parameters}
    assert inline == ssv and len(ssv) >= 5
    chosen = {"controller.trajectory": "1",
              "plant.battery_source": "1" if name == "QuadMissionExtBattery" else "0"}
    for full, (ty, value) in ssv.items():
        unit, _, var = full.partition(".")
        md = read_model_description(str(fmu_path(SYSTEMS[name][unit])))
        v = {x.name: x for x in md.modelVariables}[var]
        assert v.causality == "parameter" and v.type == ty, full
        expect = chosen.get(full, v.start)
        assert float(value) == float(expect), f"{full} = {value}, expected {expect}"
    step = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/"
                     "osp:FixedStepAlgorithm", NS)
    assert step is not None and float(step.get("baseStepSize")) == H
    assert step.get("numWorkerThreads") == "0"  # libcosim steps in the calling thread
    assert float(root.find("ssd:DefaultExperiment", NS).get("stopTime")) > 0


@pytest.mark.parametrize("name", SYSTEMS)
def test_fmpy_simulate_ssp_flies_the_runners_short_mission(name, reference):
    ov = soe_override(name)
    ref = reference(name, SHORT_T, ov)
    got = fmpy_mission(name, SHORT_T, ov)
    m = assert_same_mission(ref, got, f"fmpy {name}")
    print(f"\nfmpy simulate_ssp {name}, {SHORT_T:.0f} s from SOE {SHORT_SOE}: {m}")
    if name == "QuadMissionExtBattery":
        # The battery FMU was restored on the pad through charge_complete.
        soe = got["plant.battery.soe"]
        assert soe[-1] > 0.95 and soe[np.searchsorted(got["time"], 60.0)] < 0.2, soe[-1]


def test_libcosim_flies_the_full_default_mission_as_shipped(reference):
    """QuadMission.ssp exactly as shipped (no override) for 600 s: one return at about
    545 s, landing, recharge, resume."""
    ref = reference("QuadMission", FULL_T, {})
    got = libcosim_mission("QuadMission", FULL_T, {})
    m = assert_same_mission(ref, got, "libcosim QuadMission")
    assert 400.0 < events(got)["return"][0] < 580.0
    print(f"\nlibcosim QuadMission, full {FULL_T:.0f} s: {m}")


def test_libcosim_flies_the_external_battery_short_mission(reference):
    ov = soe_override("QuadMissionExtBattery")
    ref = reference("QuadMissionExtBattery", SHORT_T, ov)
    got = libcosim_mission("QuadMissionExtBattery", SHORT_T, ov)
    m = assert_same_mission(ref, got, "libcosim QuadMissionExtBattery")
    assert got["plant.battery.soe"][-1] > 0.95, "the battery FMU was not restored on the pad"
    print(f"\nlibcosim QuadMissionExtBattery, {SHORT_T:.0f} s from SOE {SHORT_SOE}: {m}")


@pytest.mark.parametrize("name", SYSTEMS)
def test_omsimulator_flies_the_runners_short_mission(name, reference, tmp_path):
    """OMSimulator runs both archives with no error or warning (its SimulationInformation
    annotation, no algebraic loop through the InitialUnknowns' dependencies, the battery
    component named pack) and flies the runner's mission."""
    ov = soe_override(name)
    ref = reference(name, SHORT_T, ov)
    got = omsimulator_mission(name, SHORT_T, ov, tmp_path)
    assert got["time"][-1] == pytest.approx(SHORT_T)
    assert np.allclose(np.diff(got["time"]), H), "OMSimulator did not step by the SSD's 2 ms"
    m = assert_same_mission(ref, got, f"OMSimulator {name}")
    print(f"\nOMSimulator {name}, {SHORT_T:.0f} s from SOE {SHORT_SOE}: {m}")
    if name == "QuadMissionExtBattery":
        soe = got["plant.battery.soe"]
        assert soe[-1] > 0.95 and soe[np.searchsorted(got["time"], 60.0)] < 0.2, soe[-1]


@pytest.mark.parametrize("name", SYSTEMS)
def test_ecos_flies_the_runners_short_mission(name, reference, tmp_path):
    ov = soe_override(name)
    ref = reference(name, SHORT_T, ov)
    got = ecos_mission(name, SHORT_T, ov, tmp_path)
    m = assert_same_mission(ref, got, f"ecos {name}")
    print(f"\necos {name}, {SHORT_T:.0f} s from SOE {SHORT_SOE}: {m}")
    if name == "QuadMissionExtBattery":
        assert got["plant.battery.soe"][-1] > 0.95, "the battery FMU was not restored on the pad"


def test_ecos_applies_the_parameter_set_only_by_its_name():
    """What docs/masters.md tells ecos users: ecos applies an SSP parameter set only when
    it is named (``--parameterSet QuadMission``); without it every parameter keeps the
    description's start value, so the controller flies the circle, not the lawnmower."""
    from ecospy import EcosSimulation

    for parameter_set, trajectory in ((None, 0), ("QuadMission", 1)):
        with EcosSimulation(ssp_path=str(ssp_path("QuadMission")), step_size=H) as sim:
            assert sim.init(parameter_set=parameter_set)
            assert sim.get_integer("controller::trajectory") == trajectory, parameter_set
            sim.terminate()


def test_user_guide_variable_reference_is_current():
    """docs/reference.md is what docs/gen_reference.py generates from
    modelDescription/*.xml (regenerate with ``python docs/gen_reference.py``)."""
    p = subprocess.run([sys.executable, str(ROOT / "docs" / "gen_reference.py"), "--check"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
