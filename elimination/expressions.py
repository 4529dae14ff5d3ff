"""A small, safe parser for the model file's expression syntax.

Grammar (``^`` and ``**`` are both power, right-associative)::

    equation := expr '=' expr
    expr     := term (('+' | '-') term)*
    term     := unary (('*' | '/') unary)*
    unary    := ('+' | '-') unary | power
    power    := atom (('^' | '**') unary)?
    atom     := NUMBER | NAME | 'der' '(' NAME [',' INT] ')' | FUNC '(' expr ')' | '(' expr ')'

``FUNC`` (:data:`FUNCTIONS`: sqrt, exp, log, sin, cos, tan, tanh, abs, sign) and rational
exponents are accepted only where ``Scope.functions`` is set (model equations and outputs,
which :mod:`rpinn.elimination.polynomial_twin` makes polynomial); elsewhere they are rejected.

Names become plain sympy symbols through :mod:`rpinn.elimination.jets`, so
identifiers that clash with sympy built-ins (``I``, ``E``, ``S``, ``N``, ``Q``,
``beta``, ``gamma``, ``lambda``) stay plain symbols, and nothing is ever
``eval``-ed. Numbers are exact rationals (``0.1`` is ``1/10``).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

import sympy as sp

from .arr import ModelError
from .jets import constant, jet

_TOKEN = re.compile(r"""
    (?P<num>(\d+\.\d*|\.\d+|\d+)([eE][+-]?\d+)?)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>\*\*|[-+*/^(),=])
  | (?P<space>\s+)
  | (?P<bad>.)
