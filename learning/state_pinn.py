"""The classic state PINN baseline, in the same backend (``method="state-pinn"``).

A network approximates *every* unknown of the model (states and algebraic
variables, measured or not) on each segment; the loss is
``w_y * MSE_y + w_r * MSE_r`` with ``MSE_y`` the output equations
(``y - g(x) = 0`` with the measured ``y``, divided by the output's standard
deviation) and ``MSE_r`` the dynamic and algebraic equations of the bundle's
``model`` section (AST with ``var`` nodes), each divided by the RMS size of its
terms, recomputed every epoch (the unmeasured variables' magnitudes are
unknown at the start, so a fixed scale cannot be chosen in advance). Each
unknown that no output measures directly gets a learnable log-scale.
Inputs enter at order 0 from the data. Parameters: variable projection when
the equations are affine in them (as for the R-PINN), else guess-scaled
gradient variables. Same warm-up / Adam / L-BFGS schedule as :mod:`.fit`.
"""
from __future__ import annotations

import math
import time

import torch

from rpinn.elimination.ast import names_of, signal_orders
from rpinn.elimination.errors import TrainingError

from .compiler import compile_expr
from .context import generator, torch_context
from .derivatives import get_engine
from .layout import Layout
from .loss import ArrLoss
from .network import SignalSurrogate
from .optim import Trainer
from .parameters import FittedParameters
from .result import FitResult
from .series import from_data


class _Eq:
    """A model equation viewed as an ARR-like object for :class:`ArrLoss`."""

    def __init__(self, e):
        self.name, self.expr = e["name"], e["expr"]
        self.parameters = names_of(self.expr, "par")


def _direct_output(expr, unknowns):
    """``(output, unknown)`` if the equation is ``y - x`` (or ``x - y``), else None."""
    if expr.get("op") != "add" or len(expr["args"]) != 2:
        return None
    sigs, vars_ = signal_orders(expr, "sig"), signal_orders(expr, "var")
    if len(sigs) == 1 and len(vars_) == 1 and max(sigs.values()) == 0 and max(vars_.values()) == 0:
        return next(iter(sigs)), next(iter(vars_))
    return None


def fit_state_pinn(bundle, data, config, *, progress=None) -> FitResult:
    if not bundle.model:
        raise TrainingError("the bundle has no model section, which the state PINN needs", where="bundle",
                            fix="derive the bundle with rpinn >= this version (it writes the 'model' key)")
    with torch_context(config) as (device, dtype):
        return _fit(bundle, data, config, device, dtype, progress)


