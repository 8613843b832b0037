"""The FMI export: `Model.export_fmu` (the code of `eom export fmu`) of the car passes
FMPy's model-description validation, and FMPy's simulation of the dipped-joint run (Model
Exchange with FMPy's Euler, and Co-Simulation with the FMU's own integrator) equals the
Rust time response (`freightcar time`, Newmark average acceleration). Needs cargo on PATH
(the export builds the FMU's binary; run from the repository); skipped without FMPy."""

import json
import math
import os
import subprocess

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import eom  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CAR = os.path.join(ROOT, "model_spec", "models", "freight_car_13dof.eom")
LOADED = os.path.join(ROOT, "freightcar", "data", "loaded_100t.toml")
SPEED, DEPTH, LENGTH, START, DURATION, DT = 10.0, 0.01, 2.0, 0.5, 2.0, 2e-4
# The masters hold an input between their communication points (FMPy applies inputs there):
# a 2e-5 s interval makes that hold 100 times shorter than the dip's 0.2 s.
COMM = 2e-5


def cargo(*args):
    out = subprocess.run(["cargo", *args], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("fmu") / "freight_car_13dof.fmu")
    car = eom.Model.load(CAR)
    car.export_fmu(path, car.params(LOADED))
    return path


@pytest.fixture(scope="module")
def rust():
    text = cargo("run", "-q", "-p", "freightcar", "--", "time", "--no-plot", "--format", "json",
                 "--speed", str(SPEED), "--depth", str(DEPTH), "--length", str(LENGTH), "--duration", str(DURATION), "--dt", str(DT))
    r = json.loads(text)["result"]
    columns = {"t": np.array(r["t"])}
    columns.update({name: np.array(q) for name, q in zip(r["coords"], r["q"])})
    return columns


def dipped_joint_inputs():
    """z1..z8 of the dipped joint on both rails, as freightcar's DippedJoint writes them."""
    car = eom.Model.bundled("freight_car_13dof")
    p = dict(zip(car.param_names, car.params(LOADED)))
    a, l = p["a"], p["l"]
    behind = [0.0, 0.0, a, a, l, l, l + a, l + a]
    t = np.arange(0.0, DURATION + COMM / 2, COMM)
    names = [f"z{i}" for i in range(1, 9)]
    signal = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in names])
    signal["time"] = t
    k = 2 * math.pi / LENGTH
    for n, b in zip(names, behind):
        x = SPEED * (t - START) - b
        on = (x >= 0) & (x < LENGTH)
        signal[n] = np.where(on, -0.5 * DEPTH * (1 - np.cos(k * x)), 0.0)
    return signal


def test_any_model_exports_a_valid_fmu(tmp_path):
    """The language tour (bodies, derived parameters, an acceleration output, loads, a
    component) without start values: valid, its acceleration output left out."""
    path = str(tmp_path / "tour.fmu")
    eom.Model.load(os.path.join(ROOT, "model_spec", "tests", "models", "language_tour.eom")).export_fmu(path)
    assert validate_fmu(path) == []
    names = {v.name for v in read_model_description(path).modelVariables}
    assert {"z_c", "theta_c", "phi", "x_b", "v.z_c", "travel"} <= names
    assert "acc_car" not in names


def test_the_model_description_is_valid(fmu):
    assert validate_fmu(fmu) == []
    md = read_model_description(fmu)
    assert md.fmiVersion == "2.0" and md.modelExchange is not None and md.coSimulation is not None
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    assert len(params) == 49 and all(v.variability == "tunable" for v in params)
    assert len(md.derivatives) == 26


# Model Exchange through FMPy's fixed-step Euler at 2e-6 s; FMPy's CVode runs ahead of its
# communication points (CV_NORMAL) while the inputs change only at them, which delays a
# moving input, so it is not the reference here. Co-Simulation with the FMU's own RK4.
# Measured with a 10 times coarser COMM the differences were 10 times larger: what is left
# is the masters' hold of the input, not the FMU.
@pytest.mark.parametrize("kind, options, tol", [
    ("ModelExchange", dict(solver="Euler", step_size=2e-6), 3e-3),
    ("CoSimulation", dict(), 1e-3),
])
def test_the_dipped_joint_run_equals_the_rust_time_response(fmu, rust, kind, options, tol):
    res = simulate_fmu(fmu, fmi_type=kind, stop_time=DURATION, output_interval=COMM,
                       input=dipped_joint_inputs(), output=["z_f", "z_a", "alpha", "v.z_f"], **options)
    # Both rails dip together: the car bounces and bends, it does not roll.
    for name in ["z_f", "z_a", "alpha"]:
        got = np.interp(rust["t"], res["time"], res[name])
        peak = np.max(np.abs(rust[name]))
        assert peak > 1e-4 * DEPTH, name
        err = np.max(np.abs(got - rust[name]))
        assert err <= tol * peak, f"{kind} {name}: max difference {err:.3e} against a peak of {peak:.3e}"
    # The velocity output is the rate of the coordinate.
    rate = np.gradient(res["z_f"], res["time"])
    assert np.max(np.abs(rate - res["v.z_f"])) <= 0.02 * np.max(np.abs(res["v.z_f"]))


