"""The polynomialisation pass: a model with sqrt, exp, log, sin, cos, tan, tanh, rational powers,
abs and sign -> its polynomial twin (docs/polynomialisation.md).

Each distinct non-polynomial subterm gets one new variable and its defining polynomial relations,
innermost first (``g`` is the argument, ``G`` its polynomial form, ``G'`` its total derivative):

* ``b**(p/q)`` (``sqrt`` is ``q = 2``): ``r = b**(1/q)`` algebraic, ``r**q = B``, the power is
  ``B**floor(p/q) * r**(p mod q)``; branch ``r >= 0`` for even ``q``;
* ``exp(g)``: ``e`` differential, ``der(e) = e*G'`` (``exp(n*g) = exp(g)**n``); branch ``e > 0``;
* ``log(g)``: ``l`` differential, ``G*der(l) = G'``; branch ``g > 0``;
* ``sin(g)``, ``cos(g)``: one pair per argument, the function met first differential, the other
  algebraic: ``der(s) = c*G'`` (or ``der(c) = -s*G'``) and ``s**2 + c**2 = 1`` (two relations
  for two unknowns: the third, ``der(c) = -s*G'``, is a consequence and would only add a spurious
  redundancy);
* ``tan(g)``: ``der(t) = (1 + t**2)*G'``; ``tanh(g)``: ``der(t) = (1 - t**2)*G'``;
* ``abs(g)``, ``sign(g)``: ``±g``, ``±1`` with the sign that a ``simulation.valid_region``
  condition fixes.

A subterm of inputs and known constants only is a *derived input* (computed from the data, no
new unknown); one of known constants only a new known constant. Denominators are cleared
equation by equation and each non-constant one is recorded as a non-zero condition.
"""
from __future__ import annotations


import sympy as sp

from ..arr import ModelError
from ..expressions import Scope, clear_denominators, parse_expression
from ..jets import constant, jet, split, text_of, total_derivative

_OPS = (">=", "<=", ">", "<")
_FUNCS = (sp.exp, sp.log, sp.sin, sp.cos, sp.tan, sp.tanh, sp.Abs, sp.sign)


def is_polynomial(expr: sp.Expr) -> bool:
    """No function and no non-integer power (denominators are fine: they are cleared)."""
    if expr.atoms(sp.Function):
        return False
    return all(p.exp.is_Integer for p in expr.atoms(sp.Pow))


def names_of(expr: sp.Expr) -> set[str]:
    return {split(s)[0] for s in expr.free_symbols}


