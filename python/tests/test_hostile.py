"""The Python findings of issue 33: misused arguments are named errors, not a traceback
from deep inside (each of these raised AttributeError, a misleading message or
"'int' object is not iterable" before its fix)."""

import math
import os

import pytest

import eom

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
OSC = os.path.join(ROOT, "tests", "models", "coulomb_oscillator.eom")
P = {"m": 1.5, "k": 600.0, "F_c": 30.0}


@pytest.fixture(scope="module")
def osc():
    return eom.Model.load(OSC)


def test_an_initial_displacement_is_a_mapping_of_finite_values(osc):
    with pytest.raises(TypeError, match="initial is a mapping of coordinate names"):
        osc.time(P, signal="free", initial=[1.0], duration=0.01)
    with pytest.raises(ValueError, match="the initial displacement of `x` is NaN: give a finite number"):
        osc.time(P, signal="free", initial={"x": math.nan}, duration=0.01)
    r = osc.time(P, signal="free", initial={"x": 0.01}, duration=0.01)
    assert r.q[0, 0] == 0.01


def test_a_parameter_set_is_keyed_by_names(osc):
    with pytest.raises(TypeError, match="maps parameter names \\(strings\\) to values; got the key 0 \\(int\\)"):
        osc.matrices({0: 1.0})


def test_records_come_back_with_named_fields_and_enumerations(osc):
    m = osc.modes(P)[0]
    assert isinstance(m.eigenvalue, complex) and m.label
    wheelset = eom.Model.load(os.path.join(ROOT, "tests", "models", "hunting_wheelset.eom"))
    params = os.path.join(ROOT, "tests", "models", "hunting_wheelset.toml")
    d = wheelset.limit_cycles(params, [0.002, 0.004], v_max=150.0, step=2.5)
    assert d.of == "y" and all(isinstance(c.kind, eom.CycleKind) for c in d.cycles)
    assert d.cycles[0].kind == "onset"  # a str-valued enumeration: it equals the word the tools print
    q = wheelset.quasi_stability(params, "y", 0.004, v_max=150.0)
    assert q.bands and abs(q.bands[0].start - d.cycles[-1].speed) < 1e-6 * q.bands[0].start


def test_a_nan_amplitude_is_a_named_error_not_a_panic():
    wheelset = eom.Model.load(os.path.join(ROOT, "tests", "models", "hunting_wheelset.eom"))
    params = os.path.join(ROOT, "tests", "models", "hunting_wheelset.toml")
    for a in [math.nan, math.inf, -1.0, 0.0]:
        with pytest.raises(ValueError, match="the amplitude must be finite and > 0"):
            wheelset.quasi_stability(params, "y", a)
