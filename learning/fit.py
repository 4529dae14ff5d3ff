"""``fit(bundle, data, config) -> FitResult``: the one entry point of the learning backend.

R-PINN (seed paper Sec. III-B): a network approximates the measured signals,
its time derivatives come from a derivative engine (Taylor mode by default),
the selected ARRs of the bundle are evaluated on them, and the loss
``w_y * MSE_y + w_r * MSE_r`` is minimised over the network weights and the
unknown parameters. Our default recipe (``docs/learning.md``):

1. one network per segment between input jumps, time-only input, standardised
   signals (the measured inputs are smoothed by the same networks);
2. data-only warm-up (Adam, then L-BFGS): a smooth surrogate of the data;
3. ARR scales from the warm-up fit; parameters by linear least squares for
   the warm-up surrogate (variable projection, when the ARRs are affine in them);
4. joint training, Adam then full-batch L-BFGS, with the parameters re-solved
   at every step (or optimised as guess-scaled variables when not affine).
"""
from __future__ import annotations

import math
import time

import numpy as np
import torch

from rpinn.elimination.arr import ArrBundle
from rpinn.elimination.arr import TrainingError

from .config import FitConfig
from .context import generator
from .joins import Joins
from .jump_conditions import JumpConditions
from .layout import Layout
from .loss import ArrLoss
from .network import SignalSurrogate
from .optim import Trainer
from .parameters import FittedParameters
from .refinement import annotate
from .result import FitResult
from .select import select_arrs
from .series import from_data, noise_level


def fit(bundle: ArrBundle, data, config: FitConfig | None = None, *, progress=None) -> FitResult:
    """Learn the unknown parameters of ``bundle`` from ``data``.

    Parameters
    ----------
    bundle : ArrBundle
        ARRs (and, for the state PINN, the ``model`` section).
    data : DataSet-like
        ``t``, ``inputs``, ``outputs`` (name -> array), optional ``jump_times``.
    config : FitConfig, optional
        Defaults to :class:`FitConfig()`; :func:`rpinn.learning.config.paper` gives the paper's recipe.
    progress : callable, optional
        ``progress(stage, epoch, loss, parts, estimates)`` after every epoch.

    Returns
    -------
    FitResult

    Raises
    ------
    TrainingError, DataError, FormatError
    """
    config = config or FitConfig()
    return annotate(config.method.fit(bundle, data, config, progress=progress), bundle)