def _fit(bundle, data, config, device, dtype, progress):
    t_start = time.perf_counter()
    torch.manual_seed(config.seed)
    gen = generator(config.seed)
    model = bundle.model
    unknowns = list(model["states"]) + list(model["algebraic"])
    eqs = [e for e in model["equations"]]
    phys = [_Eq(e) for e in eqs if e["kind"] != "output"]
    outs = [_Eq(e) for e in eqs if e["kind"] == "output"]
    roles = {s["name"]: s["role"] for s in bundle.signals}
    for e in phys + outs:
        for s, k in signal_orders(e.expr, "sig").items():
            if k > 0:
                raise TrainingError(f"equation {e.name} needs derivative {k} of measured signal {s}",
                                    where=f"model.{e.name}", fix="the state PINN uses measured signals at order 0")
    sig_names = sorted(set().union(*(signal_orders(e.expr, "sig") for e in phys + outs)))
    series = from_data(data, sig_names, roles=roles, segment=config.segments)
    lay = Layout(series, dtype=dtype, device=device, jump_margin=config.jump_margin)
    # scales: measured unknowns from their output, others learnable
    mean = torch.zeros(len(unknowns), dtype=dtype)
    std = torch.ones(len(unknowns), dtype=dtype)
    seg_means = torch.zeros(lay.S, len(unknowns), dtype=dtype)
    direct = {}
    for e in outs:
        d = _direct_output(e.expr, unknowns)
        if d and d[1] in unknowns:
            direct[d[1]] = d[0]
    measured_std = [float(torch.sqrt(((lay.values[o] - (lay.values[o] * lay.w_data).sum()) ** 2 * lay.w_data).sum()))
                    for o in sorted(set(direct.values()))]
    for j, u in enumerate(unknowns):
        if u not in direct and measured_std:
            std[j] = max(sum(measured_std) / len(measured_std), 1e-12)   # a start; refined by the log-scale
        if u in direct:
            v = lay.values[direct[u]]
            m = float((v * lay.w_data).sum())
            s = float(torch.sqrt(((v - m) ** 2 * lay.w_data).sum()).clamp_min(1e-12))
            mean[j], std[j] = m, s
            seg_means[:, j] = (lay.segment_means([direct[u]])[:, 0] - m) / s
    net = SignalSurrogate(unknowns, mean, std, lay.centres, lay.halves, config.hidden, dtype=dtype,
                          generator=gen).to(device)
    net.init_output_bias(seg_means.to(device))
    log_scale = torch.nn.Parameter(torch.zeros(len(unknowns), dtype=dtype, device=device))
    learn_scale = torch.tensor([u not in direct for u in unknowns], device=device)
    engine = get_engine(config.engine)
    lphys = ArrLoss(phys, bundle.constants, bundle.parameters, residual="sum_of_squares", allow_unknowns=True)
    K = max([k for e in phys for k in signal_orders(e.expr, "var").values()] + [0])
    out_fns = [compile_expr(e.expr, bundle.constants, allow_unknowns=True, where=f"model.{e.name}") for e in outs]
    out_scale = []
    for e in outs:
        s = next(iter(signal_orders(e.expr, "sig")), None)
        out_scale.append(float(torch.sqrt(((lay.values[s] - (lay.values[s] * lay.w_data).sum()) ** 2
                                           * lay.w_data).sum()).clamp_min(1e-12)) if s else 1.0)

    names = [p["name"] for p in bundle.parameters]
    use_varpro = config.varpro and lphys.affine
    pars = FittedParameters(names, lphys.guess, lphys.bounds, projected=use_varpro, dtype=dtype, device=device)
    state = {"data_boost": 1.0}

    def jets_at(idx):
        t = lay.take(lay.t, idx)
        d = net.jets(t, None, K, engine)
        factor = torch.where(learn_scale, torch.exp(log_scale), torch.ones_like(log_scale))
        d = torch.cat([d[:1] - net.mean, d[1:]]) * factor + torch.cat([net.mean.expand_as(d[:1]), 0 * d[1:]])
        jets = {n: d[..., j] for j, n in enumerate(unknowns)}
        for s in sig_names:
            jets[s] = lay.take(lay.values[s], idx).unsqueeze(0)
        return jets

    def data_loss(jets, wd):
        total = 0.0
        for f, s in zip(out_fns, out_scale):
            r = f(jets, {}) / s
            total = total + (wd * r * r).sum()
        return total / max(len(out_fns), 1)

    def rescale():
        if config.arr_scale == "data":
            jets = jets_at(lay.full()[0])
            lphys.set_scales({n: v[:, lay.colloc] for n, v in jets.items()}, pars.current())

    def batch_data(g):
        idx, wd, _ = lay.sample(config.batch_size, g)
        ly = data_loss(jets_at(idx), wd)
        return ly, {"loss_y": float(ly.detach())}

    def joint(idx, wd, wc):
        jets = jets_at(idx)
        ly = data_loss(jets, wd)
        if use_varpro:
            pars.values = lphys.solve(jets, wc)
        lr_ = lphys.loss(jets, pars.current(), wc)
        return config.w_y * state["data_boost"] * ly + config.w_r * lr_, {"loss_y": float(ly.detach()), "loss_r": float(lr_.detach())}

    history: dict = {}
    trainer = Trainer(list(net.parameters()) + [log_scale, pars.variable], pars.report, history, progress=progress,
                      deadline=t_start + config.max_seconds, project=pars.project)
    batches = config.batches_per_epoch or max(1, math.ceil(series.n / config.batch_size))
    full = lay.full()
    epoch_hook = {"n": 0}

    def joint_batch(g):
        epoch_hook["n"] += 1
        if epoch_hook["n"] % batches == 1 or batches == 1:
            rescale()
        return joint(*lay.sample(config.batch_size, g))

    try:
        trainer.adam("warm-up", batch_data, config.warmup_epochs, batches, config.lr, gen, config.tol,
                     config.patience, params=list(net.parameters()))
        trainer.lbfgs("warm-up L-BFGS", lambda: (lambda l: (l, {"loss_y": float(l.detach())}))(
            data_loss(jets_at(full[0]), full[1])), config.warmup_lbfgs, config.tol, config.patience,
            params=list(net.parameters()))
        # physics warm-up: the data term weighted 100x, so the unmeasured unknowns become consistent with the
        # equations while the measured ones stay on the data (equal weights at once pull them off the data)
        rescale()
        state["data_boost"] = 100.0
        trainer.lbfgs("physics warm-up", lambda: joint(*full), config.warmup_lbfgs, config.tol, config.patience)
        state["data_boost"] = 1.0
        rescale()
        trainer.adam("joint", joint_batch, config.epochs, batches, config.lr, gen, config.tol, config.patience)
        rescale()
        trainer.lbfgs("joint L-BFGS", lambda: joint(*full), config.lbfgs_iters, config.tol, config.patience)
        if use_varpro:
            pars.values = lphys.solve(jets_at(full[0]), full[2])
    except TrainingError as exc:
        exc.result = _result(bundle, config, pars.report(), t_start, trainer, history, lay, jets_at, outs, out_fns,
                             {"variable_projection": use_varpro})
        raise
    return _result(bundle, config, pars.report(), t_start, trainer, history, lay, jets_at, outs, out_fns,
                   {"variable_projection": use_varpro,
                    "equation_scales": dict(zip([e.name for e in phys], lphys.scales))})


def _result(bundle, config, estimates, t_start, trainer, history, lay, jets_at, outs, out_fns, extra=None):
    fitted, measured = {}, {}
    jets = jets_at(lay.full()[0])
    for e, f in zip(outs, out_fns):
        s = next(iter(signal_orders(e.expr, "sig")), None)
        if s is None:
            continue
        with torch.no_grad():
            fitted[s] = lay.to_numpy((jets[s][0] - f(jets, {})).unsqueeze(-1))[:, 0]
        measured[s] = lay.series.signals[s]
    cfg = config.to_dict()
    cfg.update({"segments_used": lay.S,
                "jump_times": list(lay.series.jumps), "system": bundle.system, "stopped": trainer.stopped,
                **(extra or {})})
    return FitResult(method="state-pinn", estimates=estimates,
                     true={p["name"]: p.get("true") for p in bundle.parameters},
                     seconds=time.perf_counter() - t_start, epochs=trainer.epoch, history=history, config=cfg,
                     fitted=fitted, measured=measured, t=lay.series.t, stopped=trainer.stopped)
