"""One behaviour, two front ends: the same request through ``eom`` (the command line) and
through ``Model`` (Python) must be refused with the same reason, or give the same
numbers to the last bit — both translate their arguments into the same library request
types (``optimize::Request``, ``analysis::request::TimeRequest``, ``ScanSpec::DEFAULT``).

The ``eom`` binary is built by cargo into the repository's target directory (a no-op
where ``cargo test --workspace`` already built it, as ``.ci/run`` does first)."""

import json
import math
import os
import shutil
import subprocess

import pytest

import eom

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FRICTION = os.path.join(ROOT, "tests", "models", "self_excited_friction.eom")
FRICTION_P = os.path.join(ROOT, "tests", "models", "self_excited_friction.toml")
QUARTER = os.path.join(ROOT, "docs", "tutorial", "quarter_car.eom")
QUARTER_P = os.path.join(ROOT, "docs", "tutorial", "quarter_car.toml")


@pytest.fixture(scope="module")
def cli():
    """The path of the ``eom`` binary, built from this checkout."""
    if shutil.which("cargo") is None:
        pytest.skip("cargo is not on PATH: the command line cannot be built here")
    subprocess.run(["cargo", "build", "-q", "-p", "cli", "--bin", "eom"], cwd=ROOT, check=True)
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "debug", "eom")


def run(cli, *args):
    return subprocess.run([cli, *args], capture_output=True, text=True, cwd=ROOT)


def refusal(cli, *args):
    """The command line's reason for refusing, without the ``eom: error:`` prefix."""
    o = run(cli, *args)
    assert o.returncode == 2, (o.returncode, o.stdout, o.stderr)
    line = o.stderr.strip().splitlines()[-1]
    assert line.startswith("eom: error: "), line
    return line[len("eom: error: "):]


def test_a_variable_the_linear_scan_cannot_see_is_refused_by_both(cli):
    why = refusal(cli, "optimize", FRICTION, "--params", FRICTION_P, "--vars", "F_c=0.1:2", "--no-plot")
    assert "--vars F_c: `F_c` enters none of the model's matrices" in why
    m = eom.Model.load(FRICTION)
    with pytest.raises(ValueError) as e:
        m.optimize(FRICTION_P, "F_c=0.1:2", starts=1, iters=1)
    assert "optimization variables F_c: `F_c` enters none of the model's matrices" in str(e.value)
    # The rest of the reason is one text: the library's.
    assert why.split(": ", 1)[1] == str(e.value).split(": ", 1)[1]


def test_an_optimum_and_its_active_bound_are_the_same_through_both(cli):
    args = ["--vmin", "0", "--vmax", "40", "--step", "2", "--starts", "2", "--iters", "10"]
    o = run(cli, "optimize", FRICTION, "--params", FRICTION_P, "--vars", "F_c=0.1:2", "--amplitude", "0.01", "--of", "x",
            *args, "--no-plot", "--format", "json")
    assert o.returncode == 0, o.stderr
    r = json.loads(o.stdout)["result"]
    py = eom.Model.load(FRICTION).optimize(FRICTION_P, "F_c=0.1:2", v_min=0.0, v_max=40.0, step=2.0, starts=2, iters=10,
                                            amplitude=0.01, of="x")
    assert r["optimum_speed"] == py.optimum_speed and r["base_speed"] == py.base_speed
    [var] = r["design"]
    assert var["at_bound"] == "upper" and py.design[0].at_bound == eom.Bound.UPPER
    assert var["optimum"] == py.design[0].optimum


def test_a_duration_that_is_not_whole_steps_is_refused_by_both_with_one_reason(cli):
    for duration, dt in [("2.6", "1"), ("0.4", "1")]:
        why = refusal(cli, "time", QUARTER, "--params", QUARTER_P, "--duration", duration, "--dt", dt)
        with pytest.raises(ValueError) as e:
            eom.Model.load(QUARTER).time(QUARTER_P, duration=float(duration), dt=float(dt))
        assert why == str(e.value)


def test_a_time_response_is_the_same_through_both(cli):
    o = run(cli, "time", QUARTER, "--params", QUARTER_P, "--duration", "0.05", "--dt", "0.005", "--format", "json")
    assert o.returncode == 0, o.stderr
    r = json.loads(o.stdout)["result"]
    py = eom.Model.load(QUARTER).time(QUARTER_P, duration=0.05, dt=0.005)
    assert r["t"] == py.t.tolist()
    assert r["q"] == py.q.T.tolist()


def test_the_default_scan_is_the_same_through_both(cli):
    o = run(cli, "stability", FRICTION, "--params", FRICTION_P, "--no-plot", "--format", "json")
    assert o.returncode == 0, o.stderr
    r = json.loads(o.stdout)["result"]
    py = eom.Model.load(FRICTION).stability(FRICTION_P)
    assert (r["v_min"], r["v_max"]) == (eom.SCAN_DEFAULTS.v_min, eom.SCAN_DEFAULTS.v_max)
    assert r["sweep"]["speeds"] == py.speeds.tolist()
    assert [c["speed"] for c in r["crossings"]] == [c.speed for c in py.crossings]
    assert all(math.isfinite(c.speed) for c in py.crossings)


def test_an_onset_at_an_amplitude_takes_the_tables_there_in_both(cli):
    wheelset = os.path.join(ROOT, "tests", "models", "hunting_wheelset.eom")
    params = os.path.join(ROOT, "tests", "models", "hunting_wheelset.toml")
    scan = ["--vmin", "5", "--vmax", "150", "--step", "2.5"]
    o = run(cli, "optimize", wheelset, "--params", params, "--amplitude", "0.004", "--of", "y", "--vars", "k_y=2e5:5e6",
            "--starts", "1", "--iters", "1", *scan, "--no-plot", "--format", "json")
    assert o.returncode == 0, o.stderr
    py = eom.Model.load(wheelset).optimize(params, "k_y=2e5:5e6", v_min=5.0, v_max=150.0, step=2.5, starts=1, iters=1,
                                           amplitude=0.004, of="y")
    assert json.loads(o.stdout)["result"]["base_speed"] == py.base_speed
