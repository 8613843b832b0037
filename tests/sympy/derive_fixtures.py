"""Reference matrices from SymPy mechanics, a derivation no one on this project wrote.

For each model below, SymPy builds the nonlinear equations of motion itself
(KanesMethod or LagrangesMethod, from sympy.physics.mechanics.models or from the
examples of SymPy's own mechanics test suite), linearises them about an equilibrium
with its Linearizer, and the result is written as M q'' + C q' + K q = B0 u + B1 u'
at fixed exact parameter values. The matching hand-written, hand-linearised models are
tests/sympy/models/<name>.eom; tests/tests/sympy_reference.rs compares them.

    python derive_fixtures.py --out DIR     write DIR/<name>.json
    python derive_fixtures.py --check DIR   re-derive and compare with DIR (exit 1 if any differs)

From the linearised form M_full [q'; u'] = A [q; u] + B r with u = q' the dynamic rows
give M = s M_uu, C = -s A_uu, K = -s A_uq, B0 = s B_u (no model here has input rates:
B1 = 0), with the row sign s = +1 or -1 that makes M positive definite: Kane's
equations Fr + Fr* = 0 carry -M (Fr* = -M u' - ...), Lagrange's carry +M.
"""

import argparse
import json
import math
import os
import sys

import sympy as sm
import sympy.physics.mechanics as me
from sympy.physics.mechanics import models

R = sm.Rational


def matrices(M_full, A, B, n, values):
    """The second-order matrices from the linearised first-order form (dynamic rows n..2n),
    at the parameter values."""
    M_full, A, B = M_full.subs(values), A.subs(values), B.subs(values)
    s = 1 if M_full[n:, n:].is_positive_definite else -1
    M = s * M_full[n:, n:]
    assert M.is_positive_definite, M
    K = -s * A[n:, :n]
    C = -s * A[n:, n:]
    B0 = s * B[n:, :] if B.shape[1] else sm.zeros(n, 0)
    # The kinematic rows must say q' = u exactly: M_full[:n, :n] q' = A[:n, n:] u.
    kin = M_full[:n, :n].inv() * A[:n, n:]
    assert sm.simplify(kin - sm.eye(n)) == sm.zeros(n, n), kin
    assert sm.simplify(A[:n, :n]) == sm.zeros(n, n)
    return M, C, K, B0


def kane_linear(kane, q, u, op, values, inputs):
    n = len(q)
    op_point = dict(op)
    op_point.update({ui: 0 for ui in u})
    op_point.update({ui.diff(): 0 for ui in u})
    M_full, A, B, r = kane.linearize(op_point=op_point, A_and_B=False)
    order = [str(x).replace("(t)", "") for x in r]
    # Columns of B in the order of `inputs`.
    B = sm.Matrix.hstack(*[B[:, order.index(name)] for name in inputs]) if inputs else sm.zeros(2 * n, 0)
    return matrices(M_full, A, B, n, values)


def pendulum_on_cart(n, hanging):
    """sympy.physics.mechanics.models.n_link_pendulum_on_cart with a cart force and joint
    torques, linearised about the upright (q = 0) or the hanging (q_i = pi) equilibrium."""
    kane = models.n_link_pendulum_on_cart(n=n, cart_force=True, joint_torques=True)
    q = me.dynamicsymbols("q:{}".format(n + 1))
    u = me.dynamicsymbols("u:{}".format(n + 1))
    m = sm.symbols("m:{}".format(n + 1))
    l = sm.symbols("l:{}".format(n))
    g = sm.symbols("g")
    values = {g: R(981, 100)}
    values.update({m[i]: R(3 + 2 * i, 2) for i in range(n + 1)})
    values.update({l[i]: R(1, 2) + R(i, 5) for i in range(n)})
    op = {q[0]: 0}
    op.update({q[i]: (sm.pi if hanging else 0) for i in range(1, n + 1)})
    inputs = ["T{}".format(i) for i in range(1, n + 1)] + ["F"]
    coords = ["q{}".format(i) for i in range(n + 1)]
    source = (
        "sympy.physics.mechanics.models.n_link_pendulum_on_cart(n={}, cart_force=True, joint_torques=True), "
        "KanesMethod.linearize about q0 = 0, q1..q{} = {}".format(n, n, "pi (hanging)" if hanging else "0 (upright)")
    )
    return coords, inputs, values, kane_linear(kane, q, u, op, values, inputs), source


