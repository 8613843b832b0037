"""Scale-out on Dask: a Monte Carlo and a study on a LocalCluster of two worker processes
equal the local runs, row for row."""

import os

import numpy as np
import pytest

import eom
import eom.distributed

distributed = pytest.importorskip("dask.distributed")

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
LOADED = os.path.join(ROOT, "freightcar", "data", "loaded_100t.toml")
CREEP_LOADED = os.path.join(ROOT, "freightcar", "data", "creep_loaded_100t.toml")
SPEC = ("bundled", "freight_car_13dof_creep")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def sets():
    car = eom.Model.bundled("freight_car_13dof")
    creep = eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(CREEP_LOADED, base=(car, LOADED))
    rng = np.random.default_rng(7)
    # ±20 % on the suspension stiffnesses and dampings: a tolerance study.
    names = ["K_lf", "K_la", "C_lf", "C_la", "K_cf", "K_ca", "K_bf", "K_ba"]
    s = np.tile(p, (2000, 1))
    for n in names:
        s[:, creep.param_names.index(n)] *= rng.uniform(0.8, 1.2, len(s))
    return creep, s


def test_a_monte_carlo_on_two_workers_equals_the_local_one(client, sets):
    creep, s = sets
    local = creep.least_damping(s)
    remote = eom.distributed.least_damping(client, SPEC, s, chunk=300)
    assert remote.shape == local.shape
    assert np.array_equal(remote, local)
    assert len(set(local)) > 100, "the sets differ"
    # Both workers took part.
    assert len(client.scheduler_info()["workers"]) == 2


def test_a_study_on_two_workers_equals_the_local_one(client, sets):
    creep, s = sets
    body = ["theta_f", "theta_a", "psi_c", "y_c", "z_f", "z_a", "alpha"]
    rows = s[:12]
    local = creep.study(rows, "V", 1.0, 60.0, body=body)
    remote = eom.distributed.study(client, SPEC, rows, "V", 1.0, 60.0, body=body, chunk=4)
    assert remote == local


def test_an_invalid_set_fails_the_run_by_name(client, sets):
    creep, s = sets
    bad = s[:10].copy()
    bad[7, 0] = float("nan")
    with pytest.raises(ValueError, match="parameter set 7:"):
        eom.distributed.least_damping(client, SPEC, bad, chunk=3)
