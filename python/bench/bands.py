"""The band map of the loaded creep car (1-60 m/s, grid 0.5, brackets 0.01), by the Rust
scan beside a NumPy/SciPy port of the same scan, in one run on one core each.

    python python/bench/bands.py [--json]

The port does what ``analysis::bands::scan`` does, step for step: the state matrix's
eigenvalues (LAPACK's ``dgeev`` through ``scipy.linalg.eigvals``, no vectors; block by
block where no entry of M, C, K couples the coordinates, as ``analysis::spectrum``, or
whole: the port is timed both ways and the faster is the peer, since in Python the calls
per block can cost more than the smaller solves save) at every grid speed, each speed solved once (a memo), each change of the unstable count bisected
to the bracket, each crossing polished by Newton on Re lambda of the root of its rank,
with the exact dRe lambda/dV from the kernel's derivative matrices (``Model.derivative``)
and the left and right null vectors of Z(lambda) = lambda^2 M + lambda C + K (inverse
iteration on an LU factorisation). Its matrices come from the same kernel, so the two
differ only in the eigen-solver and the language around it. The script checks that both
find the same crossings to 1e-9 m/s (exit 1 if not) and prints the times, the ratio and
the number of eigenvalue problems each speed's count needed.

OpenBLAS is held to one thread (the Rust scan runs on one core), set before NumPy loads.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import timeit  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sl  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402

import eom  # noqa: E402
from machine import describe  # noqa: E402  (python/bench/machine.py, beside this script)

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")

# The Rust scan's constants (analysis/src/bands.rs).
NEUTRAL_TOL = 1e-11
RIGID_TOL = 1e-7
REAL_TOL = 1e-9
POLISH_STEPS = 40
CONVERGED = 1e-11


class Scan:
    """One scan of ``model`` at ``p`` with the speed parameter ``speed`` free."""

    def __init__(self, model, p, speed, split=True):
        self.model, self.p, self.k = model, np.array(p, dtype=float), model.param_names.index(speed)
        self.split = split
        self.solved = {}
        self.solves = 0
        self.rigid = 0
        self.neutral = 0

    def values(self, v):
        q = self.p.copy()
        q[self.k] = v
        return q

    def all_roots(self, v):
        self.solves += 1
        m = self.model.matrices(self.values(v))
        if not self.split:
            return sl.eigvals(state(m.M, m.C, m.K), check_finite=False)
        coupled = (m.M != 0) | (m.C != 0) | (m.K != 0)
        count, label = connected_components(coupled | coupled.T, directed=False)
        parts = []
        for b in range(count):
            i = np.flatnonzero(label == b)
            pick = np.ix_(i, i)
            parts.append(sl.eigvals(state(m.M[pick], m.C[pick], m.K[pick]), check_finite=False))
        return np.concatenate(parts)

    def roots(self, v):
        """The moving roots at ``v`` (the ``rigid`` smallest left out), solved once."""
        if v not in self.solved:
            ev = self.all_roots(v)
            self.solved[v] = moving(ev, self.rigid)
        return self.solved[v]

    def count(self, v):
        ev = self.roots(v)
        eps = NEUTRAL_TOL * scale(ev)
        return int(np.sum(ev.real > eps))

    def upper(self, v):
        """The upper half plane's roots but the ``neutral`` nearest the axis, by Re, largest first."""
        ev = self.roots(v)
        up = ev[ev.imag >= 0.0]
        up = up[np.argsort(np.abs(up.real), kind="stable")][self.neutral:]
        return up[np.argsort(-up.real, kind="stable")], NEUTRAL_TOL * scale(ev)

    def slope(self, v, lam):
        """dRe lambda/dV at ``v`` exactly, from the derivative matrices in V."""
        q = self.values(v)
        m, d = self.model.matrices(q), self.model.derivative(q, self.model.param_names[self.k])
        z = lam * lam * m.M + lam * m.C + m.K
        x, y = null_vector(z), null_vector(z.T)
        num = y @ ((lam * lam * d.M + lam * d.C + d.K) @ x)
        den = y @ ((2.0 * lam * m.M + m.C) @ x)
        return (-num / den).real

    def run(self, v_min, v_max, step, tol):
        n = int(np.ceil((v_max - v_min) / step)) + 1
        speeds = [min(v_min + step * i, v_max) for i in range(n)]
        grid = [self.all_roots(v) for v in speeds]
        self.rigid = min(int(np.sum(np.abs(ev) <= RIGID_TOL * scale(ev))) for ev in grid)
        for v, ev in zip(speeds, grid):
            self.solved[v] = moving(ev, self.rigid)
        # Roots on the axis at every speed (undamped modes the speed does not move).
        self.neutral = min(int(np.sum((r.imag >= 0.0) & (np.abs(r.real) <= NEUTRAL_TOL * scale(r)))) for r in self.solved.values())
        counts = [self.count(v) for v in speeds]
        crossings = []
        for i in range(1, n):
            if counts[i] != counts[i - 1]:
                self.locate_all((speeds[i - 1], counts[i - 1]), (speeds[i], counts[i]), tol, crossings)
        return crossings

    def locate_all(self, a, b, tol, out):
        for _ in range(64):
            if a[1] == b[1]:
                return
            lo, hi = self.bisect(a, b, tol)
            out.append(self.polish(lo, hi))
            a = hi

    def bisect(self, a, b, tol):
        while b[0] - a[0] > tol:
            mid = 0.5 * (a[0] + b[0])
            c = self.count(mid)
            if c == a[1]:
                a = (mid, c)
            else:
                b = (mid, c)
        return a, b

    def polish(self, lo, hi):
        up, eps = self.upper(lo[0])
        before = int(np.sum(up.real > eps))
        rank = before if hi[1] > lo[1] else max(before - 1, 0)

        def g(v):
            lam = self.upper(v)[0][rank]
            return lam.real, self.slope(v, lam)

        speed = newton(g, (lo[0], g(lo[0])[0]), (hi[0], g(hi[0])[0]))
        return speed, self.upper(speed)[0][rank]