def multi_mass(n):
    """sympy.physics.mechanics.models.multi_mass_spring_damper with external forces."""
    kane = models.multi_mass_spring_damper(n=n, apply_gravity=False, apply_external_forces=True)
    x = me.dynamicsymbols("x:{}".format(n))
    v = me.dynamicsymbols("v:{}".format(n))
    m, k, c = sm.symbols("m:{}".format(n)), sm.symbols("k:{}".format(n)), sm.symbols("c:{}".format(n))
    values = {}
    for i in range(n):
        values.update({m[i]: R(2 + i, 3), k[i]: R(100 + 37 * i), c[i]: R(3 + i, 4)})
    inputs = ["f{}".format(i) for i in range(n)]
    coords = ["x{}".format(i) for i in range(n)]
    source = "sympy.physics.mechanics.models.multi_mass_spring_damper(n={}, apply_gravity=False, apply_external_forces=True)".format(n)
    return coords, inputs, values, kane_linear(kane, x, v, {}, values, inputs), source


def two_dof():
    """The 2-DOF spring-mass-damper of SymPy's test_kane.py::test_two_dof, as written
    there: q2 is the displacement of the second particle relative to the first, and the
    kinematic equations carry arbitrary factors (q1'/2 = u1/2, 2 q2' = 2 u2)."""
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    m, c1, c2, k1, k2 = sm.symbols("m c1 c2 k1 k2")
    N = me.ReferenceFrame("N")
    P1, P2 = me.Point("P1"), me.Point("P2")
    P1.set_vel(N, u1 * N.x)
    P2.set_vel(N, (u1 + u2) * N.x)
    kd = [q1d / 2 - u1 / 2, 2 * q2d - 2 * u2]
    FL = [(P1, (-k1 * q1 - c1 * u1 + k2 * q2 + c2 * u2) * N.x), (P2, (-k2 * q2 - c2 * u2) * N.x)]
    KM = me.KanesMethod(N, q_ind=[q1, q2], u_ind=[u1, u2], kd_eqs=kd)
    KM.kanes_equations([me.Particle("pa1", P1, m), me.Particle("pa2", P2, m)], FL)
    values = {m: R(5, 2), c1: R(3, 10), c2: R(7, 10), k1: R(120), k2: R(45)}
    source = "sympy/physics/mechanics/tests/test_kane.py::test_two_dof (KanesMethod), linearized"
    return ["q1", "q2"], [], values, kane_linear(KM, [q1, q2], [u1, u2], {}, values, []), source


def lagrange_linear(lm, q, op, values, n):
    qd = [qi.diff() for qi in q]
    op_point = dict(op)
    op_point.update({x: 0 for x in qd})
    op_point.update({x.diff(): 0 for x in qd})
    M_full, A, B, r = lm.linearize(q_ind=q, qd_ind=qd, op_point=op_point, A_and_B=False)
    return matrices(M_full, A, sm.zeros(2 * n, 0), n, values)