class TwinPass:
    """One pass over one model; the results are read off its attributes."""

    def __init__(self, model):
        self.m = model
        self.unknowns = set(model.unknowns)
        self.inputs = set(model.inputs)
        self.consts = set(model.constants)
        self.params = set(model.parameters)
        self.taken = set(model.unknowns) | set(model.known_signals) | self.consts | self.params
        self.taken |= {e.name for e in model.equations}
        self.memo: dict[sp.Expr, sp.Expr] = {}
        self.count: dict[str, int] = {}
        self.new_unknowns: list[str] = []
        self.new_equations: list[tuple[str, sp.Expr, sp.Expr]] = []  # (name, lhs, rhs)
        self.derived: dict[str, sp.Expr] = {}
        self.new_constants: dict[str, float] = {}
        self.definitions: dict[str, sp.Expr] = {}
        self.branches: list[tuple[str, str]] = []  # (condition, why)
        self.where = ""
        self._region = None

    # -- names and errors ------------------------------------------------
    def fresh(self, prefix: str) -> str:
        while True:
            self.count[prefix] = self.count.get(prefix, 0) + 1
            name = f"{prefix}{self.count[prefix]}"
            if name not in self.taken and f"def_{name}" not in self.taken:
                self.taken |= {name, f"def_{name}"}
                return name

    def fail(self, what: str, fix: str):
        raise ModelError(what, file=self.m.path, where=self.where, fix=fix)

    def signals(self) -> frozenset[str]:
        return frozenset(self.unknowns | self.inputs | set(self.new_unknowns) | set(self.derived))

    def d(self, expr: sp.Expr) -> sp.Expr:
        return sp.together(total_derivative(expr, self.signals()))

    def define(self, name: str, lhs: sp.Expr, rhs: sp.Expr, eq: str | None = None):
        self.new_equations.append((eq or f"def_{name}", lhs, rhs))

    # -- the recursion ---------------------------------------------------
    def conv(self, e: sp.Expr) -> sp.Expr:
        if is_polynomial(e):
            return e
        if e in self.memo:
            return self.memo[e]
        names = names_of(e)
        if names & self.params and not names & (self.unknowns | self.inputs):
            self.fail(f"{text_of(e)} is a function of parameters only", f"introduce a parameter for "
                      f"{text_of(e)} itself (learn it, then invert the function)")
        if not names & (self.unknowns | self.params) and not (e.is_Add or e.is_Mul):
            out = self.known(e, names)  # sin(u), sqrt(g): one derived input or constant per function
        elif e.is_Add or e.is_Mul:
            out = e.func(*[self.conv(a) for a in e.args])
        elif e.is_Pow:
            out = self.power(e)
        elif isinstance(e, _FUNCS):
            out = self.function(e)
        else:
            self.fail(f"cannot make {e} polynomial", "use + - * / rational powers and the functions of "
                      "docs/polynomialisation.md")
        self.memo[e] = out
        return out

    def known(self, e: sp.Expr, names: set[str]) -> sp.Expr:
        head = type(e).__name__.lower() if isinstance(e, sp.Function) else ("sqrt" if e.is_Pow else "known")
        if e.is_Pow and e.exp != sp.Rational(1, 2):
            head = "pow"
        if not names & self.inputs:  # constants only: a new known constant
            value = e.xreplace({constant(c): sp.Float(repr(float(v)), 30) for c, v in self.m.constants.items()})
            v = complex(sp.N(value, 30))
            if abs(v.imag) > 1e-12 * max(1.0, abs(v.real)) or v != v:
                self.fail(f"{e} is not a real number", "check the constants it uses")
            name = self.fresh(f"c_{head}")
            self.new_constants[name] = float(v.real)
            self.definitions[name] = e
            return constant(name)
        name = self.fresh(f"{head}_")
        self.derived[name] = e
        self.definitions[name] = e
        return jet(name)

    def power(self, e: sp.Expr) -> sp.Expr:
        b, x = e.args
        if not x.is_Rational:
            self.fail(f"the exponent of {e} is not a rational number", "use an integer or a rational exponent")
        if x.is_Integer:
            return self.conv(b) ** x
        p, q = int(x.p), int(x.q)
        key = ("root", b, q)
        if key not in self.memo:
            B = self.conv(b)
            r = self.fresh("sqrt" if q == 2 else "root")
            self.new_unknowns.append(r)
            self.definitions[r] = b ** sp.Rational(1, q)
            self.define(r, jet(r) ** q, B)
            if q % 2 == 0:
                self.branches.append((f"{r} >= 0", f"{r} = ({text_of(b)})**(1/{q}) is the non-negative root"))
                self.branches.append((f"{text_of(b)} >= 0", f"the argument of the root {r}"))
            self.memo[key] = jet(r)
        k, m = divmod(p, q)
        return self.conv(b) ** k * self.memo[key] ** m

    def function(self, e: sp.Expr) -> sp.Expr:
        g = e.args[0]
        if isinstance(e, (sp.Abs, sp.sign)):
            s = self.sign_of(g, e)
            return s * self.conv(g) if isinstance(e, sp.Abs) else sp.Integer(s)
        if isinstance(e, sp.exp):
            n, g1 = g.as_coeff_Mul()
            if n.is_Integer and n > 1:
                return self.conv(sp.exp(g1)) ** int(n)
        if isinstance(e, (sp.sin, sp.cos)):
            return self.trig(e, g)
        G = self.conv(g)
        dG = self.d(G)
        prefix = type(e).__name__
        v = self.fresh(prefix)
        self.new_unknowns.append(v)
        self.definitions[v] = e
        V = jet(v)
        if isinstance(e, sp.exp):
            self.define(v, jet(v, 1), V * dG)
            self.branches.append((f"{v} > 0", f"{v} = {text_of(e)}"))
        elif isinstance(e, sp.log):
            self.define(v, G * jet(v, 1), dG)
            self.branches.append((f"{text_of(g)} > 0", f"the argument of {v} = {text_of(e)}"))
        elif isinstance(e, sp.tan):
            self.define(v, jet(v, 1), (1 + V ** 2) * dG)
        else:  # tanh
            self.define(v, jet(v, 1), (1 - V ** 2) * dG)
            self.branches.append((f"1 - {v}**2 > 0", f"{v} = {text_of(e)}"))
        return V

    def trig(self, e: sp.Expr, g: sp.Expr) -> sp.Expr:
        key = ("trig", g)
        if key not in self.memo:
            G = self.conv(g)
            dG = self.d(G)
            # sin(g) differential if the model uses it, cos(g) only where it uses cos(g) alone
            first_sin = isinstance(e, sp.sin) or any(sp.sin(g) in (q.lhs - q.rhs).atoms(sp.sin)
                                                     for q in self.m.equations)
            s = self.fresh("sin")
            c = f"cos{s[3:]}" if f"cos{s[3:]}" not in self.taken else self.fresh("cos")
            self.taken |= {c, f"def_{c}"}
            S, C = jet(s), jet(c)
            self.definitions[s], self.definitions[c] = sp.sin(g), sp.cos(g)
            if first_sin:
                self.new_unknowns += [s, c]
                self.define(s, jet(s, 1), C * dG)
            else:
                self.new_unknowns += [c, s]
                self.define(c, jet(c, 1), -S * dG)
            self.define(c if first_sin else s, S ** 2 + C ** 2, sp.Integer(1))
            self.memo[key] = (S, C)
        S, C = self.memo[key]
        return S if isinstance(e, sp.sin) else C

    # -- signs from the valid region ---------------------------------------
    def region(self) -> list[sp.Expr]:
        if self._region is None:
            m = self.m
            scope = Scope(signals=frozenset(m.unknowns + m.inputs), der_allowed=frozenset(),
                          constants=frozenset(m.constants) | frozenset(m.parameters),
                          der_role="allowed in a valid-region condition", functions=True)
            raw = (m.simulation or {}).get("valid_region") or []
            out = []
            for i, text in enumerate(raw if isinstance(raw, list) else [raw]):
                text = str(text)
                op = next((o for o in _OPS if o in text), None)
                if op is None:
                    continue
                lhs_t, rhs_t = text.split(op, 1)
                where = f"simulation.valid_region[{i}]"
                lhs = parse_expression(lhs_t, scope, where=where, file=m.path)
                rhs = parse_expression(rhs_t, scope, where=where, file=m.path)
                out.append(sp.expand(lhs - rhs if op in (">=", ">") else rhs - lhs))
            self._region = out
        return self._region

    def sign_of(self, g: sp.Expr, e: sp.Expr) -> int:
        for margin in self.region():  # margin >= 0 on the region
            for sign in (1, -1):
                gs = sp.expand(sign * g)
                ratio = sp.cancel(gs / margin)
                if ratio.is_number and ratio.is_positive:
                    return sign
                rest = sp.expand(gs - margin)
                if rest.is_number and rest.is_nonnegative:
                    return sign
        self.fail(f"the sign of {text_of(g)} in {text_of(e)} is not fixed", f"add a condition such as "
                  f"'{text_of(g)} >= 0' (or '<= 0') to simulation.valid_region, so that {text_of(e)} can be "
                  f"replaced by ±({text_of(g)})")


def nonzero_condition(den: sp.Expr) -> str | None:
    return None if den.is_number else f"{text_of(den)} != 0"


def convert_equation(tp: TwinPass, lhs: sp.Expr, rhs: sp.Expr):
    L, R = tp.conv(lhs), tp.conv(rhs)
    num, den = clear_denominators(L - R)
    return L, R, num, den
