"""The ideal flat kernel of a generated model, for the benchmarks: a peer written by SymPy.

Reads the non-zero entries from the generated kernel's `assemble_values` (slot stores
`out.k[3] = …` or array literals `out.k = [...]`; each slot's expression with the kernel's `let`s substituted, so SymPy sees the full entry, exactly:
decimal literals as rationals), lets SymPy's common-subexpression elimination (`cse`)
share what it finds, and prints the result with SymPy's Rust printer as one straight-line
function writing each slot of `Values` once. What it costs is the arithmetic SymPy's CSE
leaves and one store per non-zero: the floor `assemble_values` is measured against
(tests/benches/kernels.rs, which also checks that both give the same values).

    python ideal_kernel.py KERNEL.rs OUT.rs          write OUT.rs
    python ideal_kernel.py KERNEL.rs OUT.rs --check  exit 1 if OUT.rs differs
"""

import argparse
import re
import sys

import sympy as sm
from sympy.printing import rust_code

LET = re.compile(r"^let (__\w+) = (.+)$")
STORE = re.compile(r"^out\.(m|c|k|b0|b1)\[(\d+)\] = (.+)$")
ARRAY = re.compile(r"^out\.(m|c|k|b0|b1) = \[(.*)\]$")
FIELDS = ["m", "c", "k", "b0", "b1"]


def function_body(text, name):
    """The lines of `pub fn NAME(...) {` up to its closing brace at column 0."""
    lines = text.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith(f"pub fn {name}("))
    end = next(i for i in range(start, len(lines)) if lines[i] == "}")
    return lines[start + 1 : end]


def to_sympy(expr, env):
    """A kernel expression (`p.NAME`, `__temp`, decimal literals, + - * /) as SymPy,
    exact: each decimal literal a rational."""
    if re.search(r"__math|\.sqrt|\.sin|\.cos|\.powi|\.powf", expr):
        raise SystemExit(f"ideal_kernel: unsupported call in `{expr}`")
    py = re.sub(r"\bp\.(\w+)", r"p__\1", expr)
    py = re.sub(r"(?<![\w.])(\d+\.\d*(?:e[+-]?\d+)?)", r"Rational('\1')", py)
    names = {n: sm.Symbol(n) for n in re.findall(r"\bp__\w+", py)}
    return eval(py, {"Rational": sm.Rational, "__builtins__": {}}, {**names, **env})


def entries(kernel):
    """Each store of `assemble_values` in order: (field, slot, SymPy expression)."""
    env, out = {}, []
    # Statements may span lines (rustfmt's wrapping); comments end lines.
    code = " ".join(re.sub(r"//.*$", "", l).strip() for l in function_body(kernel, "assemble_values"))
    for stmt in (s.strip() for s in code.split(";")):
        stmt = re.sub(r"\s+", " ", stmt)
        if m := LET.match(stmt):
            env[m.group(1)] = to_sympy(m.group(2), env)
        elif m := STORE.match(stmt):
            out.append((m.group(1), int(m.group(2)), to_sympy(m.group(3), env)))
        elif m := ARRAY.match(stmt):
            elements = [e.strip() for e in m.group(2).split(",") if e.strip()]
            out.extend((m.group(1), slot, to_sympy(e, env)) for slot, e in enumerate(elements))
        elif stmt:
            raise SystemExit(f"ideal_kernel: unexpected statement in assemble_values: {stmt}")
    return out


def floats(expr):
    """`expr` with every number but an integer exponent an f64 (17 digits): Rust has no
    integer-times-f64, and integer powers stay `powi`."""
    if expr.is_Number:
        return sm.Float(expr, 17)
    if expr.is_Pow and expr.exp.is_Integer:
        return sm.Pow(floats(expr.base), expr.exp, evaluate=False)
    if expr.args:
        return expr.func(*[floats(a) for a in expr.args], evaluate=False)
    return expr


def rust(expr):
    """SymPy's Rust for `expr`, every number an f64 literal and `p__x` the field `p.x`."""
    text = rust_code(floats(expr))
    return re.sub(r"\bp__(\w+)", r"p.\1", text)


def ideal(kernel, model):
    stores = entries(kernel)
    temps, reduced = sm.cse([e for _, _, e in stores], symbols=sm.numbered_symbols("t"), order="none")
    lines = [
        f"// The ideal flat kernel of `{model}`: its non-zeros by SymPy {sm.__version__}'s cse and Rust",
        "// printer (tests/sympy/ideal_kernel.py; regenerate there, CI checks it). Do not edit.",
        "",
        "/// Each slot of `Values` once, straight-line, with SymPy's shared subexpressions.",
        "#[allow(clippy::all, unused_parens)]",
        "pub fn ideal(p: &Params, out: &mut Values) {",
    ]
    lines += [f"    let {t} = {rust(v)};" for t, v in temps]
    lines += [f"    out.{f}[{s}] = {rust(e)};" for (f, s, _), e in zip(stores, reduced)]
    lines.append("}")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kernel")
    ap.add_argument("out")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    with open(a.kernel, encoding="utf-8") as f:
        kernel = f.read()
    model = re.search(r"pub const MODEL: &str = \"(\w+)\"", kernel)
    text = ideal(kernel, model.group(1) if model else a.kernel)
    if a.check:
        with open(a.out, encoding="utf-8") as f:
            if f.read() != text:
                print(f"{a.out} is stale: python {sys.argv[0]} {a.kernel} {a.out}", file=sys.stderr)
                sys.exit(1)
        print(f"ok {a.out}")
        return
    with open(a.out, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
