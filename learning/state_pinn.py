"""The classic state PINN baseline, in the same backend (``method="state-pinn"``).

A network approximates *every* unknown of the model (states and algebraic variables,
measured or not) on each segment between input jumps (:mod:`.state_net`). The loss is
``w_y * MSE_y + w_r * MSE_r``: ``MSE_y`` the output equations (``y - g(x) = 0`` with the
measured ``y``, divided by the output's standard deviation), ``MSE_r`` the dynamic and
algebraic equations of the bundle's ``model`` section (AST with ``var`` nodes). Measured
inputs enter at order 0, smoothed by a network output of their own that is fitted to them like
an output (``smooth_inputs=False``: the raw samples; their noise is then absorbed by
the states' derivatives, e.g. ``L i' = U - ...`` — b1 0.99 % instead of 0.57 % on friction seed 4).
The recipe:

1. **Consistent initialisation** (:mod:`.state_plan`): level by level, unknowns that an
   equation gives pointwise (affine, at order 0, everything else already known) are solved
   from the data and the networks fitted so far, and their networks are fitted to those
   values (Adam then L-BFGS, as the R-PINN's data warm-up). Level 0 is the data warm-up
   proper. Unknowns no level reaches get a learnable log-scale and a physics fit with the
   other networks frozen.
2. **Fixed equation scales** from that consistent estimate: each equation divided by the RMS
   size of its terms there (unit-free; ``arr_scale="balanced"`` and ``"data"`` both mean this
   for the state PINN, ``"none"`` keeps the raw equations), with the physics weighted like the
   data (``config.balance``, default 1, multiplies it). Scales are *not* recomputed
   from the current networks during training: a scale taken from the networks being trained
   can reward shrinking every unmeasured term together with the parameters that multiply them.
   Tying the physics weight to the warm-up data misfit (the R-PINN's ``balanced``;
   ``balance_to_data``) was measured worse: on exact data that misfit is the network's
   approximation error, so the physics got almost no weight (10 % off on the test drive model).
3. **Joint training**: L-BFGS on the full loss (optionally Adam first, ``epochs``), the
   parameters by variable projection at every step when the equations are affine in them
   (as for the R-PINN), else guess-scaled gradient variables within their bounds.
4. With ``config.continuity`` other than ``"none"``, the *states'* values are joined across
   segment boundaries (:class:`~rpinn.learning.joins.Joins`, weight ``w_c``): a state does not
   jump with an input. On the friction drive this cut the worst errors over seeds 0-4 from
   alpha 0.23 % / b1 0.89 % to 0.04 % / 0.30 % (``docs/learning.md``).
"""
from __future__ import annotations

import math
import time

import torch

from rpinn.elimination.arr import names_of, signal_orders
from rpinn.elimination.arr import TrainingError

from .compiler import compile_expr
from .context import generator, torch_context
from .joins import Joins
from .layout import Layout
from .loss import ArrLoss
from .optim import Trainer
from .parameters import FittedParameters
from .result import FitResult
from .series import from_data
from .state_net import UnknownNets
from .state_plan import plan_initialisation

MIN_VALID = 0.1       # a pointwise solve must be defined (coefficient not ~0) on this fraction of samples


class _Eq:
    """A model equation viewed as an ARR-like object for :class:`ArrLoss`."""

    def __init__(self, e):
        self.name, self.expr = e["name"], e["expr"]
        self.parameters = names_of(self.expr, "par")


def fit_state_pinn(bundle, data, config, *, progress=None) -> FitResult:
    """State-PINN fit of ``bundle``'s model section to ``data`` (see the module docstring)."""
    if not bundle.model:
        raise TrainingError("the bundle has no model section, which the state PINN needs", where="bundle",
                            fix="derive the bundle with rpinn >= this version (it writes the 'model' key)")
    with torch_context(config) as (device, dtype):
        return _StatePinn(bundle, data, config, device, dtype, progress).run()


def _wmean(v, w):
    return float((v * w).sum() / w.sum().clamp_min(1e-300))


