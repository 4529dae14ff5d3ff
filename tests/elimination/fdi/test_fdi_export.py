"""The exported standalone module: same numbers as the library, numpy only, no name collisions."""
from __future__ import annotations

import ast as pyast
import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from rpinn.elimination import arr as A
from rpinn.elimination.arr import Arr, ArrBundle
from rpinn.elimination.fdi.differentiators import SavitzkyGolay
from rpinn.elimination.fdi.export import export_python
from rpinn.elimination.fdi.report import calibrate_generator, diagnose
from rpinn.elimination.fdi.residuals import ResidualGenerator

from conftest import as_columns


def load_module(path):
    spec = importlib.util.spec_from_file_location(f"exported_{abs(hash(str(path)))}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def write(tmp_path, source, name="gen.py"):
    p = tmp_path / name
    p.write_text(source)
    return load_module(p)


def test_exported_module_equals_the_library_on_friction(tmp_path, friction_bundle, simulate_friction):
    gen = ResidualGenerator(friction_bundle)
    cal = calibrate_generator(gen, nominal=as_columns(simulate_friction(seed=1)))
    sim = simulate_friction(seed=2, fault="f1=2.0@0.5")
    data = as_columns(sim)
    rep = diagnose(gen, data, cal)
    mod = write(tmp_path, export_python(gen, cal))
    signals = {**sim.inputs, **sim.outputs}
    values, valid, stat = mod.residuals(sim.t, signals, data["jump_times"])
    for name in gen.names:
        assert np.array_equal(values[name], rep.residuals.values[name])
        assert np.array_equal(valid[name], rep.residuals.valid[name])
        assert np.array_equal(stat[name], rep.residuals.statistic(name))
    det = mod.detect(sim.t, signals, data["jump_times"])
    for name, a in rep.alarms.items():
        assert det[name] == {"alarm": a.alarm, "first_alarm": a.first_alarm, "threshold": a.threshold}
    assert mod.diagnose([n for n, d in det.items() if d["alarm"]]) == rep.diagnosis.diagnosis == ["f1"]
    # jets given directly
    for n in gen.names:
        direct = mod.evaluate(gen.jets(data, arr=n), [n])
        assert np.array_equal(direct[n], rep.residuals.values[n])
        mine = mod.estimate_jets(sim.t, signals, n)
        assert all(np.array_equal(v, gen.jets(data, arr=n)[k]) for k, v in mine.items())


def test_module_imports_only_numpy_and_math(tmp_path, friction_bundle):
    src = export_python(ResidualGenerator(friction_bundle))
    roots = set()
    for node in pyast.walk(pyast.parse(src)):
        if isinstance(node, pyast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, pyast.ImportFrom):
            roots.add(node.module.split(".")[0])
    assert roots == {"numpy", "math"}
    p = tmp_path / "m.py"
    p.write_text(src)
    # importable in a fresh interpreter without rpinn on the path
    code = ("import sys; sys.path.insert(0, %r); import m; "
            "assert not any(k.startswith('rpinn') for k in sys.modules); print(m.ARRS)" % str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "ARR1" in out.stdout


COLLIDING = ["t", "np", "math", "evaluate", "residuals", "ARRS", "_x", "_o", "_w", "_mul", "_np", "BLOCK"]


def colliding_bundle() -> ArrBundle:
    """x' = -a x + b u with every name taken from the module's own vocabulary:
    output 't', input 'np', parameter 'math', constant '_w'."""
    expr = A.add(A.sig("t", 1), A.mul(A.par("math"), A.sig("t", 0)),
                 A.mul(A.num(-1), A.const("_w"), A.sig("np", 0)))
    extra = A.add(*[A.mul(A.num(i + 1), A.sig(n, 0)) for i, n in enumerate(COLLIDING)])
    return ArrBundle(system="evaluate", method="hand",
                     signals=[{"name": "t", "role": "output"}, {"name": "np", "role": "input"}]
                     + [{"name": n, "role": "output"} for n in COLLIDING if n not in ("t", "np")],
                     parameters=[{"name": "math", "guess": 1.0, "bounds": [None, None], "true": 2.0}],
                     constants={"_w": 0.5},
                     arrs=[Arr(name="np", equations=["e1"], expr=expr, faults=["t"]),
                           Arr(name="t", equations=["e2"], expr=extra, faults=["np"])])


def test_model_names_never_collide_with_module_identifiers(tmp_path, rng):
    gen = ResidualGenerator(colliding_bundle(), differentiator=SavitzkyGolay(window=21, degree=4))
    tt = np.linspace(0, 3, 600)
    y = np.sin(2 * tt)
    cols = {n: rng.normal(size=tt.size) for n in COLLIDING}
    cols.update({"t": y, "np": (2 * np.cos(2 * tt) + 2.0 * y) / 0.5})
    lib = gen.evaluate({"t": tt, "jump_times": [], "signals": cols})
    mod = write(tmp_path, export_python(gen))
    values, valid, stat = mod.residuals(tt, cols, [])
    for name in ("np", "t"):
        assert np.array_equal(values[name], lib.values[name])
        assert np.array_equal(stat[name], lib.statistic(name))
    # the relation holds on the analytic signals: residual ~0 (the module's own `t` was not shadowed)
    assert np.max(np.abs(values["np"][valid["np"]])) < 1e-3
    expected = sum((i + 1) * cols[n] for i, n in enumerate(COLLIDING))
    v = valid["t"]
    # 't' ARR is linear in smoothed values: compare with the smoothed truth
    jets = gen.jets({"t": tt, "jump_times": [], "signals": cols})
    smoothed = sum((i + 1) * jets[(n, 0)] for i, n in enumerate(COLLIDING))
    np.testing.assert_allclose(values["t"][v], smoothed[v], rtol=1e-12, atol=1e-12)
    assert not np.allclose(values["t"][v], expected[v])  # noise was smoothed, as the library does
    assert mod.SYSTEM == "evaluate" and mod.ARRS == ["np", "t"] and callable(mod.evaluate)


def test_module_without_thresholds_refuses_detect(tmp_path, friction_bundle):
    mod = write(tmp_path, export_python(ResidualGenerator(friction_bundle)))
    assert mod.THRESHOLDS is None
    with pytest.raises(ValueError, match="without thresholds"):
        mod.detect(np.linspace(0, 1, 1000), {"U": np.zeros(1000), "y1": np.zeros(1000), "y2": np.zeros(1000)})
    with pytest.raises(KeyError, match="no signal 'U'"):
        mod.residuals(np.linspace(0, 1, 1000), {"y1": np.zeros(1000), "y2": np.zeros(1000)})
    with pytest.raises(ValueError, match="strictly increasing"):
        mod.residuals(np.zeros(1000), {"U": np.zeros(1000), "y1": np.zeros(1000), "y2": np.zeros(1000)})
