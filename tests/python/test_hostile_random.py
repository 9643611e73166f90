"""Random call sequences (hypothesis) across the three FMUs, checked after every call
against an oracle of the state table in hostile.py."""

from __future__ import annotations

import ctypes
import math
import sys
from ctypes import byref, c_char_p, c_double, c_int, c_size_t, c_void_p
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "harness"))
import fmi2raw as F  # noqa: E402
from fmi2raw import DISCARD, ERROR, OK, ints, reals, strings, vrs  # noqa: E402

from conftest import FMUS  # noqa: E402
from hostile import (
    AFTER, ALL, ALLOWED, ERR, H, INF, INIT, INST, NAN, STEP, TERM, UNSUPPORTED, may_set, new,
    new_error, valid_call)  # noqa: E402
import scenarios  # noqa: E402


SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 5e-324, 1e300, -1e300, NAN, INF, -INF]
KINDS = (F.DO_STEP_STATUS, F.PENDING_STATUS, F.LAST_SUCCESSFUL_TIME, F.TERMINATED, 42)
#: Parameters left out of random setting. step_max only scales the work of a step (min
#: 1e-7 s: up to 2e4 internal steps per 2 ms), which other tests cover. lawn.spacing: a
#: random spacing over a random rectangle builds routes of up to 1e5 lanes, slow for a
#: random test; test_hostile_values.py::test_lawnmower_with_a_tiny_spacing_is_refused covers
#: the extreme.
NOT_RANDOM = {"step_max", "lawn.spacing"}


#: What a master plausibly calls next in each state.
PLAUSIBLE = {
    INST: ("fmi2SetupExperiment",) * 2 + ("fmi2EnterInitializationMode",) * 3
    + ("fmi2SetReal",) * 2 + ("fmi2SetInteger", "fmi2SetBoolean", "fmi2GetFMUstate"),
    INIT: ("fmi2SetReal",) * 2 + ("fmi2ExitInitializationMode",) * 5 + ("fmi2GetReal",),
    STEP: ("fmi2DoStep",) * 8 + ("fmi2SetReal",) * 4 + ("fmi2GetReal",) * 3
    + ("fmi2SetBoolean", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
       "fmi2GetFMUstate", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
       "fmi2SetFMUstate", "fmi2GetRealStatus", "fmi2SetDebugLogging", "fmi2Terminate"),
    TERM: ("fmi2GetReal", "fmi2Reset", "fmi2Reset", "fmi2GetFMUstate", "fmi2FreeInstance"),
    ERR: ("fmi2Reset",) * 3 + ("fmi2SetFMUstate",) * 2 + ("fmi2GetReal",),
}


class Oracle:
    """What one instance must answer, from the standard and the choices documented at the
    top of hostile.py; updated from the actual status where the outcome depends on the
    model (a parameter combination it refuses, a step it cannot compute)."""

    def __init__(self, name, raw):
        self.name, self.raw = name, raw
        self.state, self.time, self.start, self.stop = INST, 0.0, 0.0, None

    def meta(self):
        return (self.name, self.state, self.time, self.start, self.stop)

    def restore(self, meta):
        _, self.state, self.time, self.start, self.stop = meta


