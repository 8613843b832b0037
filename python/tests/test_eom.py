"""The Python package against references it did not compute: the published benchmark
bicycle (Meijaard et al. 2007), the run-time compilation of the same model text, the
kernel's own rules for bad parameter sets, and identities of the analyses."""

import os

import numpy as np
import pytest

import eom

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CAR = os.path.join(ROOT, "model_spec", "models", "freight_car_13dof.eom")
LOADED = os.path.join(ROOT, "freightcar", "data", "loaded_100t.toml")
CREEP_LOADED = os.path.join(ROOT, "freightcar", "data", "creep_loaded_100t.toml")
BIKE = os.path.join(ROOT, "tests", "models", "benchmark_bicycle.eom")
BIKE_P = os.path.join(ROOT, "tests", "models", "benchmark_bicycle.toml")
BODY = ["theta_f", "theta_a", "psi_c", "y_c", "z_f", "z_a", "alpha"]


@pytest.fixture(scope="module")
def car():
    return eom.Model.bundled("freight_car_13dof")


@pytest.fixture(scope="module")
def loaded(car):
    return car.params(LOADED)


def test_bundled_models_and_their_names(car):
    assert "freight_car_13dof" in eom.bundled_names() and len(eom.bundled_names()) == 6
    assert car.name == "freight_car_13dof"
    assert car.coord_names[:2] == ["y_sf", "y_sa"] and car.coord_names[-1] == "alpha"
    assert len(car.param_names) == 49 and car.param_units[0] == "kg"
    assert car.output_names[0] == "acc_fore"
    with pytest.raises(KeyError, match="the bundled ones are"):
        eom.Model.bundled("no_such_car")


def test_a_model_compiled_at_run_time_equals_the_bundled_kernel(car, loaded):
    rt = eom.Model.load(CAR)
    a, b = rt.matrices(loaded), car.matrices(loaded)
    for name in ("M", "C", "K", "B0", "B1"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert b.M.shape == (13, 13) and b.B0.shape == (13, 24)
    assert np.array_equal(b.M, b.M.T) and np.all(np.linalg.eigvalsh(b.M) > 0)


def test_parameters_from_a_dict_a_file_and_an_array(car, loaded):
    as_dict = dict(zip(car.param_names, loaded))
    assert np.array_equal(car.params(as_dict), loaded)
    assert np.array_equal(car.params(list(loaded)), loaded)
    bad = dict(as_dict, K_lff=1.0)
    with pytest.raises(KeyError, match="did you mean 'K_lf'"):
        car.params(bad)
    del as_dict["m_c"]
    with pytest.raises(KeyError, match="missing parameters: m_c"):
        car.params(as_dict)
    with pytest.raises(ValueError, match="takes 49 parameter values"):
        car.params([1.0, 2.0])


def test_a_bad_parameter_set_is_the_kernels_named_error(car, loaded):
    assert car.validate(loaded) is None
    p = loaded.copy()
    p[car.param_names.index("m_c")] = -1.0
    reason = car.validate(p)
    assert reason is not None and "relation" in reason
    with pytest.raises(ValueError, match="relation"):
        car.matrices(p)
    p = loaded.copy()
    p[0] = float("nan")
    with pytest.raises(ValueError, match="not finite"):
        car.modes(p)


def test_a_malformed_model_is_a_located_error(tmp_path):
    path = tmp_path / "bad.eom"
    path.write_text("model bad {\n    param m: kg;\n    coord x: m;\n    mass m on y;\n}\n")
    with pytest.raises(ValueError, match=r"bad\.eom:4:15"):
        eom.Model.load(path)


def test_modes_and_frequency_response(car, loaded):
    modes = car.modes(loaded)
    # Every root that moves is an eigenvalue of the state matrix that numpy (LAPACK)
    # computes from the matrices on its own.
    m = car.matrices(loaded)
    n = m.M.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m.M, m.K), -np.linalg.solve(m.M, m.C)]])
    lam = np.linalg.eigvals(a)
    moving = [md for md in modes if abs(md.eigenvalue) > 1e-6]
    assert len(moving) >= 11
    for md in moving:
        assert np.min(np.abs(lam - md.eigenvalue)) <= 1e-8 * abs(md.eigenvalue), md
        assert md.frequency_hz == pytest.approx(abs(md.eigenvalue) / (2 * np.pi), rel=1e-12)
    f = [0.5, 1.0, 2.0, 5.0]
    h = car.frf(loaded, ["z1", "z2"], ["z_f", "acc_fore", "defl_fore_left"], f)
    assert h.shape == (3, 2, 4)
    w = 2 * np.pi * np.array(f)
    # acc_fore = der(der(z_f)): −ω² times z_f's response, at every frequency.
    assert np.allclose(h[1], -(w**2) * h[0], rtol=1e-12, atol=0)
    # The deflection's response equals H of z_f + b/2·θ_f minus the mean wheel input.
    b = loaded[car.param_names.index("b")]
    hz = car.frf(loaded, ["z1"], ["z_f", "theta_f"], f)
    assert np.allclose(h[2, 0], hz[0, 0] + b / 2 * hz[1, 0] - 0.5, rtol=1e-12, atol=1e-15)
    for bad in (float("nan"), -1.0):
        with pytest.raises(ValueError, match="frequencies must be finite and not negative"):
            car.frf(loaded, ["z1"], ["z_f"], [1.0, bad])