def state(m, c, k):
    """The state matrix of x' = A x, x = (q, q')."""
    n = m.shape[0]
    f = sl.cho_factor(m)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -sl.cho_solve(f, k)
    a[n:, n:] = -sl.cho_solve(f, c)
    return a


def scale(ev):
    return float(np.max(np.abs(ev))) if len(ev) else 0.0


def moving(ev, rigid):
    return ev[np.argsort(np.abs(ev), kind="stable")][rigid:]


def null_vector(z):
    n = z.shape[0]
    x = np.array([1.0 + 0.37 * i + 1j * (0.21 * i - 0.5) for i in range(n)])
    s = np.max(np.abs(z))
    lu = sl.lu_factor(z + np.eye(n) * (1e-10 * s * (1 + 1j)), check_finite=False)
    for _ in range(3):
        y = sl.lu_solve(lu, x, check_finite=False)
        x = y / np.linalg.norm(y)
    return x


def newton(g, a, b):
    """``analysis::bands::newton``: Newton kept inside the bracket, Illinois otherwise."""
    (a, ga), (b, gb) = a, b
    if ga == 0.0:
        return a
    if gb == 0.0:
        return b
    x, gx = (a, ga) if abs(ga) <= abs(gb) else (b, gb)
    dx = g(x)[1]
    side = 0
    for _ in range(POLISH_STEPS):
        if b - a <= 4.0 * np.finfo(float).eps * max(abs(b), 1.0):
            break
        step = x - gx / dx if np.isfinite(dx) and dx != 0.0 else None
        if step is not None and a < step < b:
            c = step
        else:
            c = (a * gb - b * ga) / (gb - ga)
            c = c if a < c < b else 0.5 * (a + b)
        if step == c and abs(c - x) <= CONVERGED * max(abs(x), 1.0):
            return c
        gc, dc = g(c)
        if gc == 0.0:
            return c
        newton_step = step == c
        if np.sign(gc) == np.sign(gb):
            b, gb = c, gc
            if side == 1 and not newton_step:
                ga *= 0.5
            side = 1
        else:
            a, ga = c, gc
            if side == -1 and not newton_step:
                gb *= 0.5
            side = -1
        x, gx, dx = c, gc, dc
    return x


def main():
    car = eom.Model.bundled("freight_car_13dof")
    creep = eom.Model.bundled("freight_car_13dof_creep")
    q = creep.params(os.path.join(ROOT, "freightcar/data/creep_loaded_100t.toml"), base=(car, os.path.join(ROOT, "freightcar/data/loaded_100t.toml")))
    spec = (1.0, 60.0, 0.5, 0.01)
    rust = creep.stability(q, "V", *spec)
    want = [c.speed for c in rust.crossings]
    worst, solves, times = 0.0, 0, {}
    for split in (True, False):
        port = Scan(creep, q, "V", split)
        got = [c[0] for c in port.run(*spec)]
        if len(got) != len(want):
            print(f"the port's crossings {got} are not the scan's {want}", file=sys.stderr)
            return 1
        worst = max([worst] + [abs(a - b) for a, b in zip(got, want)])
        solves = port.solves
        times[split] = min(timeit.repeat(lambda: Scan(creep, q, "V", split).run(*spec), number=1, repeat=3))
    rust_s = min(timeit.repeat(lambda: creep.stability(q, "V", *spec), number=5, repeat=3)) / 5
    scipy_s = min(times.values())
    out = {
        "machine": describe(),
        "crossings": len(want),
        "max_speed_difference_m_s": worst,
        "rust_ms": rust_s * 1e3,
        "scipy_ms": scipy_s * 1e3,
        "scipy_by_blocks_ms": times[True] * 1e3,
        "scipy_whole_ms": times[False] * 1e3,
        "ratio": scipy_s / rust_s,
        "scipy_eigenproblems": solves,
    }
    if "--json" in sys.argv:
        print(json.dumps(out))
    else:
        print(f"machine: {out['machine']}")
        print(f"band map 1-60 m/s, {len(want)} crossings: Rust {out['rust_ms']:.2f} ms, SciPy port {out['scipy_ms']:.2f} ms "
              f"({out['ratio']:.2f}x; by blocks {out['scipy_by_blocks_ms']:.2f} ms, whole {out['scipy_whole_ms']:.2f} ms), "
              f"{solves} eigenvalue problems; crossings agree to {worst:.1e} m/s")
    if not worst <= 1e-9:
        print(f"the port's crossings differ from the scan's by {worst:e} m/s", file=sys.stderr)
        return 1
    return 0

if __name__ == "__main__":
    sys.exit(main())