def test_a_tunable_parameter_changes_the_response(fmu):
    base = simulate_fmu(fmu, stop_time=DURATION, step_size=DT, output_interval=DT, input=dipped_joint_inputs(), output=["z_f"], fmi_type="CoSimulation")
    car = eom.Model.bundled("freight_car_13dof")
    k_of = car.params(LOADED)[car.param_names.index("K_of")]
    soft = simulate_fmu(fmu, stop_time=DURATION, step_size=DT, output_interval=DT, input=dipped_joint_inputs(), output=["z_f"], fmi_type="CoSimulation",
                        start_values={"K_of": 0.5 * k_of})
    assert np.max(np.abs(soft["z_f"] - base["z_f"])) > 0.05 * np.max(np.abs(base["z_f"]))


def test_an_invalid_parameter_set_fails_initialisation_by_name(fmu):
    with pytest.raises(Exception, match="fmi2ExitInitializationMode|Error"):
        simulate_fmu(fmu, stop_time=0.01, fmi_type="CoSimulation", start_values={"m_c": -1.0}, input=dipped_joint_inputs())


def test_a_parameter_changed_during_a_run_keeps_the_velocity_continuous(tmp_path):
    """Two masses on a moving base: the damper c1 on x1 − u puts c1 in B1, so with u ≠ 0
    the state s = q̇ − M⁻¹B1·u depends on c1 and m1. Changing either mid-run must keep
    q̇ (FMPy reads it as v.x1) where it was; before, s was kept and v.x1 jumped by
    Δ(c1/m1)·u."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    chain = eom.Model.load(os.path.join(ROOT, "model_spec", "models", "two_mass_chain.eom"))
    p = chain.params({"m1": 2.0, "m2": 1.0, "k1": 400.0, "k2": 200.0, "c1": 10.0, "c2": 1.0})
    path = str(tmp_path / "two_mass_chain.fmu")
    chain.export_fmu(path, p)
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="chain")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr["u"]], [0.05])
        t, h = 0.0, 1e-3
        for _ in range(300):
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
        for name, value in [("c1", 40.0), ("m1", 0.5), ("c1", 5.0)]:
            before = slave.getReal([vr["v.x1"], vr["v.x2"], vr["x1"]])
            slave.setReal([vr[name]], [value])
            after = slave.getReal([vr["v.x1"], vr["v.x2"], vr["x1"]])
            assert after == pytest.approx(before, rel=1e-12, abs=1e-15), (name, before, after)
            # The run goes on from there, smoothly: one short step moves v.x1 by O(h).
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=1e-6)
            t += 1e-6
            assert abs(slave.getReal([vr["v.x1"]])[0] - after[0]) < 1e-3 * (abs(after[0]) + 1e-3), name
    finally:
        slave.terminate()
        slave.freeInstance()


def test_an_fmu_follows_its_amplitude_laws_onto_the_limit_cycle(tmp_path):
    """The wheelset with its conicity table (tests/models/hunting_wheelset.toml) exported
    with its law: FMPy's Co-Simulation from y = 7.8 mm settles on the limit cycle of the
    Rust time response (the same instantaneous law, Newmark) and near the harmonic
    balance's 6 mm at that speed."""
    model = os.path.join(ROOT, "tests", "models", "hunting_wheelset.eom")
    params = os.path.join(ROOT, "tests", "models", "hunting_wheelset.toml")
    ws = eom.Model.load(model)
    d = ws.limit_cycles(params, [0.006], v_min=5, v_max=150, step=2.5)
    (cycle,) = d.cycles
    p = dict(zip(ws.param_names, ws.params(params)))
    p["V"] = cycle.speed
    laws = ws.laws(params)
    path = str(tmp_path / "ws.fmu")
    ws.export_fmu(path, p, laws=laws)
    r = simulate_fmu(path, fmi_type="CoSimulation", start_values={"y": 0.0078}, stop_time=20.0, output_interval=2.5e-4, output=["y"])
    fmu_amp = np.abs(r["y"][r["time"] >= 19.0]).max()
    rust = ws.time(p, signal="free", initial={"y": 0.0078}, laws=laws, duration=20.0, dt=2.5e-4)
    rust_amp = np.abs(rust.q[rust.t >= 19.0, 0]).max()
    assert fmu_amp == pytest.approx(rust_amp, rel=1e-3), (fmu_amp, rust_amp)
    assert fmu_amp == pytest.approx(0.006, rel=0.10)
    # Without the law the FMU is the linear wheelset at rest conicity: no cycle there.
    ws.export_fmu(path, p, laws={})
    r = simulate_fmu(path, fmi_type="CoSimulation", start_values={"y": 0.0078}, stop_time=5.0, output_interval=1e-3, output=["y"])
    assert np.abs(r["y"][r["time"] >= 4.0]).max() < 0.5 * fmu_amp
