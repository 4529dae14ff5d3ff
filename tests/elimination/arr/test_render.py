"""Text and LaTeX renderings of a bundle."""
from __future__ import annotations

from rpinn.elimination import arr as A
from rpinn.elimination.arr import expr_latex, latex_name, render, render_text


def _bundle():
    expr = A.add(A.mul(A.num("1/2"), A.const("Ke"), A.sig("y1", 2)),
                 A.mul(A.num(-1), A.par("alpha"), A.pow_(A.sig("U", 4), 2)), A.sig("y2", 1))
    arr = A.Arr(name="ARR2", equations=["e1", "y1"], expr=expr, faults=["f1"], mso="MSO2")
    return A.ArrBundle(system="demo", method="groebner",
                       signals=[{"name": "y1", "role": "output"}, {"name": "y2", "role": "output"},
                                {"name": "U", "role": "input"}],
                       parameters=[{"name": "alpha", "guess": 1.0, "bounds": [0.0, None], "true": None}],
                       constants={"Ke": 0.1}, arrs=[arr])


def test_latex_names():
    assert latex_name("alpha") == "\\alpha"
    assert latex_name("y1") == "y_{1}"
    assert latex_name("a01") == "a_{01}"
    assert latex_name("Ke") == "\\mathit{Ke}"
    assert latex_name("U") == "U"


def test_latex_terms():
    terms = expr_latex(_bundle().arrs[0].expr)
    assert terms == ["\\frac{1}{2} \\mathit{Ke} \\ddot{y}_{1}", "- \\alpha \\left(U^{(4)}\\right)^{2}", "+ \\dot{y}_{2}"]


def test_text_report():
    text = render_text(_bundle())
    assert "ARR2  from MSO2" in text
    assert "orders:     U: 4, y1: 2, y2: 1" in text
    assert "0 = (1/2)*Ke*y1'' - alpha*U^(4)**2 + y2'" in text
    assert render(_bundle(), "json") == _bundle().to_json()
