"""Everything `eom` computes, from Python, each against a reference the package did not
compute: numpy's own linear algebra on the matrices, differences of the matrices, a
closed-form deflection, the published benchmark bicycle, the class scaling of the FRA
spectra, and the exported files."""

import os

import numpy as np
import pytest

import eom

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
QC = os.path.join(ROOT, "docs", "tutorial", "quarter_car.eom")
QP = os.path.join(ROOT, "docs", "tutorial", "quarter_car.toml")
BIKE = os.path.join(ROOT, "tests", "models", "benchmark_bicycle.eom")
BIKE_P = os.path.join(ROOT, "tests", "models", "benchmark_bicycle.toml")
LOADED = os.path.join(ROOT, "freightcar", "data", "loaded_100t.toml")
CREEP_LOADED = os.path.join(ROOT, "freightcar", "data", "creep_loaded_100t.toml")
WHEELS = "z1@0:left,z2@0:right,z3@a:left,z4@a:right,z5@l:left,z6@l:right,z7@l+a:left,z8@l+a:right"


@pytest.fixture(scope="module")
def qc():
    m = eom.Model.load(QC)
    return m, m.params(QP)


def test_results_are_numpy_arrays_made_in_rust(qc):
    m, p = qc
    mats = m.matrices(p)
    for a in (mats.M, mats.K, mats.B0):
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags["C_CONTIGUOUS"]
    assert mats.M.shape == (2, 2) and mats.B0.shape == (2, 1)


def test_static_deflection_is_the_closed_form():
    text = "model hanging {\n param m: kg;\n param k: N/m;\n param g: m/s^2;\n param F0: N;\n coord z: m;\n mass m on z;\n spring k on z;\n load m*g*z;\n load F0 along z;\n}\n"
    m = eom.Model.from_text(text)
    s = m.static({"m": 10.0, "k": 1000.0, "g": 9.81, "F0": 20.0})
    assert s.load[0] == pytest.approx(-98.1 + 20.0, rel=1e-15)
    assert s.deflection[0] == pytest.approx((-98.1 + 20.0) / 1000.0, rel=1e-14)


def test_undamped_modes_are_numpys_generalised_eigenvalues(qc):
    m, p = qc
    u = m.undamped_modes(p)
    mats = m.matrices(p)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(mats.M, mats.K)).real)
    assert np.allclose((2 * np.pi * u.frequency_hz) ** 2, w2, rtol=1e-10)
    # M-normalised shapes.
    for phi in u.shapes:
        assert phi @ mats.M @ phi == pytest.approx(1.0, rel=1e-10)


def test_derivatives_equal_differences_of_the_matrices(qc):
    m, p = qc
    for name in m.param_names:
        k = m.param_names.index(name)
        h = 1e-6 * abs(p[k])
        up, down = p.copy(), p.copy()
        up[k] += h
        down[k] -= h
        d = m.derivative(p, name)
        for field in ("M", "C", "K", "B0", "B1"):
            fd = (getattr(m.matrices(up), field) - getattr(m.matrices(down), field)) / (2 * h)
            assert np.allclose(getattr(d, field), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max(initial=1.0)), (name, field)
    with pytest.raises(KeyError):
        m.derivative(p, "nope")


def test_a_step_settles_at_the_static_solution(qc):
    m, p = qc
    r = m.time(p, amplitude=0.01, duration=20.0, dt=0.002)
    mats = m.matrices(p)
    settled = np.linalg.solve(mats.K, mats.B0[:, 0] * 0.01)
    assert r.q.shape == (len(r.t), 2) and r.t[-1] == pytest.approx(20.0)
    assert np.allclose(r.q[-1], settled, rtol=1e-6, atol=1e-12)
    # Newmark's average acceleration: q₊ − 2q + q₋ = dt²/4·(a₊ + 2a + a₋) at every step.
    dt = 0.002
    lhs = r.q[2:] - 2 * r.q[1:-1] + r.q[:-2]
    rhs = dt * dt / 4 * (r.a[2:] + 2 * r.a[1:-1] + r.a[:-2])
    assert np.max(np.abs(lhs - rhs)) <= 1e-9 * np.max(np.abs(r.q))
    with pytest.raises(ValueError, match="step"):
        m.time(p, signal="ramp")


def test_the_track_response_scales_with_the_class_spectrum():
    car = eom.Model.bundled("freight_car_13dof")
    p = car.params(LOADED)
    c1, c6 = car.track(p, WHEELS, 1, 20.0), car.track(p, WHEELS, 6, 20.0)
    assert c1.rms.shape == (9,) and c1.psd.shape == (9, 400)
    # Both FRA spectra of a class are proportional to its A_v (profile and cross-level share
    # Ω_c, Ω_s): class 1 1.2107, class 6 0.0339 cm²·rad/m (../shared/DOMAIN.md gives class 6;
    # class 1 is the commonly quoted table), so every RMS scales by √(A_v1/A_v6).
    assert np.allclose(c1.rms / c6.rms, np.sqrt(1.2107 / 0.0339), rtol=1e-9)
    assert car.output_names[0] == "acc_fore" and np.all(c1.psd >= 0)


def test_stability_defaults_are_the_commands(qc):
    car = eom.Model.bundled("freight_car_13dof")
    creep = eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(CREEP_LOADED, base=(car, LOADED))
    s = creep.stability(p)  # the speed is the model's only parameter in m/s, V; from 1 m/s
    assert s.speeds[0] == 1.0 and s.speeds[-1] == 60.0 and len(s.speeds) == 119
    assert s.bands[0].start == pytest.approx(5.357, abs=1e-3)
    with pytest.raises(ValueError, match="at V = 0"):
        creep.stability(p, v_min=0.0)
    m, qp = qc
    with pytest.raises(ValueError, match="no parameter in m/s"):
        m.stability(qp)


def test_optimize_raises_the_bicycles_capsize_speed():
    bike = eom.Model.load(BIKE)
    p = bike.params(BIKE_P)
    o = bike.optimize(p, ["K2_dd=1.5:4", "C1_dd=1:3"], speed="v", v_min=0.0, v_max=10.0, step=0.25, starts=2, iters=10)
    # Meijaard et al. (2007): the base design's capsize speed, 6.02426201538837 m/s.
    assert o.base_speed == pytest.approx(6.02426201538837, rel=1e-9)
    assert o.optimum_speed is None or o.optimum_speed > o.base_speed
    assert [d[0] for d in o.design] == ["K2_dd", "C1_dd"] and all(d[1] <= d[4] <= d[2] for d in o.design)
    assert o.params.shape == p.shape


def test_export_writes_rust_c_and_fmu_and_refuses_a_bundled_kernel(tmp_path, qc):
    m, p = qc
    files = m.export_rust(tmp_path / "qc.rs")
    assert len(files) == 2 and open(files[0]).read().startswith("// @generated by eom")
    c = m.export_c(tmp_path / "c", p)
    header = open(next(f for f in c if f.endswith(".h"))).read()
    line = next(x for x in header.splitlines() if "QUARTER_CAR_DEFAULTS[" in x)
    values = [float(v) for v in line[line.index("{") + 1 : line.index("}")].split(", ")]
    assert values == list(p)
    fmu = m.export_fmu(tmp_path / "qc.fmu", p)
    assert os.path.getsize(fmu) > 1000
    with pytest.raises(ValueError, match="carries no model text"):
        eom.Model.bundled("two_mass_chain").export_c(tmp_path / "x")
    bad = p.copy()
    bad[0] = -1.0
    with pytest.raises(ValueError):
        m.export_c(tmp_path / "y", bad)
