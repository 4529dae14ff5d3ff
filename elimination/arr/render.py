"""Human-readable renderings of an ARR bundle: plain text and LaTeX (stdlib only).

Both work on the bundle's AST, so they show exactly what consumers read:
``y1''`` (text) or ``\\ddot{y}_{1}`` (LaTeX), never ``Derivative(y1(t), (t, 2))``.
"""
from __future__ import annotations

import re
from fractions import Fraction

from .bundle import ArrBundle
from .nodes import Node

_GREEK = {"alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa", "lambda",
          "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi", "omega",
          "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi", "Omega"}
_NAME = re.compile(r"^([A-Za-z]+?)_?(\d+)$")


def _fmt_orders(orders: dict[str, int]) -> str:
    return ", ".join(f"{k}: {v}" for k, v in orders.items()) or "-"


def _terms(node: Node) -> int:
    return len(node["args"]) if node.get("op") == "add" else 1


def render_text(bundle: ArrBundle) -> str:
    """Plain-text report: each ARR with its MSO, equations, orders, parameters, faults and relation."""
    outs = bundle.signal_names("output")
    ins = bundle.signal_names("input")
    lines = [f"{bundle.system}: {len(bundle.arrs)} ARR{'s' if len(bundle.arrs) != 1 else ''} "
             f"(method {bundle.method})",
             f"signals:    outputs {', '.join(outs) or '-'}; inputs {', '.join(ins) or '-'}",
             f"parameters: {', '.join(p['name'] for p in bundle.parameters) or '-'}",
             f"constants:  {', '.join(f'{k} = {v:g}' for k, v in bundle.constants.items()) or '-'}"]
    for a in bundle.arrs:
        head = f"{a.name}" + (f"  from {a.mso}" if a.mso else "  (input-output equation of the whole model)")
        lines += ["", head,
                  f"  equations:  {', '.join(a.equations)}",
                  f"  orders:     {_fmt_orders(a.orders)}",
                  f"  parameters: {', '.join(a.parameters) or '-'}",
                  f"  faults:     {', '.join(a.faults) or '-'}",
                  f"  terms:      {_terms(a.expr)}"]
        if a.method is not None:
            lines.append(f"  method:     {a.method}" + "".join(f"\n    ({t['method']} failed: {t['error']})"
                                                          for t in a.attempts))
        lines.append(f"  0 = {a.text}")
    return "\n".join(lines) + "\n"


# -- summary ----------------------------------------------------------------
#: A relation whose text is at most this long is shown in full by the summary.
SUMMARY_FULL_CHARS = 400
#: The leading terms of a longer relation fill about this many characters.
SUMMARY_HEAD_CHARS = 160


def render_summary(bundle: ArrBundle) -> str:
    """A short report (``rpinn derive --format summary``, ``make demo``): the model, then per ARR its MSO,
    orders, term count, parameters and faults, and the relation: in full when it is short
    (:data:`SUMMARY_FULL_CHARS`), else its first terms and its size."""
    from .nodes import to_text

    outs, ins = bundle.signal_names("output"), bundle.signal_names("input")
    n = len(bundle.arrs)
    lines = [f"{bundle.system}: {n} ARR{'s' if n != 1 else ''} (method {bundle.method}); outputs "
             f"{', '.join(outs) or '-'}; inputs {', '.join(ins) or '-'}; parameters "
             f"{', '.join(p['name'] for p in bundle.parameters) or '-'}"]
    for a in bundle.arrs:
        terms = _terms(a.expr)
        method = getattr(a, "method", None)
        lines += ["", f"{a.name}" + (f" from {a.mso}" if a.mso else " (whole model)")
                  + f": orders {_fmt_orders(a.orders)}; {terms} term{'s' if terms != 1 else ''}; parameters "
                  f"{', '.join(a.parameters) or '-'}; faults {', '.join(a.faults) or '-'}"
                  + (f"; method {method}" if method else "")]
        text = a.text or to_text(a.expr)
        if len(text) <= SUMMARY_FULL_CHARS or a.expr.get("op") != "add":
            lines.append(f"  0 = {text}")
            continue
        args, k = a.expr["args"], 1
        while k < len(args) and len(to_text({"op": "add", "args": args[:k + 1]})) <= SUMMARY_HEAD_CHARS:
            k += 1
        head = to_text({"op": "add", "args": args[:k]})
        lines.append(f"  0 = {head} + ...  ({terms - k} more terms; {len(text):,} characters in all: "
                     f"--format text shows it)")
    return "\n".join(lines) + "\n"


