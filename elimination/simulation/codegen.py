"""Printing of solved blocks as straight-line Python over floats (used by :mod:`.compile`).

``stage_source`` prints one right-hand-side evaluation as a function; ``integrate_source`` the
whole fixed-step RK4 loop with that evaluation inlined at the four stages, the states kept in
local float variables and a divergence check after every step. The generated code refers only
to floats, lists and the helpers ``_NF`` (Newton failure), ``_solve`` (small linear system),
``_pick`` (root choice at t = 0) and ``_require`` (starting point check) that
:func:`.compile._namespace` provides.
"""
from __future__ import annotations

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

_PRINTER = PythonCodePrinter({"standard": "python3"})
NEWTON_TOL = 1e-12
NEWTON_MAX = 60


def p(expr: sp.Expr) -> str:
    """Python source of a polynomial expression in code symbols."""
    return _PRINTER.doprint(expr)


def explicit(v, m, g0) -> str:
    if m == 1:
        return f"{v} = -({p(g0)})"
    if m == -1:
        return f"{v} = {p(g0)}"
    return f"{v} = -({p(g0)})/({p(m)})"


def newton_scalar(bi: int, v, r) -> list[str]:
    dr = sp.diff(r, v)
    return [
        "_n = 0",
        "while True:",
        f"    _r = {p(r)}",
        f"    _j = {p(dr)}",
        "    if not (_j != 0.0):",
        f"        raise _NF({bi}, 'zero or non-finite slope')",
        "    _s = _r/_j",
        f"    {v} = {v} - _s",
        f"    if abs(_s) <= {NEWTON_TOL!r}*(1.0 + abs({v})):",
        "        break",
        "    _n += 1",
        f"    if _n >= {NEWTON_MAX}:",
        f"        raise _NF({bi}, 'no convergence')",
    ]


def linear(bi: int, vars_, rs) -> list[str]:
    zero = {v: 0 for v in vars_}
    a = [[p(sp.Poly(r, *vars_).coeff_monomial(v)) for v in vars_] for r in rs]
    b = [p(r.xreplace(zero)) for r in rs]
    rows = ", ".join("[" + ", ".join(row) + "]" for row in a)
    return [f"{', '.join(map(str, vars_))}, = _solve({bi}, [{rows}], [{', '.join(b)}])"]


def newton_n(bi: int, vars_, rs) -> list[str]:
    jac = [[p(sp.diff(r, v)) for v in vars_] for r in rs]
    names = ", ".join(map(str, vars_))
    return [
        "_n = 0",
        "while True:",
        f"    _st = _solve({bi}, [{', '.join('[' + ', '.join(row) + ']' for row in jac)}], "
        f"[{', '.join(p(r) for r in rs)}])",  # solves J s = -r
        f"    {names}, = [_a + _b for _a, _b in zip(({names},), _st)]",
        f"    if max(abs(_b)/(1.0 + abs(_a)) for _a, _b in zip(({names},), _st)) <= {NEWTON_TOL!r}:",
        "        break",
        "    _n += 1",
        f"    if _n >= {NEWTON_MAX}:",
        f"        raise _NF({bi}, 'no convergence')",
    ]


def _unpack(names: list[str], source: str) -> str:
    return f"{', '.join(names)}, = {source}" if names else "pass"


def _indent(lines: list[str], n: int) -> list[str]:
    return [" " * n + ln for ln in lines]


def stage_source(xs, us, fs, ps, zs, derivs, body_init, body_loop) -> str:
    lines = ["def stage(X, U, F, P, Z, init=False, log=None):",
             *_indent([_unpack(xs, "X"), _unpack(us, "U"), _unpack(fs, "F"), _unpack(ps, "P"), _unpack(zs, "Z")], 4)]
    if not zs:
        lines.append("    _ = init, log")
    lines += ["    if init:", *_indent(body_init or ["pass"], 8), "    else:"]
    lines += _indent(body_loop or ["pass"], 8)
    lines.append(f"    return [{', '.join(derivs)}], [{', '.join(zs)}]")
    return "\n".join(lines)


def integrate_source(xs, us, fs, ps, zs, derivs, body) -> str:
    S = [f"S{k}" for k in range(len(xs))]
    L = ["def integrate(X0, UA, UM, UB, FA, P, Z0, h, limit, n):"]
    L += _indent([_unpack(ps, "P"), _unpack(S, "X0"), _unpack(zs, "Z0"),
                  _unpack([f"UA_{u}" for u in us], "UA"), _unpack([f"UM_{u}" for u in us], "UM"),
                  _unpack([f"UB_{u}" for u in us], "UB"), _unpack([f"FA_{f}" for f in fs], "FA"),
                  "h2 = 0.5*h", "h6 = h/6.0"], 4)
    rec_x = [f"RX{k}" for k in range(len(xs))]
    rec_z = [f"RZ{k}" for k in range(len(zs))]
    L += _indent([f"{r} = [0.0]*n" for r in rec_x + rec_z] + ["k = 0", "try:"], 4)
    loop: list[str] = ["for k in range(n):"]
    inner: list[str] = []

    def stage(x_of, u_src):
        out = [f"{x} = {x_of(k)}" for k, x in enumerate(xs)]
        out += [f"{u} = {u_src}_{u}[k]" for u in us]
        return out + body

    inner += [f"{f} = FA_{f}[k]" for f in fs]
    inner += stage(lambda k: S[k], "UA")
    inner += [f"{rec_x[k]}[k] = {S[k]}" for k in range(len(xs))] + [f"{rec_z[k]}[k] = {z}" for k, z in enumerate(zs)]
    inner += ["if k == n - 1:", "    break"]
    inner += [f"K1_{k} = {d}" for k, d in enumerate(derivs)]
    inner += stage(lambda k: f"{S[k]} + h2*K1_{k}", "UM")
    inner += [f"K2_{k} = {d}" for k, d in enumerate(derivs)]
    inner += stage(lambda k: f"{S[k]} + h2*K2_{k}", "UM")
    inner += [f"K3_{k} = {d}" for k, d in enumerate(derivs)]
    inner += stage(lambda k: f"{S[k]} + h*K3_{k}", "UB")
    inner += [f"K4_{k} = {d}" for k, d in enumerate(derivs)]
    inner += [f"{S[k]} = {S[k]} + h6*(K1_{k} + 2.0*(K2_{k} + K3_{k}) + K4_{k})" for k in range(len(xs))]
    check = " and ".join(f"-limit < {s} < limit" for s in S) or "True"
    inner += [f"if not ({check}):", f"    return [{', '.join(rec_x)}], [{', '.join(rec_z)}], "
              f"(k + 1, 'limit', [{', '.join(S)}])"]
    loop += _indent(inner, 4)
    L += _indent(loop, 8)
    L += ["    except (ZeroDivisionError, OverflowError, ValueError, _NumericFailure) as exc:",
          f"        return [{', '.join(rec_x)}], [{', '.join(rec_z)}], (k, exc, [{', '.join(S)}])",
          f"    return [{', '.join(rec_x)}], [{', '.join(rec_z)}], None"]
    return "\n".join(L)