class Random:
    """Random calls with random arguments across the three FMUs."""

    def __init__(self, libs, data):
        self.libs, self.data = libs, data
        self.units = {n: Oracle(n, new(libs, n, INST, instance_name=f"rnd-{n}")) for n in FMUS}
        self.states = []  # [c_void_p, meta]
        self.blobs = []  # (bytes, meta)
        self.calls = 0

    def draw(self, s):
        return self.data.draw(s)

    def close(self):
        u = next(iter(self.units.values()))
        for st_, _ in self.states:
            assert u.raw.free_state(st_) == OK
        for u in self.units.values():
            u.raw.free()

    # -- arguments ---------------------------------------------------------------------
    def refs(self, fmu, t, plausible=False, settable_in=None):
        """Value references of type t: mostly valid ones, some of other types, some
        random; when plausible, only variables of that type that may be set in state
        `settable_in` (or, for a get, any of that type)."""
        pool = [v.vr for v in fmu.variables if v.type == t and v.name not in NOT_RANDOM]
        if plausible:
            good = [v.vr for v in fmu.variables if v.type == t and v.name not in NOT_RANDOM
                    and (settable_in is None or may_set(v, settable_in))]
            if good:
                return self.draw(st.lists(st.sampled_from(good), min_size=1, max_size=4))
        other = [v.vr for v in fmu.variables if v.type != t]
        one = st.one_of(st.sampled_from(pool) if pool else st.just(99999),
                        st.sampled_from(other), st.integers(0, 2**32 - 1))
        return self.draw(st.lists(st.one_of(*([st.sampled_from(pool)] * 4 if pool else []),
                                            one), min_size=0, max_size=4))

    def value(self, fmu, t, vr, plausible=False):
        v = next((x for x in fmu.variables if x.vr == vr and x.type == t), None)
        base = scenarios.inputs(fmu.name, 0.0).get(v.name) if v else None
        if base is None and v is not None and v.start is not None and t != "String":
            base = float(v.start == "true") if t == "Boolean" else float(v.start)
        if plausible and base is not None:
            if t == "Real":
                return base * self.draw(st.sampled_from([1.0, 1.0, 0.95, 1.05, 0.5]))
            if t == "Integer":
                return int(base)
            if t == "Boolean":
                return int(bool(base))
        if plausible and t == "String":
            return (v.start or "").encode() if v else b""
        if t == "Real":
            near = [base * f for f in (0.5, 1.0, 1.1)] if base is not None else []
            return self.draw(st.one_of(st.sampled_from(SPECIAL + near),
                                       st.floats(allow_nan=True, allow_infinity=True)))
        if t == "Integer":
            near = [int(base)] if base is not None else []
            return self.draw(st.one_of(st.sampled_from([0, 1, 2, 3, 4, -1] + near),
                                       st.integers(-2**31, 2**31 - 1)))
        if t == "Boolean":
            return self.draw(st.sampled_from([0, 1, 2, -1]))
        return self.draw(st.sampled_from([b"", b"x", b"/nonexistent/table.csv", None,
                                          b"\xff\xfe", b"a" * 300]))

    # -- the expectation for a set -----------------------------------------------------
    def set_ok(self, fmu, t, refs, values, state):
        for vr, x in zip(refs, values):
            v = next((w for w in fmu.variables if w.vr == vr and w.type == t), None)
            if v is None or not may_set(v, state):
                return False
            if t in ("Real", "Integer"):
                if not math.isfinite(x):
                    return False
                if (v.min is not None and x < v.min) or (v.max is not None and x > v.max):
                    return False
            if t == "String" and (x is None or x == b"\xff\xfe"):
                return False
        return True

    # -- one call ----------------------------------------------------------------------
    def call(self):
        name = self.draw(st.sampled_from(FMUS))
        u = self.units[name]
        r, fmu = u.raw, u.raw.fmu
        # Six calls in ten are what a master would plausibly call next, with plausible
        # arguments (so the instances get through initialization and step); the rest are
        # any function with any arguments.
        plausible = self.draw(st.integers(0, 9)) < 6
        if plausible:
            fname = self.draw(st.sampled_from(PLAUSIBLE[u.state]))
        else:
            fname = self.draw(st.sampled_from(F.FUNCTIONS[2:]))
        p = plausible
        legal = u.state in ALLOWED.get(fname, ALL)
        n = len(r.messages)
        allowed = {ERROR}  # the statuses allowed
        finite_check = None

        if fname == "fmi2Instantiate":
            r.free()
            u.raw = new(self.libs, name, INST, instance_name=f"rnd-{name}")
            u.state, u.time, u.start, u.stop = INST, 0.0, 0.0, None
            self.calls += 1
            return
        if fname == "fmi2FreeInstance":  # free and instantiate again: never twice
            r.free()
            u.raw = new(self.libs, name, INST, instance_name=f"rnd-{name}")
            u.state, u.time, u.start, u.stop = INST, 0.0, 0.0, None
            self.calls += 1
            return
        if fname == "fmi2SetDebugLogging":
            cats = self.draw(st.sampled_from([[], [b"logCalls"], [b"logEvents", b"logStatusError"],
                                              [b"noSuchCategory"], None]))
            on = self.draw(st.sampled_from([0, 1]))
            if cats is None:
                s = r.call(fname, on, 2, None)
            else:
                s = r.call(fname, on, len(cats), strings(cats))
            if cats is not None and b"noSuchCategory" not in cats:
                allowed = {OK}
            self.check(u, fname, s, allowed, n, legal, keep_state=cats is not None)
            return
        if fname == "fmi2SetupExperiment":
            start = self.draw(st.sampled_from([0.0] if p else [0.0, 1.5, -3.0, NAN, INF]))
            stop_def = self.draw(st.sampled_from([0, 0, 1]))
            stop = self.draw(st.sampled_from([start + 100.0] if p else
                                             [start + 1.0, start + 0.01, start - 1.0, NAN, 1e9]))
            s = r.call(fname, 0, 0.0, start, stop_def, stop)
            if legal and math.isfinite(start) and (not stop_def or (math.isfinite(stop)
                                                                    and stop >= start)):
                allowed = {OK}
                if s == OK:
                    u.start = u.time = start
                    u.stop = stop if stop_def else None
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in ("fmi2EnterInitializationMode", "fmi2Terminate"):
            s = r.call(fname)
            allowed = {OK} if legal else {ERROR}
            self.check(u, fname, s, allowed, n, legal, after=AFTER[fname])
            return
        if fname == "fmi2ExitInitializationMode":
            s = r.call(fname)
            allowed = {OK, ERROR} if legal else {ERROR}  # the parameters may be refused
            if s == OK:
                u.time = u.start
            self.check(u, fname, s, allowed, n, legal, after=STEP)
            return
        if fname == "fmi2Reset":
            s = r.call(fname)
            self.check(u, fname, s, {OK}, n, legal, after=INST)
            if s == OK:
                u.time, u.start, u.stop = 0.0, 0.0, None
            return
        if fname.startswith("fmi2Get") and fname[7:] in ("Real", "Integer", "Boolean", "String"):
            t = fname[7:]
            refs = self.refs(fmu, t, plausible=p)
            null = self.draw(st.sampled_from([None, None, None, "vr", "value"])) \
                if refs and not p else None
            arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
            out = arr([0] * len(refs)) if t != "String" else strings([None] * len(refs))
            s = r.call(fname, None if null == "vr" else vrs(refs), len(refs),
                       None if null == "value" else out)
            valid = null is None and all(any(v.vr == x and v.type == t for v in fmu.variables)
                                         for x in refs)
            if legal and valid:
                # In initialization mode a get computes the initial values from what was set
                # so far, and refuses as fmi2ExitInitializationMode would when the
                # parameters set are outside what the model accepts.
                allowed = {OK, ERROR} if ((t == "Real" and u.state == ERR)
                                          or (t != "String" and u.state == INIT)) else {OK}
            if s == OK and t == "Real":
                finite_check = list(out)[:len(refs)]
            self.check(u, fname, s, allowed, n, legal)
            if finite_check is not None:
                assert all(math.isfinite(x) for x in finite_check), (fname, refs, finite_check)
            return
        if fname.startswith("fmi2Set") and fname[7:] in ("Real", "Integer", "Boolean", "String"):
            t = fname[7:]
            refs = self.refs(fmu, t, plausible=p, settable_in=u.state)
            values = [self.value(fmu, t, x, plausible=p) for x in refs]
            null = self.draw(st.sampled_from([None, None, None, "vr", "value"])) \
                if refs and not p else None
            arr = {"Real": reals, "Integer": ints, "Boolean": ints, "String": strings}[t]
            s = r.call(fname, None if null == "vr" else vrs(refs), len(refs),
                       None if null == "value" else arr(values))
            if legal and null is None and self.set_ok(fmu, t, refs, values, u.state):
                allowed = {OK}
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2DoStep":
            if p:
                t, h = u.time, self.draw(st.sampled_from([H, H, H, 0.001, 0.004]))
            else:
                t = self.draw(st.sampled_from([u.time] * 3 + [u.time + 0.1, u.time - H, NAN]))
                h = self.draw(st.sampled_from([H, 0.001, 0.0105, 0.0, -H, NAN, INF, 1e5,
                                               1e300, 5e-324]))
            s = r.call(fname, t, h, 1)
            ok_args = (math.isfinite(h) and h > 0 and math.isfinite(t)
                       and abs(t - u.time) <= 1e-9 * max(abs(u.time), 1.0)
                       and (u.stop is None or t + h <= u.stop + 1e-9 * max(abs(u.stop), 1.0))
                       and not (name != "QuadController" and h > 1e4))
            if legal and ok_args:
                allowed = {OK, ERROR}  # the model may refuse what random inputs ask
            if s == OK:
                u.time = t + h
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2GetFMUstate":
            reuse = self.draw(st.booleans()) and self.states
            if reuse:
                i = self.draw(st.integers(0, len(self.states) - 1))
                slot, meta = self.states[i]
                s = r.call(fname, byref(slot))
                if meta[0] == name:
                    allowed = {OK}
                    if s == OK:
                        self.states[i][1] = u.meta()
            else:
                slot = c_void_p()
                s = r.call(fname, byref(slot))
                allowed = {OK}
                if s == OK:
                    self.states.append([slot, u.meta()])
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in ("fmi2SetFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                     "fmi2FreeFMUstate"):
            mine_pool = [i for i, (_, m) in enumerate(self.states) if m[0] == name]
            if not self.states or (not p and self.draw(st.integers(0, 9)) == 0):
                args = {"fmi2SetFMUstate": (None,),
                        "fmi2SerializedFMUstateSize": (None, byref(c_size_t())),
                        "fmi2SerializeFMUstate": (None, ctypes.create_string_buffer(8), 8),
                        "fmi2FreeFMUstate": (byref(c_void_p()),)}[fname]
                s = r.call(fname, *args)
                allowed = {OK} if fname == "fmi2FreeFMUstate" else {ERROR}
                self.check(u, fname, s, allowed, n, legal)
                return
            if p and mine_pool:
                i = self.draw(st.sampled_from(mine_pool))
            else:
                i = self.draw(st.integers(0, len(self.states) - 1))
            slot, meta = self.states[i]
            mine = meta[0] == name
            if fname == "fmi2SetFMUstate":
                s = r.call(fname, slot)
                allowed = {OK} if mine else {ERROR}
                if s == OK:
                    u.restore(meta)
                self.check(u, fname, s, allowed, n, legal, after=u.state)
            elif fname == "fmi2FreeFMUstate":
                s = r.call(fname, byref(slot))
                assert s == OK and slot.value is None
                self.states.pop(i)
                self.check(u, fname, s, {OK}, n, legal)
            else:
                s, blob = r.serialize(slot)
                allowed = {OK} if mine else {ERROR}
                if s == OK:
                    self.blobs.append((blob, meta))
                self.check(u, fname, s, allowed, n, legal)
            return
        if fname == "fmi2DeSerializeFMUstate":
            if not self.blobs:
                blob, meta = b"QFMUSTAT", None
            else:
                blob, meta = self.blobs[self.draw(st.integers(0, len(self.blobs) - 1))]
            damage = None if p else self.draw(st.sampled_from([None, None, "cut", "flip"]))
            if damage == "cut":
                blob = blob[: self.draw(st.integers(0, max(len(blob) - 1, 0)))]
            elif damage == "flip" and blob:
                i = self.draw(st.integers(0, len(blob) - 1))
                blob = blob[:i] + bytes([blob[i] ^ 0x10]) + blob[i + 1:]
            s, st_ = r.deserialize(blob)
            if meta is not None and meta[0] == name and damage is None:
                allowed = {OK}
            if s == OK:
                self.states.append([st_, meta])
            self.check(u, fname, s, allowed, n, legal)
            return
        if fname in UNSUPPORTED or fname == "fmi2CancelStep":
            s = valid_call(r, fname, b"")
            self.check(u, fname, s, {ERROR}, n, legal, keep_state=True)
            return
        if fname.endswith("Status"):
            kind = self.draw(st.sampled_from(KINDS))
            null = self.draw(st.integers(0, 5)) == 0
            out = {"fmi2GetStatus": c_int, "fmi2GetRealStatus": c_double,
                   "fmi2GetIntegerStatus": c_int, "fmi2GetBooleanStatus": c_int,
                   "fmi2GetStringStatus": c_char_p}[fname]()
            s = r.call(fname, kind, None if null else byref(out))
            if legal and not null:
                provided = ((fname == "fmi2GetRealStatus" and kind == F.LAST_SUCCESSFUL_TIME)
                            or (fname == "fmi2GetBooleanStatus" and kind == F.TERMINATED))
                allowed = {OK} if provided else {DISCARD}
                if s == OK and fname == "fmi2GetRealStatus":
                    assert out.value == u.time
            self.check(u, fname, s, allowed, n, legal)
            return
        raise AssertionError(f"no random call for {fname}")

    def check(self, u, fname, s, allowed, n, legal, after=None, keep_state=False):
        """The status is one the standard allows; an error says why; the state follows."""
        self.calls += 1
        assert s in allowed, (f"{u.name}.{fname} in state {u.state} returned "
                              f"{F.STATUS_NAMES[s]}, allowed {sorted(allowed)}: "
                              f"{u.raw.errors(n)}")
        if s == ERROR:
            why = new_error(u.raw, n)
            if not legal:
                assert "illegal call sequence" in why or "synchronously" in why, why
            elif not keep_state:
                assert "illegal call sequence" not in why, why
                u.state = ERR
        elif s == OK and after is not None:
            u.state = after


def test_random_call_sequences_across_the_three_fmus(libs):
    """At least 10,000 calls in random order with random arguments, on one instance of
    each FMU (freed and instantiated again now and then), with FMU states passed between
    them: after every call the status is one the standard allows in the state the oracle
    tracks, every fmi2Error has a log line (an illegal call sequence when the state
    forbids the call), every fmi2OK GetReal is finite, and the process is alive."""
    total = []

    @settings(max_examples=110, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(data=st.data())
    def run(data):
        rnd = Random(libs, data)
        try:
            for _ in range(100):
                rnd.call()
        finally:
            total.append(rnd.calls)
            rnd.close()

    run()
    assert sum(total) >= 10_000, sum(total)