def fit_rpinn(bundle, data, config, device, dtype, progress):
    """The R-PINN recipe of the module docstring (called by :class:`~rpinn.learning.methods.RPinn`)."""
    t_start = time.perf_counter()
    torch.manual_seed(config.seed)
    gen = generator(config.seed)
    arrs, warnings = select_arrs(bundle, config.arrs)
    roles = {s["name"]: s["role"] for s in bundle.signals}
    loss_r = ArrLoss(arrs, bundle.constants, bundle.parameters, residual=config.residual)
    used = list(loss_r.orders)
    if config.time_only:
        fitted, covs = used, []
    else:   # the paper's z = [u; t]: inputs are network inputs, piecewise constant between jumps
        fitted = [n for n in used if roles.get(n) == "output"]
        covs = [n for n in bundle.signal_names("input")]
    if not fitted:
        raise TrainingError("the selected ARRs use no measured output", where="ARR selection",
                            fix="choose ARRs that involve outputs (--arrs)")
    series = from_data(data, list(dict.fromkeys(fitted + covs)), roles=roles, segment=config.segments,
                       max_features=config.max_features)
    warnings += series.warnings
    lay = Layout(series, dtype=dtype, device=device, jump_margin=config.jump_margin)
    raw = lay.stacked(fitted)
    mean = (raw * lay.w_data.unsqueeze(-1)).sum((0, 1))
    std = torch.sqrt(((raw - mean) ** 2 * lay.w_data.unsqueeze(-1)).sum((0, 1))).clamp_min(1e-12)
    y_norm = (raw - mean) / std
    cov_all = None
    if covs:
        craw = lay.stacked(covs)
        cmean = (craw * lay.w_data.unsqueeze(-1)).sum((0, 1))
        cstd = torch.sqrt(((craw - cmean) ** 2 * lay.w_data.unsqueeze(-1)).sum((0, 1))).clamp_min(1e-12)
        cov_all = (craw - cmean) / cstd
    net = SignalSurrogate(fitted, mean, std, lay.centres, lay.halves, config.hidden, n_cov=len(covs),
                          dtype=dtype, generator=gen).to(device)
    net.init_output_bias((lay.segment_means(fitted) - mean) / std)
    engine = config.engine
    K = loss_r.max_order

    names = [p["name"] for p in bundle.parameters]
    use_varpro = config.varpro and loss_r.affine
    pars = FittedParameters(names, loss_r.guess, loss_r.bounds, projected=use_varpro, dtype=dtype, device=device)

    def jets_at(b):
        """Jets at the points of the :class:`~rpinn.learning.layout.Batch` ``b``, and the network's ``d``."""
        cov = b.take(cov_all) if covs else None
        d = net.jets(b.t, cov, K, engine, rows=b.rows)                  # (K+1, R, L, n_fit)
        jets = {n: d[..., j] for j, n in enumerate(fitted)}
        for j, n in enumerate(covs):
            u = b.take(lay.values[n])
            jets[n] = torch.cat([u.unsqueeze(0), torch.zeros((K,) + u.shape, dtype=dtype, device=device)])
        return jets, d

    def data_loss(pred0, b):
        err = (pred0 - net.mean) / net.std - b.take(y_norm)
        return (b.wd.unsqueeze(-1) * err * err).sum() / len(fitted)

    def batch_data_only(g):
        idx, wd, _ = lay.sample(config.batch_size, g)
        t = lay.take(lay.t, idx)
        cov = lay.take(cov_all, idx) if covs else None
        err = net(t, cov) - lay.take(y_norm, idx)
        ly = (wd.unsqueeze(-1) * err * err).sum() / len(fitted)
        return ly, {"loss_y": float(ly.detach())}

    def full_data_only():
        err = net(full.t, full.take(cov_all) if covs else None, rows=full.rows) - full.take(y_norm)
        ly = (full.wd.unsqueeze(-1) * err * err).sum() / len(fitted)
        return ly, {"loss_y": float(ly.detach())}

    joins = Joins(lay, fitted, _join_counts(bundle, roles, config, K) if not covs else {},
                  smooth=lay.series.smooth_boundary(), smooth_counts={} if covs else {n: K + 1 for n in fitted})

    jc = _jump_conditions(bundle, config, lay, fitted, covs, loss_r, roles)
    # the full batch, packed; the jump conditions' points ride in its spare slots (one network pass for both)
    full = lay.packed(jc.t if jc is not None else None)

    def jumps_at(b, d):
        """The jump conditions' forms and weights (None without them): from the batch's extra points when it
        has them (the full batch), else from a pass of their own."""
        if jc is None:
            return None
        return (jc.forms_at(b.at_extra(d)) if b.extra is not None else jc.forms(net, engine)), jc.weights(lay.t)

    def joint(b):
        jets, d = jets_at(b)
        ly = data_loss(d[0], b)
        forms = loss_r.forms(jets)                                      # shared by the solve and the loss
        jumps = jumps_at(b, d)
        if use_varpro:
            pars.values = loss_r.solve(jets, b.wc, forms, jumps)
        lr_ = loss_r.loss(jets, pars.current(), b.wc, forms, jumps)
        loss = config.w_y * ly + config.w_r * lr_
        parts = {"loss_y": float(ly.detach()), "loss_r": float(lr_.detach())}
        lc = joins.loss(net, engine)
        if lc is not None:
            loss = loss + config.w_c * lc
            parts["loss_c"] = float(lc.detach())
        return loss, parts

    history: dict = {}
    finished = {"reduced solve": False}          # the end-of-stage reduced solve ran (not affine)
    deadline = t_start + config.max_seconds
    trainer = Trainer(list(net.parameters()) + [pars.variable], pars.report, history, progress=progress, deadline=deadline,
                      project=pars.project)
    batches = config.batches_per_epoch or max(1, math.ceil(series.n / config.batch_size))
    try:
        # 1. data-only warm-up
        trainer.adam("warm-up", batch_data_only, config.warmup_epochs, batches, config.lr, gen, config.tol,
                     config.patience, params=list(net.parameters()))
        trainer.lbfgs("warm-up L-BFGS", full_data_only, config.warmup_lbfgs, config.tol, config.patience,
                      params=list(net.parameters()))
        # 2. ARR scales and initial parameters from the warm-up surrogate
        jets, d = jets_at(full)                  # the warm-up surrogate: it does not change in this step
        jumps, colloc = jumps_at(full, d), full.colloc
        jets_c = {n: v[:, colloc] for n, v in jets.items()}
        guess_t = {n: torch.as_tensor(loss_r.guess[n], dtype=dtype, device=device) for n in names}

        def initial_parameters():
            if config.arr_scale != "none":
                loss_r.set_scales(jets_c, guess_t)
            if use_varpro:
                pars.values = loss_r.solve(jets, full.wc, jumps=jumps)
            elif config.varpro:     # not affine (or normalised): the reduced solve gives a data-driven start
                found = loss_r.reduce(jets, full.wc, loss_r.guess, jumps=jumps)
                if found is not None:
                    pars.assign(found)
                return found
            return None
        reduced = initial_parameters()
        # a relation whose residual at that start is as large as its parameter-free part has collapsed onto
        # it (the parameters explain nothing of it): divided by its largest term's coefficient, start again
        if config.varpro and loss_r.rechoose_collapsed(jets_c, pars.report()):
            if use_varpro and not loss_r.affine:
                use_varpro = False               # divided by a parameter coefficient: the gradient path
                pars.projected = False
                trainer.train_also(pars.variable)
            pars.assign(loss_r.guess)
            reduced = initial_parameters()
        if config.arr_scale == "balanced" and (use_varpro or reduced is not None):   # else "data"
            target = float(data_loss(d[0], full).detach()) * config.balance
            loss_r.set_residual_scales({n: v[:, colloc] for n, v in jets.items()}, pars.current(), target)
        if joins.active:
            joins.set_scales(jets, full.wd)
        # 3. joint training
        # (and a stop when the estimates have converged: the rest would polish the networks only)
        guesses = {n: float(loss_r.guess[n]) for n in names}
        trainer.adam("joint", lambda g: joint(lay.batch(*lay.sample(config.batch_size, g))), config.epochs,
                     batches, config.lr, gen, config.tol, config.patience, param_tol=config.param_tol, scales=guesses)
        # (with lbfgs_extend, extended while the estimates still move by more than extend_tol: no estimates yet)
        trainer.lbfgs("joint L-BFGS", lambda: joint(full), config.lbfgs_iters, config.tol, config.patience,
                      param_tol=config.param_tol, scales=guesses, extend=config.lbfgs_extend,
                      extend_tol=config.extend_tol)
        if use_varpro:
            jets, d = jets_at(full)
            pars.values = loss_r.solve(jets, full.wc, jumps=jumps_at(full, d))
        elif config.varpro and reduced is not None:
            # not affine: the gradient steps leave the parameters short of the minimum of their own loss on
            # the final networks (two_mass_spring seed 0: k 523 % off where that minimum is 83 %); the
            # reduced solve there, from the current estimates, finishes what they started
            jets, d = jets_at(full)
            found = loss_r.reduce(jets, full.wc, pars.report(), jumps=jumps_at(full, d))
            if found is not None:
                pars.assign(found)
                finished["reduced solve"] = True
    except TrainingError as exc:
        exc.result = _result(bundle, config, pars.report(), t_start, trainer, history, warnings, lay, net, fitted,
                             covs, cov_all, arrs, loss_r, jc, finished)
        raise
    return _result(bundle, config, pars.report(), t_start, trainer, history, warnings, lay, net, fitted, covs, cov_all,
                   arrs, loss_r, jc, finished)