class _StatePinn:
    def __init__(self, bundle, data, config, device, dtype, progress):
        self.t_start = time.perf_counter()
        torch.manual_seed(config.seed)
        self.gen = generator(config.seed)
        self.bundle, self.config, self.dtype, self.device = bundle, config, dtype, device
        model = bundle.model
        self.unknowns = list(model["states"]) + list(model["algebraic"])
        self.eqs = list(model["equations"])
        self.phys = [_Eq(e) for e in self.eqs if e["kind"] != "output"]
        self.outs = [_Eq(e) for e in self.eqs if e["kind"] == "output"]
        roles = {s["name"]: s["role"] for s in bundle.signals}
        for e in self.phys + self.outs:
            for s, k in signal_orders(e.expr, "sig").items():
                if k > 0:
                    raise TrainingError(f"equation {e.name} needs derivative {k} of measured signal {s}",
                                        where=f"model.{e.name}", fix="the state PINN uses measured signals at order 0")
        self.sig_names = sorted(set().union(*(signal_orders(e.expr, "sig") for e in self.phys + self.outs)))
        series = from_data(data, self.sig_names, roles=roles, segment=config.segments)
        self.lay = lay = Layout(series, dtype=dtype, device=device, jump_margin=config.jump_margin)
        # measured inputs are smoothed by a network output of their own (fitted to the data like an
        # output): the raw input's noise would otherwise be absorbed by the derivatives of the states
        self.smooth = [n for n in self.sig_names if roles.get(n) == "input"] if config.smooth_inputs \
            else []
        self.in_scale = {n: math.sqrt(_wmean((lay.values[n] - _wmean(lay.values[n], lay.w_data)) ** 2, lay.w_data))
                         or 1.0 for n in self.smooth}
        self.nets = UnknownNets(self.unknowns + self.smooth, lay.centres, lay.halves, config.hidden, dtype=dtype,
                                generator=self.gen).to(device)
        self.engine = config.engine
        self.fns = {e["name"]: compile_expr(e["expr"], bundle.constants, allow_unknowns=True,
                                            where=f"model.{e['name']}") for e in self.eqs}
        self.lphys = ArrLoss(self.phys, bundle.constants, bundle.parameters, residual="sum_of_squares",
                             allow_unknowns=True)
        self.K = max([k for e in self.eqs for k in signal_orders(e["expr"], "var").values()] + [0])
        self.out_scale = []
        for e in self.outs:
            s = next(iter(signal_orders(e.expr, "sig")), None)
            self.out_scale.append(math.sqrt(_wmean((lay.values[s] - _wmean(lay.values[s], lay.w_data)) ** 2,
                                                   lay.w_data)) or 1.0 if s else 1.0)
        self.names = [p["name"] for p in bundle.parameters]
        self.use_varpro = config.varpro and self.lphys.affine
        self.pars = FittedParameters(self.names, self.lphys.guess, self.lphys.bounds, projected=self.use_varpro,
                                     dtype=dtype, device=device)
        self.plan = plan_initialisation(self.eqs, self.unknowns)
        # states do not jump with an input: with config.continuity set, their values are joined across
        # segment boundaries (orders >= 1 may jump and are not matched; the algebraic variables may jump)
        self.joins = Joins(lay, self.nets.names, {n: 1 for n in model["states"]} if config.continuity != "none" else {})
        self.balance = 1.0
        self.targets: dict = {}
        self.history: dict = {}
        self.trainer = Trainer(list(self.nets.parameters()) + [self.pars.variable], self.pars.report, self.history,
                               progress=progress, deadline=self.t_start + config.max_seconds,
                               project=self.pars.project)
        self.batches = config.batches_per_epoch or max(1, math.ceil(series.n / config.batch_size))

    # -- evaluation --------------------------------------------------------------
    def jets_at(self, idx, frozen=(), raw_inputs=False):
        """Jets of the unknowns (networks) and of the signals (data; inputs smoothed unless ``raw_inputs``)."""
        lay = self.lay
        d = self.nets.jets(lay.take(lay.t, idx), None, self.K, self.engine)
        jets = {n: (d[..., j].detach() if n in frozen else d[..., j]) for j, n in enumerate(self.nets.names)
                if n not in self.smooth or (n in self.targets and not raw_inputs)}
        for s in self.sig_names:
            if s not in jets:
                jets[s] = lay.take(lay.values[s], idx).unsqueeze(0)
        return jets

    def data_loss(self, jets, idx, wd):
        """Output equations over the outputs' standard deviations, and the smoothed inputs' misfit."""
        total = 0.0
        for e, s in zip(self.outs, self.out_scale):
            r = self.fns[e.name](jets, {}) / s
            total = total + (wd * r * r).sum()
        for n in self.smooth:
            r = (jets[n][0] - self.lay.take(self.lay.values[n], idx)) / self.in_scale[n]
            total = total + (wd * r * r).sum()
        return total / max(len(self.outs) + len(self.smooth), 1)

    def joint(self, idx, wd, wc, frozen=()):
        jets = self.jets_at(idx, frozen)
        ly = self.data_loss(jets, idx, wd)
        forms = self.lphys.forms(jets)                                  # shared by the solve and the loss
        if self.use_varpro:
            self.pars.values = self.lphys.solve(jets, wc, forms)
        lr_ = self.lphys.loss(jets, self.pars.current(), wc, forms) * self.balance
        loss = self.config.w_y * ly + self.config.w_r * lr_
        parts = {"loss_y": float(ly.detach()), "loss_r": float(lr_.detach())}
        lc = self.joins.loss(self.nets, self.engine)
        if lc is not None:
            loss = loss + self.config.w_c * lc
            parts["loss_c"] = float(lc.detach())
        return loss, parts

    # -- 1. consistent initialisation -------------------------------------------
    def _targets(self, level):
        """Pointwise values ``(S, M)`` and validity weights of every unknown of ``level``."""
        lay = self.lay
        guess = {n: torch.as_tensor(self.lphys.guess[n], dtype=self.dtype, device=self.device) for n in self.names}
        with torch.no_grad():
            jets = self.jets_at(lay.full()[0], raw_inputs=True)     # the regression below smooths the noise
            out = {}
            for step in level:
                f = self.fns[step.equation]
                jets[step.unknown] = torch.zeros_like(lay.t).unsqueeze(0)
                c = f(jets, guess)
                jets[step.unknown] = torch.ones_like(lay.t).unsqueeze(0)
                a = torch.as_tensor(f(jets, guess), dtype=self.dtype) - c
                c = torch.as_tensor(c, dtype=self.dtype).expand_as(lay.t)
                a = a.expand_as(lay.t)
                rms = math.sqrt(_wmean(a * a, lay.w_data))
                ok = lay.valid & torch.isfinite(a) & torch.isfinite(c) & (a.abs() > 1e-9 * rms)
                if rms == 0 or float(ok.sum()) < MIN_VALID * float(lay.valid.sum()):
                    raise TrainingError(f"equation {step.equation} cannot be solved for {step.unknown}: its "
                                        f"coefficient vanishes on the data", where=f"model.{step.equation}",
                                        fix="check the model and the data (a signal that is identically zero?)")
                v = torch.where(ok, -c / torch.where(ok, a, torch.ones_like(a)), torch.zeros_like(a))
                jets[step.unknown] = v.unsqueeze(0)
                out[step.unknown] = (v, ok.to(self.dtype) * lay.w_data)
        return out

    def _fit_level(self, k, level):
        """Regression of every unknown determined so far on its pointwise values (level ``k`` added)."""
        lay, nets = self.lay, self.nets
        found = self._targets(level)
        if k == 0:
            found.update({n: (lay.values[n], lay.w_data) for n in self.smooth})
        for name, (v, w) in found.items():
            w = w / w.sum()
            m = _wmean(v, w)
            s = math.sqrt(_wmean((v - m) ** 2, w)) or max(abs(m), 1.0)
            seg = (v * w).sum(1) / (w.sum(1).clamp_min(1e-300))
            seg = torch.where(w.sum(1) > 0, seg, torch.full_like(seg, m))
            nets.set_standardisation(name, m, s, seg)
            self.targets[name] = ((v - m) / s, w)
        names = list(self.targets)
        cols_t = torch.as_tensor([nets.index(n) for n in names], device=self.device)
        target = torch.stack([self.targets[n][0] for n in names], -1)          # (S, M, n)
        weight = torch.stack([self.targets[n][1] for n in names], -1)
        cols = names

        def batch(g):
            idx, _, _ = lay.sample(self.config.batch_size, g)
            w = lay.take(weight, idx) * (lay.lengths[:, None, None].to(self.dtype) / idx.shape[1])
            err = nets.standardised(lay.take(lay.t, idx))[..., cols_t] - lay.take(target, idx)
            loss = (w * err * err).sum() / len(cols)
            return loss, {"loss_y": float(loss.detach())}

        def full():
            err = nets.standardised(lay.t)[..., cols_t] - target
            loss = (weight * err * err).sum() / len(cols)
            return loss, {"loss_y": float(loss.detach())}

        name = "warm-up" if k == 0 else f"init level {k}"
        params = list(nets.net.parameters())
        c = self.config
        self.trainer.adam(name, batch, c.warmup_epochs, self.batches, c.lr, self.gen, c.tol, c.patience, params=params)
        self.trainer.lbfgs(name + " L-BFGS", full, c.warmup_lbfgs, c.tol, c.patience, params=params)

    def _physics_init(self):
        """Unknowns that no pointwise solve reaches: a physics fit with the determined networks frozen."""
        nets, lay, c = self.nets, self.lay, self.config
        und = self.plan.undetermined
        known = [u for u in self.unknowns if u not in und]
        scales = [s for u, s in zip(self.unknowns, nets.std.tolist()) if u in known]
        with torch.no_grad():
            for u in und:
                s = sum(scales) / len(scales) if scales else 1.0
                nets.set_standardisation(u, 0.0, s, torch.zeros(lay.S, dtype=self.dtype, device=self.device))
                nets.learn_scale[nets.index(u)] = True
        full = lay.full()

        def loss():
            jets = self.jets_at(full[0], frozen=set(known) | set(self.smooth))
            self.lphys.set_scales({n: v[:, lay.colloc] for n, v in jets.items()}, self.pars.current())
            if self.use_varpro:
                self.pars.values = self.lphys.solve(jets, full[2])
            lr_ = self.lphys.loss(jets, self.pars.current(), full[2])
            return lr_, {"loss_r": float(lr_.detach())}

        self.trainer.lbfgs("physics init", loss, c.warmup_lbfgs, c.tol, c.patience)

    # -- 2. scales ---------------------------------------------------------------
    def _set_scales(self):
        lay, full = self.lay, self.lay.full()
        c = self.config
        with torch.no_grad():
            jets = self.jets_at(full[0])
            if self.use_varpro:
                self.pars.values = self.lphys.solve(jets, full[2])
            if c.arr_scale != "none":
                self.lphys.set_scales({n: v[:, lay.colloc] for n, v in jets.items()}, self.pars.current())
                if self.use_varpro:
                    self.pars.values = self.lphys.solve(jets, full[2])
            self.balance = float(c.balance)
            if self.joins.active:
                self.joins.set_scales(jets, full[1])
            if c.balance_to_data:     # measured alternative (docs/learning.md): MSE_r starts at MSE_y
                ly = float(self.data_loss(jets, full[0], full[1]))
                lr_ = float(self.lphys.loss(jets, self.pars.current(), full[2]))
                if ly > 0 and lr_ > 0 and math.isfinite(ly / lr_):
                    self.balance *= ly / lr_

    # -- run ---------------------------------------------------------------------
    def run(self) -> FitResult:
        c, lay = self.config, self.lay
        try:
            for k, level in enumerate(self.plan.levels):
                self._fit_level(k, level)
            if self.plan.undetermined:
                self._physics_init()
            self._set_scales()
            full = lay.full()
            self.trainer.adam("joint", lambda g: self.joint(*lay.sample(c.batch_size, g)), c.epochs, self.batches,
                              c.lr, self.gen, c.tol, c.patience)
            self.trainer.lbfgs("joint L-BFGS", lambda: self.joint(*full), c.lbfgs_iters, c.tol, c.patience)
            if self.use_varpro:
                with torch.no_grad():
                    self.pars.values = self.lphys.solve(self.jets_at(full[0]), full[2])
        except TrainingError as exc:
            exc.result = self._result()
            raise
        return self._result()

    def _result(self) -> FitResult:
        lay, c = self.lay, self.config
        fitted, measured = {}, {}
        with torch.no_grad():
            jets = self.jets_at(lay.full()[0])
            for e in self.outs:
                s = next(iter(signal_orders(e.expr, "sig")), None)
                if s is None:
                    continue
                fitted[s] = lay.to_numpy((jets[s][0] - self.fns[e.name](jets, {})).unsqueeze(-1))[:, 0]
                measured[s] = lay.series.signals[s]
        outcome = ({"segments_used": lay.S, "jump_times": list(lay.series.jumps), "system": self.bundle.system,
                    "stopped": self.trainer.stopped, "variable_projection": self.use_varpro,
                    "initialisation": self.plan.to_dict(),
                    "equation_scales": dict(zip([e.name for e in self.phys], self.lphys.scales)),
                    "residual_balance": self.balance})
        return FitResult(method="state-pinn", estimates=self.pars.report(),
                         true={p["name"]: p.get("true") for p in self.bundle.parameters},
                         seconds=time.perf_counter() - self.t_start, epochs=self.trainer.epoch, history=self.history,
                         config=c.to_dict(), outcome=outcome, fitted=fitted, measured=measured, t=lay.series.t, stopped=self.trainer.stopped)
