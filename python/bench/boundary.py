"""The Python boundary's cost on the 13-DOF car, each figure beside its peer in the same run.

    python python/bench/boundary.py [--json]

- ``matrices``: one call (validation, one assembly, five numpy arrays on Rust buffers)
  beside the native kernel call alone (``Model._m.matrices``, the floor of the boundary).
- ``matrices_many``: per set of a batch of 1,000, beside ``matrices`` in a Python loop.
- ``least_damping``: per set of 400 (eigenvalues only), beside the least damping ratio
  from ``modes`` (shapes and labels computed, then dropped) in a Python loop.
Prints the machine (CPU model, cores, load average) first: the figures are ratios on it.
With ``--json``, one JSON object of the figures in microseconds (``cargo xtask bench``).
"""

import os
import json
import sys
import timeit

import numpy as np

import eom
from machine import describe  # python/bench/machine.py, beside this script

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def per_call(f, number):
    """Best of five runs of ``number`` calls, seconds per call."""
    return min(timeit.repeat(f, number=number, repeat=5)) / number


def main():
    machine = describe()
    car = eom.Model.bundled("freight_car_13dof")
    p = car.params(os.path.join(ROOT, "freightcar/data/loaded_100t.toml"))
    us = 1e6
    t = per_call(lambda: car.matrices(p), 20000)
    floor = per_call(lambda: car._m.matrices(p), 20000)
    sets = np.tile(p, (1000, 1))
    many = per_call(lambda: car.matrices_many(sets), 20) / len(sets)
    loop = per_call(lambda: [car.matrices(s) for s in sets], 3) / len(sets)
    creep = eom.Model.bundled("freight_car_13dof_creep")
    q = creep.params(os.path.join(ROOT, "freightcar/data/creep_loaded_100t.toml"), base=(car, os.path.join(ROOT, "freightcar/data/loaded_100t.toml")))
    batch = np.tile(q, (400, 1))
    least = per_call(lambda: creep.least_damping(batch), 3) / len(batch)
    by_modes = per_call(lambda: [min(m.damping_ratio for m in creep.modes(s) if not m.label.startswith("rigid")) for s in batch[:100]], 1) / 100
    out = {
        "machine": machine,
        "matrices_us": t * us,
        "native_us": floor * us,
        "matrices_many_us": many * us,
        "matrices_loop_us": loop * us,
        "least_damping_us": least * us,
        "modes_loop_us": by_modes * us,
    }
    if "--json" in sys.argv:
        print(json.dumps(out))
        return
    print(f"machine: {machine}")
    print(f"matrices: {t * us:.2f} us per call (native call alone {floor * us:.2f} us)")
    print(f"matrices_many: {many * us:.2f} us per set (matrices in a Python loop {loop * us:.2f} us)")
    print(f"least_damping: {least * us:.1f} us per set on {os.cpu_count()} cores, {1 / least:.0f} sets/s "
          f"(min over modes() in a loop, one core: {by_modes * us:.1f} us per set)")


if __name__ == "__main__":
    main()