# -- LaTeX ------------------------------------------------------------------
def latex_name(name: str) -> str:
    """``alpha`` -> ``\\alpha``, ``y1`` -> ``y_{1}``, ``b1`` -> ``b_{1}``, ``Ke`` -> ``\\mathit{Ke}``."""
    m = _NAME.match(name)
    if m:
        base, sub = m.group(1), m.group(2)
        base = f"\\{base}" if base in _GREEK else (base if len(base) == 1 else f"\\mathit{{{base}}}")
        return f"{base}_{{{sub}}}"
    if name in _GREEK:
        return f"\\{name}"
    if "_" in name:
        base, sub = name.split("_", 1)
        return f"{latex_name(base)}_{{\\mathrm{{{sub}}}}}"
    return name if len(name) == 1 else f"\\mathit{{{name}}}"


def _jet_latex(name: str, d: int) -> str:
    base = latex_name(name)
    if d == 0:
        return base
    m = re.match(r"^(.*?)(_\{.*\})$", base)
    core, sub = (m.group(1), m.group(2)) if m else (base, "")
    if d <= 2:
        return f"\\{'d' * d}ot{{{core}}}{sub}"
    return f"{core}{sub}^{{({d})}}"


def _num_latex(s: str) -> str:
    f = Fraction(s)
    if f.denominator == 1:
        return str(f.numerator)
    sign = "-" if f < 0 else ""
    return f"{sign}\\frac{{{abs(f.numerator)}}}{{{f.denominator}}}"


def expr_latex(node: Node) -> list[str]:
    """LaTeX of each top-level term (signs included), in the AST's order."""
    def go(n: Node, prec: int) -> str:
        if "num" in n:
            t = _num_latex(n["num"])
            return f"\\left({t}\\right)" if t.startswith("-") and prec > 1 else t
        if "sig" in n or "var" in n:
            return _jet_latex(n.get("sig", n.get("var")), n["d"])
        if "par" in n or "const" in n:
            return latex_name(n.get("par", n.get("const")))
        op, args = n["op"], n["args"]
        if op == "add":
            parts = [go(args[0], 1)] + [_signed(go(a, 1)) for a in args[1:]]
            s = " ".join(parts)
            return f"\\left({s}\\right)" if prec > 1 else s
        if op == "mul":
            lead = ""
            rest = args
            if "num" in args[0]:
                v = args[0]["num"]
                rest = args[1:]
                if v == "-1":
                    lead = "-"
                elif v.startswith("-"):
                    lead = "-" + _num_latex(v[1:]) + " "
                else:
                    lead = _num_latex(v) + " "
            return lead + " ".join(go(a, 2) for a in rest)
        base = go(args[0], 3)
        if "^" in base:   # y^{(4)} squared: no double superscript
            base = f"\\left({base}\\right)"
        return f"{base}^{{{args[1]['num']}}}"

    def _signed(t: str) -> str:
        return f"- {t[1:]}" if t.startswith("-") else f"+ {t}"

    if node.get("op") == "add":
        first = go(node["args"][0], 1)
        return [first] + [_signed(go(a, 1)) for a in node["args"][1:]]
    return [go(node, 0)]


def render_latex(bundle: ArrBundle, *, per_line: int = 4) -> str:
    """A LaTeX fragment (``amsmath``): one ``align*`` block per ARR, ``per_line`` terms per line."""
    out = [f"% {bundle.system}: ARRs by {bundle.method} (rpinn)"]
    for a in bundle.arrs:
        terms = expr_latex(a.expr)
        rows = [" ".join(terms[i:i + per_line]) for i in range(0, len(terms), per_line)]
        label = a.name + (f" ({a.mso})" if a.mso else "")
        out.append(f"% {label}: orders {_fmt_orders(a.orders)}; parameters {', '.join(a.parameters) or '-'}; "
                   f"faults {', '.join(a.faults) or '-'}")
        out.append("\\begin{align*}")
        out.append(f"\\mathrm{{{a.name}}}:\\quad 0 &= " + " \\\\\n  &\\quad ".join(rows))
        out.append("\\end{align*}")
    return "\n".join(out) + "\n"


def render(bundle: ArrBundle, fmt: str) -> str:
    """``fmt`` in ``text``, ``summary``, ``latex``, ``json``."""
    if fmt == "text":
        return render_text(bundle)
    if fmt == "summary":
        return render_summary(bundle)
    if fmt == "latex":
        return render_latex(bundle)
    if fmt == "json":
        return bundle.to_json()
    raise ValueError(f"unknown format {fmt!r}")


__all__ = ["render", "render_text", "render_summary", "render_latex", "expr_latex", "latex_name"]