def _jump_conditions(bundle, config, lay, fitted, covs, loss_r, roles):
    """The jump conditions of the selected ARRs (:mod:`.jump_conditions`), or None when off or not
    possible: no input jump, the paper's network inputs, no monomial basis, the paper's summed
    residual, or no structural continuity counts in the bundle (without them an impulse cannot be told)."""
    if not config.jump_conditions or covs or loss_r.poly is None or config.residual == "square_of_sum":
        return None
    counts = (bundle.model or {}).get("continuity")
    if not counts or not lay.series.jumps:
        return None
    counts = {**{n: 0 for n in fitted if roles.get(n) == "input"}, **counts}
    jc = JumpConditions(lay, fitted, loss_r.poly, counts)
    return jc if jc.active else None


def _join_counts(bundle, roles, config, order):
    """Derivatives to match across segment boundaries, per fitted signal (``config.continuity``)."""
    if config.continuity == "none" or not bundle.model:
        return {}
    counts = bundle.model.get("continuity") or {}     # written by the elimination side (structural count)
    cap = 1 if config.continuity == "values" else order + 1     # never beyond the orders the ARRs use
    return {n: min(c, cap) for n, c in counts.items()}


#: a noise level below this fraction of a signal's standard deviation (120 dB) is the smooth signal's own
#: differences, not noise: the record counts as noise-free (no misfit ratio)
NOISE_FREE = 1e-6


