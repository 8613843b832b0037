"""Friction elements from Python against closed forms: the describing function of one
mass on a spring with friction, X = (F0/k)*sqrt(1 - (4F/(pi*F0))**2)/|1 - r**2|, and the
time response's steady amplitude against Den Hartog's exact one (Trans. ASME 53, 1931)."""

import math
import os

import numpy as np
import pytest

import eom

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
MODEL = os.path.join(ROOT, "tests", "models", "coulomb_oscillator.eom")
P = {"m": 1.5, "k": 600.0, "F_c": 30.0}
WN = math.sqrt(600.0 / 1.5)


@pytest.fixture(scope="module")
def osc():
    return eom.Model.load(MODEL)


def test_the_friction_elements_are_the_models(osc):
    f = osc.friction(P)
    assert f.labels == ["x"] and f.magnitude.tolist() == [30.0]
    assert f.dq.shape == (1, 1) and f.dq[0, 0] == 1.0 and f.du.shape == (1, 1)
    with pytest.raises(ValueError, match="never negative"):
        osc.friction({**P, "F_c": -1.0})


def test_the_describing_function_is_its_closed_form_and_sticks_below_the_threshold(osc):
    r = np.array([0.3, 0.8, 1.6, 2.5])
    d = osc.describing_frf(P, "f", 100.0, "x", r * WN / (2 * math.pi))
    x = np.abs(d.h[0]) * 100.0
    want = 100.0 / 600.0 * math.sqrt(1 - (4 * 30.0 / (math.pi * 100.0)) ** 2) / np.abs(1 - r**2)
    np.testing.assert_allclose(x, want, rtol=1e-9)
    assert d.slipping.all() and d.labels == ["x"]
    np.testing.assert_allclose(d.relative_amplitude[0], want, rtol=1e-9)
    stuck = osc.describing_frf(P, "f", 35.0, "x", [1.0])
    assert not stuck.slipping[0, 0] and abs(stuck.h[0, 0]) < 1e-15
    with pytest.raises(ValueError, match="positive, finite frequencies"):
        osc.describing_frf(P, "f", 100.0, "x", [0.0])


def test_the_time_response_reaches_den_hartogs_amplitude(osc):
    r, f0, f, k = 1.6, 100.0, 30.0, 600.0
    period = 2 * math.pi / (r * WN)
    res = osc.time(P, signal="sine", input="f", amplitude=f0, frequency=1 / period, duration=120 * period, dt=period / 1000)
    last = np.abs(res.q[-1000:, 0]).max()
    u = math.tan(math.pi / (2 * r)) / r
    exact = f0 / k * math.sqrt((1 / (1 - r * r)) ** 2 - (f / f0 * u) ** 2)
    assert abs(last - exact) < 1e-4 * exact, (last, exact)


def test_the_fmu_simulates_friction_in_co_simulation(osc, tmp_path):
    """FMPy drives the oscillator's FMU (Co-Simulation only: Model Exchange is not offered
    for friction) with the sine force; its steady amplitude is Den Hartog's within 0.2 %
    (Moreau's time-stepping is first order; measured 0.015 % at 2000 steps a period)."""
    fmpy = pytest.importorskip("fmpy")
    from fmpy import read_model_description, simulate_fmu
    from fmpy.validation import validate_fmu

    path = str(tmp_path / "osc.fmu")
    osc.export_fmu(path, osc.params(P))
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.modelExchange is None and md.coSimulation is not None
    r, f0, f, k = 1.6, 100.0, 30.0, 600.0
    omega = r * WN
    period = 2 * math.pi / omega
    comm = period / 2000
    t = np.arange(0.0, 60 * period, comm)
    signal = np.zeros(len(t), dtype=[("time", float), ("f", float)])
    signal["time"] = t
    signal["f"] = f0 * np.sin(omega * t)
    res = simulate_fmu(path, fmi_type="CoSimulation", stop_time=t[-1], output_interval=comm, input=signal, output=["x"])
    last = np.abs(res["x"][res["time"] > t[-1] - period]).max()
    u = math.tan(math.pi / (2 * r)) / r
    exact = f0 / k * math.sqrt((1 / (1 - r * r)) ** 2 - (f / f0 * u) ** 2)
    assert abs(last - exact) < 2e-3 * exact, f"FMU {last}, Den Hartog {exact}: {abs(last / exact - 1):.2%}"


def test_the_track_response_linearises_friction_as_eom_track_does():
    car = eom.Model.load(os.path.join(ROOT, "freightcar", "models", "freight_car_13dof_friction.eom"))
    p = car.params(os.path.join(ROOT, "freightcar", "data", "friction_loaded_100t.toml"))
    wheels = "z1@0:left,z2@0:right,z3@a:left,z4@a:right,z5@l:left,z6@l:right,z7@l+a:left,z8@l+a:right"
    with_friction = car.track(p, wheels)
    # The same set with the friction at zero: the undamped wedges' response, larger.
    without = car.track({**dict(zip(car.param_names, p)), **{n: 0.0 for n in ["F_vf", "F_va", "F_lf", "F_la", "M_bf", "M_ba", "M_cf", "M_ca"]}}, wheels)
    k = with_friction.outputs.index("acc_centre")
    assert with_friction.rms[k] < without.rms[k]


def test_stability_at_an_amplitude_is_the_closed_form_onset():
    # One mass with damping c0 - a*V and friction F: an oscillation of amplitude A grows
    # from V* = (c0 + 4F/(pi*wn*A))/a.
    m = eom.Model.load(os.path.join(ROOT, "tests", "models", "self_excited_friction.eom"))
    p = os.path.join(ROOT, "tests", "models", "self_excited_friction.toml")
    q = m.quasi_stability(p, of="x", amplitude=0.01, v_min=0.0, v_max=40.0, step=2.0)
    exact = (4.0 + 4.0 * 0.5 / (math.pi * 20.0 * 0.01)) / 0.5
    assert len(q.bands) == 1 and q.bands[0].to is None and q.unresolved == []
    assert abs(q.bands[0].start / exact - 1.0) < 1e-9
    assert q.growth.shape == q.speeds.shape
    with pytest.raises(KeyError, match="nope"):
        m.quasi_stability(p, of="nope", amplitude=0.01)
    with pytest.raises(ValueError, match="amplitude"):
        m.quasi_stability(p, of="x", amplitude=-1.0)


def test_optimize_at_an_amplitude_takes_the_friction_as_a_design_variable():
    m = eom.Model.load(os.path.join(ROOT, "tests", "models", "self_excited_friction.eom"))
    p = os.path.join(ROOT, "tests", "models", "self_excited_friction.toml")
    o = m.optimize(p, "F_c=0.1:2", v_min=0.0, v_max=40.0, step=2.0, starts=2, iters=10, amplitude=0.01, of="x")
    # V* = (c0 + 4F/(pi*wn*A))/a grows with F: the optimum is F at its upper bound.
    assert abs(o.optimum_speed / ((4.0 + 4.0 * 2.0 / (math.pi * 20.0 * 0.01)) / 0.5) - 1.0) < 1e-6
    with pytest.raises(ValueError, match="go together"):
        m.optimize(p, "F_c=0.1:2", amplitude=0.01)
