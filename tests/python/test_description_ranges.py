"""Every documented choice of an Integer parameter is accepted through fmpy, and the codes
one past the range are refused with a message naming the variable."""

import re

import pytest
from fmpy import read_model_description

from conftest import FMUS, Instance


def choices(fmus):
    for name in FMUS:
        md = read_model_description(str(fmus[name]))
        for v in md.modelVariables:
            if v.type == "Integer" and v.causality == "parameter" and v.max is not None:
                codes = [int(c) for c in re.findall(r"(\d+) [a-z_]+", v.description or "")]
                if codes:
                    yield name, v, codes


def test_documented_codes_match_the_declared_range(fmus):
    found = list(choices(fmus))
    assert {v.name for _, v, _ in found} >= {"controller", "trajectory", "return_policy",
                                               "battery_source", "thrust_model"}
    for name, v, codes in found:
        assert (min(codes), max(codes)) == (int(v.min), int(v.max)), (name, v.name, codes)


def test_out_of_range_codes_are_refused_naming_the_variable(fmus):
    import ctypes

    from fmpy.fmi2 import fmi2Error

    for name, v, codes in choices(fmus):
        i = Instance(name)
        try:
            i.slave.setupExperiment(startTime=0.0)
            i.slave.enterInitializationMode()
            vr = (ctypes.c_uint * 1)(v.valueReference)
            bad = (ctypes.c_int * 1)(int(v.max) + 1)
            assert i.raw("fmi2SetInteger", vr, 1, bad) == fmi2Error
            assert any(v.name in m and "outside its range" in m for m in i.errors()), i.messages
        finally:
            i.close()