""", re.VERBOSE)

_FUNCTION_HINTS = {
    "sqrt": "introduce an algebraic variable s with s**2 = (argument) and use s",
    "exp": "introduce an algebraic variable z = exp(g) with der(z) = der(g)*z",
    "log": "introduce an algebraic variable z = log(g) with g*der(z) = der(g)",
    "sin": "introduce variables s = sin(g), c = cos(g) with der(s) = der(g)*c, der(c) = -der(g)*s",
    "cos": "introduce variables s = sin(g), c = cos(g) with der(s) = der(g)*c, der(c) = -der(g)*s",
    "tanh": "introduce an algebraic variable z = tanh(g) with der(z) = der(g)*(1 - z**2)",
    "abs": "split the model into regions where the sign is known",
}

# the functions a model equation may use (rpinn.elimination.polynomial_twin makes them polynomial)
FUNCTIONS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "sqrt": sp.sqrt, "exp": sp.exp, "log": sp.log, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan,
    "tanh": sp.tanh, "abs": sp.Abs, "sign": sp.sign,
}


@dataclass(frozen=True)
class Scope:
    """What names mean while parsing.

    ``signals``: time-varying names (their symbol is ``jet(name, 0)``).
    ``der_allowed``: names ``der()`` may be applied to.
    ``constants``: time-invariant names (parameters, known constants).
    """

    signals: frozenset[str]
    der_allowed: frozenset[str]
    constants: frozenset[str]
    der_role: str = "a state"
    functions: bool = False  # sqrt, exp, ... and rational exponents (model equations: polynomialised)


#: Deepest parenthesis nesting accepted in an expression (deeper ones are refused with a clear message,
#: never a RecursionError).
MAX_NESTING = 100


def _no_recursion(parse):
    """Run ``parse()``; a RecursionError (e.g. thousands of unary minus signs) becomes a ModelError."""
    def run(text, where, file):
        try:
            return parse()
        except RecursionError:
            raise ModelError(f"the expression is nested too deeply ({len(text)} characters)", file=file,
                             where=where, fix="simplify the expression") from None
    return run


class _Parser:
    def __init__(self, text: str, scope: Scope, where: str, file: str | None,
                 suggest: Callable[[str], str]):
        self.text = text
        self.scope = scope
        self.where = where
        self.file = file
        self.suggest = suggest
        self.tokens: list[tuple[str, str, int]] = []
        for m in _TOKEN.finditer(text):
            kind = m.lastgroup
            if kind == "space":
                continue
            if kind == "bad":
                self.fail(f"unexpected character {m.group()!r} at column {m.start() + 1} of {text!r}",
                          "use only names, numbers, + - * / ^ ** ( ) and der(x) or der(x, k)")
            self.tokens.append((kind, m.group(), m.start()))
        depth = deepest = 0
        for _kind, value, _col in self.tokens:
            depth += (value == "(") - (value == ")")
            deepest = max(deepest, depth)
        if deepest > MAX_NESTING:
            self.fail(f"the expression nests {deepest} parentheses deep (at most {MAX_NESTING})",
                      "simplify the expression (expand it, or name a part as an algebraic variable)")
        self.pos = 0

    # -- helpers -------------------------------------------------------
    def fail(self, what: str, fix: str):
        raise ModelError(what, file=self.file, where=self.where, fix=fix)

    def peek(self) -> tuple[str, str, int] | None:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def take(self, value: str | None = None) -> tuple[str, str, int]:
        tok = self.peek()
        if tok is None:
            self.fail(f"expression {self.text!r} ends too early",
                      "check for a missing operand or closing parenthesis")
        if value is not None and tok[1] != value:
            self.fail(f"expected {value!r} at column {tok[2] + 1} of {self.text!r}, found {tok[1]!r}",
                      "check the parentheses and operators")
        self.pos += 1
        return tok

    # -- grammar -------------------------------------------------------
    def parse_equation(self) -> tuple[sp.Expr, sp.Expr]:
        lhs = self.expr()
        tok = self.peek()
        if tok is None or tok[1] != "=":
            self.fail(f"{self.text!r} is not an equation (no '=')", "write it as 'lhs = rhs'")
        self.take("=")
        rhs = self.expr()
        self.end()
        return lhs, rhs

    def parse_expression(self) -> sp.Expr:
        e = self.expr()
        self.end()
        return e

    def end(self):
        tok = self.peek()
        if tok is not None:
            if tok[1] == "=":
                self.fail(f"more than one '=' in {self.text!r}", "write one equation per entry")
            self.fail(f"unexpected {tok[1]!r} at column {tok[2] + 1} of {self.text!r}",
                      "check for a missing operator")

    def expr(self) -> sp.Expr:
        out = self.term()
        while (tok := self.peek()) is not None and tok[1] in "+-" and tok[0] == "op":
            self.take()
            rhs = self.term()
            out = out + rhs if tok[1] == "+" else out - rhs
        return out

    def term(self) -> sp.Expr:
        out = self.unary()
        while (tok := self.peek()) is not None and tok[1] in ("*", "/"):
            self.take()
            rhs = self.unary()
            if tok[1] == "*":
                out = out * rhs
            else:
                if rhs == 0:
                    self.fail(f"division by zero in {self.text!r}", "remove the division by 0")
                out = out / rhs
        return out

    def unary(self) -> sp.Expr:
        tok = self.peek()
        if tok is not None and tok[1] in ("+", "-") and tok[0] == "op":
            self.take()
            inner = self.unary()
            return -inner if tok[1] == "-" else inner
        return self.power()

    def power(self) -> sp.Expr:
        base = self.atom()
        tok = self.peek()
        if tok is not None and tok[1] in ("^", "**"):
            self.take()
            exponent = self.unary()
            if self.scope.functions and not exponent.is_Integer:
                if exponent.is_Rational:
                    return base ** exponent
                self.fail(f"exponent {exponent} in {self.text!r} is not an integer or a rational number",
                          "write a number such as 2, -1, 1/2 or 1.5 as the exponent; an irrational or symbolic "
                          "exponent (x^a, x^sqrt(2)) cannot be made polynomial: introduce the power as a new "
                          "variable with its own equation")
            if not exponent.is_Integer:
                self.fail(f"exponent {exponent} in {self.text!r} is not an integer: the equation is not polynomial",
                          "use integer powers only; for a root introduce an auxiliary algebraic variable "
                          "(e.g. s with s**2 = x), as Remark 1 of the R-PINN paper does")
            return base ** exponent
        return base

    def atom(self) -> sp.Expr:
        kind, value, col = self.take()
        if kind == "num":
            return sp.Rational(value)
        if value == "(":
            e = self.expr()
            self.take(")")
            return e
        if kind == "name":
            nxt = self.peek()
            if nxt is not None and nxt[1] == "(":
                return self.call(value, col)
            return self.name(value)
        self.fail(f"unexpected {value!r} at column {col + 1} of {self.text!r}", "check the expression syntax")

    def call(self, fname: str, col: int) -> sp.Expr:
        if fname != "der" and self.scope.functions:
            if fname not in FUNCTIONS:
                self.fail(f"unknown function {fname}() in {self.text!r}",
                          f"the functions rpinn can make polynomial are {', '.join(sorted(FUNCTIONS))}; rewrite "
                          f"{fname}() with them or with auxiliary variables")
            self.take("(")
            arg = self.expr()
            self.take(")")
            return FUNCTIONS[fname](arg)
        if fname != "der":
            hint = _FUNCTION_HINTS.get(fname, "rewrite it with auxiliary algebraic variables so that every "
                                              "equation is polynomial")
            self.fail(f"function {fname}() is not polynomial", f"{hint} (Remark 1 of the R-PINN paper)")
        self.take("(")
        kind, target, tcol = self.take()
        if kind != "name":
            self.fail(f"der() needs a variable name, found {target!r} in {self.text!r}", "write der(x) or der(x, k)")
        order = 1
        if (tok := self.peek()) is not None and tok[1] == ",":
            self.take(",")
            k_kind, k_val, _ = self.take()
            if k_kind != "num" or not k_val.isdigit() or int(k_val) < 1:
                self.fail(f"derivative order {k_val!r} in der({target}, …) is not a positive integer",
                          "write der(x, k) with k = 1, 2, …")
            order = int(k_val)
        self.take(")")
        if target not in self.scope.der_allowed:
            if target in self.scope.signals or target in self.scope.constants:
                self.fail(f"der({target}): {target} is not {self.scope.der_role}",
                          f"only {self.scope.der_role.split(' ', 1)[-1]}s can be differentiated here; "
                          f"declare {target} under 'states' if it is dynamic")
            self.fail(f"der({target}): {target} is not declared{self.suggest(target)}",
                      f"declare {target} under 'states'")
        return jet(target, order)

    def name(self, value: str) -> sp.Expr:
        if value in self.scope.signals:
            return jet(value, 0)
        if value in self.scope.constants:
            return constant(value)
        if value == "der":
            self.fail("der must be called as der(x) or der(x, k)", "add the parentheses")
        self.fail(f"symbol {value!r} is used but not declared{self.suggest(value)}",
                  f"declare {value} under states, algebraic, inputs, constants or parameters")


def parse_equation(text: str, scope: Scope, *, where: str, file: str | None = None,
                   suggest: Callable[[str], str] = lambda _n: "") -> tuple[sp.Expr, sp.Expr]:
    """Parse ``lhs = rhs`` into two sympy expressions."""
    return _no_recursion(lambda: _Parser(str(text), scope, where, file, suggest).parse_equation())(
        str(text), where, file)


def parse_expression(text: str, scope: Scope, *, where: str, file: str | None = None,
                     suggest: Callable[[str], str] = lambda _n: "") -> sp.Expr:
    """Parse a single expression (no ``=``)."""
    return _no_recursion(lambda: _Parser(str(text), scope, where, file, suggest).parse_expression())(
        str(text), where, file)


def clear_denominators(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``expr = num/den`` with ``num`` an expanded polynomial; returns (num, den)."""
    num, den = sp.fraction(sp.together(expr))
    return sp.expand(num), sp.expand(den)
