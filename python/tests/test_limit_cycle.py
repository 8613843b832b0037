"""Limit cycles from Python against a closed form: a single wheelset whose conicity is a
table of its lateral amplitude. Harmonically linearised at amplitude A it is the linear
wheelset at lambda(A), so each limit cycle's speed is its critical speed at that
conicity, from Routh-Hurwitz on the characteristic quartic (written here again, from the
equations, not from the Rust test)."""

import math
import os

import pytest

import eom

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
MODEL = os.path.join(ROOT, "tests", "models", "hunting_wheelset.eom")
PARAMS = os.path.join(ROOT, "tests", "models", "hunting_wheelset.toml")


def critical_speed(p, lam):
    """(m s^2 + c1 s + ky)(J s^2 + c2 s + kpsi) + 4 f11 f22 a0 lam / r0 with c1 = 2 f22/V,
    c2 = 2 f11 a0^2/V: the Hurwitz determinant a3 a2 a1 - a4 a1^2 - a3^2 a0 vanishes at
    the critical speed; solved here by bisection in V (no closed form reused)."""

    def hurwitz(v):
        c1, c2 = 2 * p["f22"] / v, 2 * p["f11"] * p["a0"] ** 2 / v
        a4 = p["m"] * p["J"]
        a3 = p["m"] * c2 + p["J"] * c1
        a2 = p["m"] * p["k_psi"] + c1 * c2 + p["k_y"] * p["J"]
        a1 = c1 * p["k_psi"] + c2 * p["k_y"]
        a0 = p["k_y"] * p["k_psi"] + 4 * p["f11"] * p["f22"] * p["a0"] * lam / p["r0"]
        return a3 * a2 * a1 - a4 * a1 * a1 - a3 * a3 * a0

    lo, hi = 1.0, 1000.0
    assert hurwitz(lo) > 0 > hurwitz(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if hurwitz(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def wheelset():
    return eom.Model.load(MODEL)


def test_the_limit_cycles_are_the_routh_hurwitz_speeds(wheelset):
    laws = wheelset.laws(PARAMS)
    assert list(laws) == ["lambda"] and laws["lambda"][0] == "y"
    table = dict(laws["lambda"][1])
    p = dict(zip(wheelset.param_names, wheelset.params(PARAMS)))
    assert p["lambda"] == table[0.0], "the value at rest"
    amps = [0.002, 0.004, 0.006, 0.008]
    d = wheelset.limit_cycles(PARAMS, amps, v_min=5, v_max=150, step=2.5)
    assert d.of == "y" and len(d.cycles) == 4 and d.unresolved == []
    for c in d.cycles:
        exact = critical_speed(p, table[c.amplitude])
        assert c.speed == pytest.approx(exact, rel=1e-9), (c, exact)
    assert [c.stable for c in d.cycles] == [False, False, True, True]
    assert d.linear_critical == pytest.approx(critical_speed(p, table[0.0]), rel=1e-9)
    assert d.nonlinear_critical.amplitude == 0.004
    assert all(c.laws_in_mode == {} for c in d.cycles), "a law of the reference is not solved with the mode"
    # In the yaw: each cycle is the Routh-Hurwitz speed at the table's value at y's amplitude in its mode.
    points = sorted(table.items())
    for c in wheelset.limit_cycles(PARAMS, [0.002, 0.004], of="psi", v_min=5, v_max=150, step=2.5).cycles:
        x, lam = c.laws_in_mode["lambda"]
        k = next(i for i in range(1, len(points)) if points[i][0] >= x)
        (a0, v0), (a1, v1) = points[k - 1], points[k]
        assert lam == pytest.approx(v0 + (v1 - v0) * (x - a0) / (a1 - a0), rel=1e-9)
        assert c.speed == pytest.approx(critical_speed(p, lam), rel=1e-9)


def test_laws_can_be_given_in_python_and_misuse_is_named(wheelset):
    p = wheelset.params(PARAMS)
    flat = {"lambda": ("y", [(0.0, 0.2), (0.01, 0.2)])}
    d = wheelset.limit_cycles(p, [0.001, 0.005], laws=flat, v_min=5, v_max=150, step=2.5)
    p2 = dict(zip(wheelset.param_names, p))
    for c in d.cycles:
        assert c.speed == pytest.approx(critical_speed(p2, 0.2), rel=1e-9)
    with pytest.raises(ValueError, match="increase strictly"):
        wheelset.limit_cycles(p, [0.001], laws={"lambda": ("y", [(0.01, 0.2), (0.0, 0.2)])})
    with pytest.raises(ValueError, match="nothing depends on amplitude"):
        wheelset.limit_cycles(p, [0.001], of="y")
    # Stated in the yaw, the law of y is solved with each mode.
    for c in wheelset.limit_cycles(p, [0.001, 0.003], of="psi", laws=flat, v_min=5, v_max=150, step=2.5).cycles:
        assert c.speed == pytest.approx(critical_speed(p2, 0.2), rel=1e-9)
        assert c.laws_in_mode["lambda"][1] == pytest.approx(0.2, rel=1e-12)
    with pytest.raises(Exception, match="nope"):
        wheelset.limit_cycles(p, [0.001], laws={"lambda": ("nope", [(0.0, 0.2), (0.01, 0.2)])})


def test_optimize_raises_the_nonlinear_critical_speed(wheelset):
    o = wheelset.optimize(PARAMS, ["k_y=2e5:5e6"], amplitudes=[0.002, 0.004, 0.006, 0.008], v_min=5, v_max=150, step=2.5, starts=2, iters=30)
    p = dict(zip(wheelset.param_names, wheelset.params(PARAMS)))
    p["k_y"] = o.params[wheelset.param_names.index("k_y")]
    table = dict(wheelset.laws(PARAMS)["lambda"][1])
    lowest = min(critical_speed(p, table[a]) for a in [0.002, 0.004, 0.006, 0.008])
    assert o.optimum_speed == pytest.approx(lowest, rel=1e-9)
    assert o.optimum_speed > o.base_speed
    with pytest.raises(ValueError, match="table of the amplitude"):
        wheelset.optimize(PARAMS, ["lambda=0.1:0.2"], amplitudes=[0.002, 0.004], v_min=5, v_max=150, step=2.5)
