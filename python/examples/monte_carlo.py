"""A Monte Carlo tolerance study of the creep car on Dask: N parameter sets with the
suspension stiffnesses and dampings within ±20 %, the least damping ratio of each.

    python python/examples/monte_carlo.py --sets 100000                    # LocalCluster, 2 workers
    python python/examples/monte_carlo.py --sets 1000000 --scheduler tcp://host:8786

Every worker needs the `eom` package installed (`pip install ./python`); the script prints
the wall time, the throughput in sets per second and per worker, and the fraction of sets
with a mode damped below 0 (unstable at 30 m/s).
"""

import argparse
import json
import os
import time

import numpy as np
from dask.distributed import Client, LocalCluster

import eom
import eom.distributed

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def positive(text: str) -> int:
    """A count of at least one (argparse names the argument when it is not)."""
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"need at least one set, got {n}")
    return n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=positive, default=100_000)
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (without --scheduler)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler")
    ap.add_argument("--chunk", type=int, default=5000)
    ap.add_argument("--json", action="store_true", help="one JSON object: the cluster's and a local run's times (cargo xtask bench)")
    args = ap.parse_args()
    car, creep = eom.Model.bundled("freight_car_13dof"), eom.Model.bundled("freight_car_13dof_creep")
    p = creep.params(os.path.join(ROOT, "freightcar/data/creep_loaded_100t.toml"), base=(car, os.path.join(ROOT, "freightcar/data/loaded_100t.toml")))
    rng = np.random.default_rng(1)
    sets = np.tile(p, (args.sets, 1))
    # At 30 m/s, inside the loaded car's stable window (24.8–36.8 m/s, `freightcar stability`).
    sets[:, creep.param_names.index("V")] = 30.0
    for n in ["K_lf", "K_la", "C_lf", "C_la", "K_cf", "K_ca", "K_bf", "K_ba", "C_cf", "C_ca"]:
        sets[:, creep.param_names.index(n)] *= rng.uniform(0.8, 1.2, args.sets)
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None))
    workers = len(client.scheduler_info()["workers"])
    start = time.perf_counter()
    z = eom.distributed.least_damping(client, ("bundled", "freight_car_13dof_creep"), sets, chunk=args.chunk)
    wall = time.perf_counter() - start
    if args.json:
        # The same sets without the cluster (the extension's own threads, all cores).
        start = time.perf_counter()
        local = creep.least_damping(sets)
        local_s = time.perf_counter() - start
        client.close()
        equal = bool(np.array_equal(local, z))
        print(json.dumps({"sets": args.sets, "workers": workers, "cluster_s": wall, "local_s": local_s, "equal": equal}))
        if not equal:
            raise SystemExit("the cluster's least damping ratios differ from the local run's")
        return
    print(f"{args.sets} sets on {workers} workers in {wall:.2f} s: {args.sets / wall:.0f} sets/s, {args.sets / wall / workers:.0f} sets/s per worker")
    print(f"least damping ratio: min {z.min():.5f}, median {np.median(z):.5f}, max {z.max():.5f}; unstable (< 0) {np.mean(z < 0):.1%}")
    client.close()


if __name__ == "__main__":
    main()