def _misfits(series, names, fitted_np) -> dict:
    """Per fitted signal: the surrogate's RMS misfit to the samples over the noise level estimated from
    the samples themselves (:func:`~rpinn.learning.series.noise_level`, within segments); about 1 when the
    networks fit the record to its noise, well above 1 when they underfit it (then the derivatives the ARRs
    see are off by more than the noise explains, and the R-PINN estimates with them: ``docs/learning.md``,
    "Where it fails"). None where the samples show no noise (below :data:`NOISE_FREE`: a noise-free record)."""
    out = {}
    pieces = series.segments()
    for j, n in enumerate(names):
        x = np.asarray(series.signals[n], float)
        sigma = noise_level(x, pieces)
        rms = float(np.sqrt(np.mean((fitted_np[:, j] - x) ** 2)))
        spread = float(np.std(x)) if x.size else 0.0
        out[n] = rms / sigma if sigma > NOISE_FREE * spread and sigma > 0.0 else None
    return out


def _result(bundle, config, estimates, t_start, trainer, history, warnings, lay, net, fitted, covs, cov_all,
            arrs, loss_r, jc, finished=None):
    with torch.no_grad():
        pred = net(lay.t, cov_all) * net.std + net.mean
    fitted_np = lay.to_numpy(pred)
    outcome = {"arrs": [a.name for a in arrs], "arr_scales": dict(zip([a.name for a in arrs], loss_r.scales)),
               "normalisers": {a.name: n.text for a, n in zip(arrs, loss_r.normalisers) if n is not None},
               "normalisers_rechosen": list(loss_r.rechosen),
               "variable_projection": bool(config.varpro and loss_r.affine), "segments_used": lay.S,
               "windows": list(lay.series.windows),
               "arr_evaluation": "monomial basis" if loss_r.poly is not None else "closures",
               "jump_conditions": len(jc.bounds) if jc is not None else 0,
               "jump_times": list(lay.series.jumps), "system": bundle.system, "stopped": trainer.stopped,
               "parameters_converged": trainer.converged, "joint_extended": trainer.extended,
               "final_reduced_solve": bool((finished or {}).get("reduced solve")),
               "surrogate_misfit": _misfits(lay.series, fitted, fitted_np)}
    return FitResult(method="rpinn", estimates=estimates,
                     true={p["name"]: p.get("true") for p in bundle.parameters},
                     seconds=time.perf_counter() - t_start, epochs=trainer.epoch, history=history,
                     config=config.to_dict(), outcome=outcome,
                     warnings=warnings, fitted={n: fitted_np[:, j] for j, n in enumerate(fitted)},
                     measured={n: lay.series.signals[n] for n in fitted}, t=lay.series.t, stopped=trainer.stopped)