def test_the_benchmark_bicycles_published_weave_and_capsize_speeds():
    bike = eom.Model.load(BIKE)
    p = bike.params(BIKE_P)
    s = bike.stability(p, "v", 0.0, 10.0, 0.1, 1e-9)
    onsets = sorted(c.speed for c in s.crossings)
    # Meijaard et al. (2007), Proc. R. Soc. A 463: weave 4.29238253634111, capsize 6.02426201538837 m/s.
    assert onsets[0] == pytest.approx(4.29238253634111, rel=1e-9)
    assert onsets[-1] == pytest.approx(6.02426201538837, rel=1e-9)
    assert s.speeds[0] == 0.0 and len(s.growth) == len(s.speeds)


def test_the_hunting_bands_of_the_creep_car_and_a_study(car):
    creep = eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(CREEP_LOADED, base=(car, LOADED))
    s = creep.stability(p, "V", 1.0, 60.0, 0.5, 0.01, body=BODY)
    assert [b.cls for b in s.bands] == ["body hunting", "body hunting", "truck hunting"]
    assert s.bands[-1].to is None and s.bands[0].start == pytest.approx(5.357, abs=1e-3)
    # A study's set equals the same scan on its own; an invalid set is its reason.
    k = creep.param_names.index("K_cf")
    sets = np.tile(p, (3, 1))
    sets[1, k] *= 4
    sets[2, creep.param_names.index("m_c")] = -1.0
    r = creep.study(sets, "V", 1.0, 60.0, body=BODY)
    assert [(b.start, b.to, b.cls) for b in r[0]] == [(b.start, b.to, b.cls) for b in s.bands]
    alone = creep.stability(sets[1], "V", 1.0, 60.0, 0.5, 0.01, body=BODY)
    assert [(b.start, b.to) for b in r[1]] == [(b.start, b.to) for b in alone.bands]
    assert isinstance(r[2], str) and "relation" in r[2]


def test_least_damping_is_a_monte_carlo_quantity_without_nan(car):
    creep = eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(CREEP_LOADED, base=(car, LOADED))
    z = creep.least_damping(np.tile(p, (5, 1)))
    assert z.shape == (5,) and np.all(z == z[0])
    assert z[0] == pytest.approx(min(m.damping_ratio for m in creep.modes(p) if not m.label.startswith("rigid")), abs=0)
    bad = np.tile(p, (3, 1))
    bad[2, 0] = float("inf")
    with pytest.raises(ValueError, match="parameter set 2"):
        creep.least_damping(bad)


def test_one_name_as_a_string_is_one_name_and_a_name_twice_is_refused(car, loaded):
    f = [0.5, 2.0]
    one = car.frf(loaded, "z1", "z_f", f)
    assert one.shape == (1, 1, 2)
    assert np.array_equal(one, car.frf(loaded, ["z1"], ["z_f"], f))
    with pytest.raises(ValueError, match="inputs: `z1` is given twice"):
        car.frf(loaded, ["z1", "z1"], ["z_f"], f)
    with pytest.raises(ValueError, match="rows: `z_f` is given twice"):
        car.frf(loaded, ["z1"], ["z_f", "z_f"], f)
    creep = eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(CREEP_LOADED, base=(car, LOADED))
    with pytest.raises(ValueError, match="body: `psi_c` is given twice"):
        creep.stability(p, "V", 1.0, 10.0, 0.5, 0.01, body=["psi_c", "psi_c"])
    alone = creep.stability(p, "V", 1.0, 10.0, 0.5, 0.01, body="psi_c")
    listed = creep.stability(p, "V", 1.0, 10.0, 0.5, 0.01, body=["psi_c"])
    assert [(b.start, b.to, b.cls) for b in alone.bands] == [(b.start, b.to, b.cls) for b in listed.bands]
    with pytest.raises(ValueError, match="optimization variables: `K_cf` is given twice"):
        creep.optimize(p, ["K_cf", "K_cf"], "V", 1.0, 10.0, 0.5, starts=1, iters=1)