def double_pendulum():
    """The double pendulum of SymPy's test_lagrange.py::test_dub_pen (LagrangesMethod,
    gravity along N.x), linearised about the hanging equilibrium q1 = q2 = 0."""
    q1, q2 = me.dynamicsymbols("q1 q2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    l, m, g = sm.symbols("l m g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", [q1, N.z])
    B = N.orientnew("B", "Axis", [q2, N.z])
    A.set_ang_vel(N, q1d * A.z)
    B.set_ang_vel(N, q2d * A.z)
    O = me.Point("O")
    P = O.locatenew("P", l * A.x)
    Rp = P.locatenew("R", l * B.x)
    O.set_vel(N, 0)
    P.v2pt_theory(O, N, A)
    Rp.v2pt_theory(P, N, B)
    ParP, ParR = me.Particle("ParP", P, m), me.Particle("ParR", Rp, m)
    ParP.potential_energy = -m * g * l * sm.cos(q1)
    ParR.potential_energy = -m * g * l * sm.cos(q1) - m * g * l * sm.cos(q2)
    lm = me.LagrangesMethod(me.Lagrangian(N, ParP, ParR), [q1, q2])
    lm.form_lagranges_equations()
    values = {l: R(3, 4), m: R(2), g: R(981, 100)}
    source = "sympy/physics/mechanics/tests/test_lagrange.py::test_dub_pen (LagrangesMethod), linearized about q1 = q2 = 0"
    return ["q1", "q2"], [], values, lagrange_linear(lm, [q1, q2], {q1: 0, q2: 0}, values, 2), source


def simple_pendulum():
    """The pendulum of SymPy's test_lagrange.py::test_simp_pen, about q = 0."""
    q = me.dynamicsymbols("q")
    qd = me.dynamicsymbols("q", 1)
    l, m, g = sm.symbols("l m g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", [q, N.z])
    A.set_ang_vel(N, qd * N.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", l * A.x)
    P.v2pt_theory(O, N, A)
    Pa = me.Particle("Pa", P, m)
    Pa.potential_energy = -m * g * l * sm.cos(q)
    lm = me.LagrangesMethod(me.Lagrangian(N, Pa), [q])
    lm.form_lagranges_equations()
    values = {l: R(6, 5), m: R(7, 2), g: R(981, 100)}
    source = "sympy/physics/mechanics/tests/test_lagrange.py::test_simp_pen (LagrangesMethod), linearized about q = 0"
    return ["q"], [], values, lagrange_linear(lm, [q], {q: 0}, values, 1), source


def bogie_gravity():
    """A bogie frame free in roll about a pivot on a laterally moving carriage, its centre
    of mass h above the pivot under gravity, held by two chevron springs inclined at beta
    (the derived parameters sin(beta), cos(beta)) and a lateral spring; LagrangesMethod with
    the exact nonlinear kinematics and spring energies, linearised about y = theta = 0
    (an equilibrium without preload: the pivot carries the weight)."""
    y, th = me.dynamicsymbols("y th")
    yd, thd = me.dynamicsymbols("y th", 1)
    M, m, J, k, k_y, b, h, g, beta = sm.symbols("M m J k k_y b h g beta")
    F = me.dynamicsymbols("F")
    N = me.ReferenceFrame("N")
    B = N.orientnew("B", "Axis", [th, N.x])
    B.set_ang_vel(N, thd * N.x)
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", y * N.y)
    P.set_vel(N, yd * N.y)
    G = P.locatenew("G", h * B.z)
    G.v2pt_theory(P, N, B)
    carriage = me.Particle("carriage", P, M)
    frame = me.RigidBody("frame", G, B, m, (me.inertia(B, J, 0, 0), G))
    left, right = P.locatenew("L", b * B.y), P.locatenew("R", -b * B.y)
    d_left = left.pos_from(O) - b * N.y
    d_right = right.pos_from(O) + b * N.y
    n_left = sm.cos(beta) * N.y + sm.sin(beta) * N.z
    n_right = -sm.cos(beta) * N.y + sm.sin(beta) * N.z
    frame.potential_energy = m * g * G.pos_from(O).dot(N.z)
    carriage.potential_energy = (k * d_left.dot(n_left) ** 2 + k * d_right.dot(n_right) ** 2 + k_y * y**2) / 2
    lm = me.LagrangesMethod(me.Lagrangian(N, carriage, frame), [y, th], forcelist=[(P, F * N.y)], frame=N)
    lm.form_lagranges_equations()
    values = {M: R(120), m: R(900), J: R(350), k: R(4 * 10**5), k_y: R(3 * 10**5), b: R(1, 1), h: R(3, 5), g: R(981, 100), beta: R(1, 5)}
    qd = [yd, thd]
    op_point = {y: 0, th: 0}
    op_point.update({x: 0 for x in qd})
    op_point.update({x.diff(): 0 for x in qd})
    M_full, A, Bm, r = lm.linearize(q_ind=[y, th], qd_ind=qd, op_point=op_point, A_and_B=False)
    order = [str(x).replace("(t)", "") for x in r]
    Bm = sm.Matrix.hstack(Bm[:, order.index("F")])
    source = "LagrangesMethod of a roll-free bogie frame with gravity and inclined springs (exact kinematics), linearized about y = th = 0"
    return ["y", "th"], ["F"], values, matrices(M_full, A, Bm, 2, values), source


def corpus():
    cases = {}
    for n in range(1, 6):
        cases["pendulum_on_cart_upright_{}".format(n)] = lambda n=n: pendulum_on_cart(n, False)
        cases["pendulum_on_cart_hanging_{}".format(n)] = lambda n=n: pendulum_on_cart(n, True)
    for n in range(1, 5):
        cases["multi_mass_spring_damper_{}".format(n)] = lambda n=n: multi_mass(n)
    cases["kane_two_dof"] = two_dof
    cases["lagrange_double_pendulum"] = double_pendulum
    cases["lagrange_simple_pendulum"] = simple_pendulum
    cases["bogie_gravity"] = bogie_gravity
    return cases


def as_floats(m):
    return [[float(sm.N(x, 30)) for x in m.row(i)] for i in range(m.rows)]


def fixture(name, build):
    coords, inputs, values, (M, C, K, B0), source = build()
    n = len(coords)
    return {
        "model": name,
        "source": source,
        "sympy": sm.__version__,
        "coordinates": coords,
        "inputs": inputs,
        "params": {str(k): float(v) for k, v in sorted(values.items(), key=lambda kv: str(kv[0]))},
        "M": as_floats(M),
        "C": as_floats(C),
        "K": as_floats(K),
        "B0": as_floats(B0) if inputs else [[] for _ in range(n)],
        "B1": [[0.0] * len(inputs) for _ in range(n)],
    }


def same(a, b, path=""):
    """Equal structure, equal strings, numbers within 1e-13 relative."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k], path + "." + k) for k in a if k != "sympy")
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y, path) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return math.isclose(float(a), float(b), rel_tol=1e-13, abs_tol=1e-300)
    return a == b


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", help="write the fixtures into this directory")
    g.add_argument("--check", help="re-derive and compare with the fixtures in this directory")
    args = ap.parse_args()
    bad = 0
    for name, build in corpus().items():
        f = fixture(name, build)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
            with open(os.path.join(args.out, name + ".json"), "w") as fh:
                json.dump(f, fh, indent=1)
                fh.write("\n")
            print("wrote", name)
        else:
            path = os.path.join(args.check, name + ".json")
            try:
                with open(path) as fh:
                    committed = json.load(fh)
            except OSError as e:
                print("missing fixture {}: {}".format(path, e), file=sys.stderr)
                bad += 1
                continue
            if same(f, committed):
                print("ok", name)
            else:
                print("DIFFERS", name, file=sys.stderr)
                bad += 1
    if args.check:
        extra = sorted(set(p[:-5] for p in os.listdir(args.check) if p.endswith(".json")) - set(corpus()))
        for e in extra:
            print("fixture without a model in the corpus:", e, file=sys.stderr)
        bad += len(extra)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