def test_a_long_time_response_keeps_memory_bounded_by_what_it_keeps():
    """2e5 steps of a 16-mass chain kept one in 1000: the process's peak memory grows by
    far less than the 100 MB the whole history took before (q, q̇, q̈ of every step).
    Measured in a fresh interpreter, so no earlier test's peak hides the growth."""
    import subprocess
    import sys

    code = r'''
import resource, eom
n = 16
lines = ["model chain16 {", "    param m: kg;", "    param k: N/m;", "    param c: N*s/m;", "    input u: m;"]
for i in range(n):
    lines += [f"    coord x{i}: m;", f"    mass m on x{i};"]
lines.append("    spring k, damper c on x0 - u;")
lines += [f"    spring k, damper c on x{i} - x{i - 1};" for i in range(1, n)]
lines.append("}")
chain = eom.Model.from_text("\n".join(lines), "chain16.eom")
p = chain.params({"m": 1.0, "k": 1e4, "c": 5.0})
chain.time(p, duration=0.01, dt=1e-3)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
r = chain.time(p, duration=200.0, dt=1e-3, every=1000)
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(len(r.t), r.t[-1], after - before)
'''
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    kept, last, grown_kb = int(out[0]), float(out[1]), int(out[2])
    assert kept == 201 and last == pytest.approx(200.0)
    assert grown_kb < 20_000, f"peak memory grew by {grown_kb} kB"


def test_every_keeps_the_full_runs_steps():
    chain = eom.Model.load(os.path.join(ROOT, "model_spec", "models", "two_mass_chain.eom"))
    p = chain.params({"m1": 2.0, "m2": 1.0, "k1": 400.0, "k2": 200.0, "c1": 10.0, "c2": 1.0})
    full = chain.time(p, duration=0.1, dt=1e-3)
    kept = chain.time(p, duration=0.1, dt=1e-3, every=7)
    idx = list(range(0, 101, 7)) + [100]
    assert np.array_equal(kept.t, full.t[idx]) and np.array_equal(kept.q, full.q[idx]) and np.array_equal(kept.outputs, full.outputs[idx])
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="every"):
            chain.time(p, every=bad)


def test_a_model_or_parameter_file_is_read_no_further_than_the_limit(car):
    """/dev/zero never ends: a model or parameter file pointed at it is refused after the
    limit, not read until memory runs out (it read ~2 GB before)."""
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    with pytest.raises(ValueError, match="larger than 16 MiB"):
        eom.Model.load("/dev/zero")
    with pytest.raises(ValueError, match="larger than 16 MiB"):
        car.params("/dev/zero")


def test_wrong_shapes_are_named(car, loaded):
    """A frequency given as one number is one frequency; a 2-D array or text is a named
    error (they read "'numpy.float64' object is not iterable" before)."""
    one = car.frf(loaded, "z1", "z_f", np.float64(2.0))
    assert one.shape == (1, 1, 1)
    assert np.array_equal(one, car.frf(loaded, "z1", "z_f", [2.0]))
    for bad in (np.ones((2, 2)), "fast", [[1.0, 2.0]]):
        with pytest.raises(ValueError, match="frequencies are numbers in Hz"):
            car.frf(loaded, "z1", "z_f", bad)
    with pytest.raises(ValueError, match="frequencies are numbers in Hz"):
        car.track(loaded, "z1@0:left", 4, 20.0, np.ones((3, 3)))
    with pytest.raises(ValueError, match="takes 49 parameter values, got shape"):
        car.matrices(np.tile(loaded, (2, 1)))


def test_matrices_many_stacks_each_sets_matrices(car, loaded):
    p = np.asarray(loaded, dtype=float)
    sets = np.tile(p, (4, 1))
    sets[1, car.param_names.index("m_s")] *= 1.5
    stacked = car.matrices_many(sets)
    assert stacked.M.shape == (4, 13, 13) and stacked.B0.shape == (4, 13, 24)
    for i in range(4):
        one = car.matrices(sets[i])
        for name in ("M", "C", "K", "B0", "B1"):
            assert np.array_equal(getattr(stacked, name)[i], getattr(one, name)), (i, name)
            assert getattr(one, name).flags["C_CONTIGUOUS"]
    assert not np.array_equal(stacked.M[0], stacked.M[1])
    bad = sets.copy()
    bad[3, 0] = float("nan")
    with pytest.raises(ValueError, match="parameter set 3"):
        car.matrices_many(bad)
    with pytest.raises(ValueError, match="one per row"):
        car.matrices_many(p)
