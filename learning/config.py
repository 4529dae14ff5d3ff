"""Fit configuration: our defaults, and the seed paper's recipe as printed (``paper()``)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from rpinn.elimination.arr import TrainingError

from .network import DEFAULT_HIDDEN, PAPER_HIDDEN


@dataclass(frozen=True)
class FitConfig:
    """Options of :func:`rpinn.learning.fit.fit` (see ``docs/learning.md``).

    Attributes
    ----------
    Frozen and validated at construction (a bad value raises :class:`TrainingError` at once); the
    swappable parts are objects: ``method`` a :class:`~rpinn.learning.methods.LearningMethod`
    (``RPinn()``, ``StatePinn()``), ``engine`` a :class:`~rpinn.learning.derivatives.DerivativeEngine`
    (``TaylorEngine()``, ``AutogradEngine()``); their registry names are accepted and turned into
    instances. What a fit *found* (segments, scales, ...) is in the result's ``outcome``, not here.

    method : the learning method (default R-PINN)
    arrs : list of ARR names, or None for the default selection (:mod:`~rpinn.learning.select`)
    hidden : hidden layer widths of each network
    segments : one network per segment between input jumps (default) or one network overall
    jump_conditions : add every ARR integrated across every input jump to its least squares (what
        the jumps tell, e.g. ``b`` in ``b u'``; :mod:`~rpinn.learning.jump_conditions`)
    max_features : with ``segments``, cut a stretch between jumps into windows so that no network
        represents more than this many extrema of a signal (:func:`~rpinn.learning.series.windows`;
        None: no windows); the windows' networks are joined in value and derivatives
    time_only : network input is time only (default); False gives the paper's ``z = [u; t]``
    engine : the derivative engine (default Taylor mode)
    dtype : ``"float64"`` (default) or ``"float32"``
    warmup_epochs, warmup_lbfgs : data-only fit of the surrogate before the physics enters
    epochs : Adam epochs with the full loss (default 0: the joint stage is L-BFGS only)
    batch_size, batches_per_epoch : mini-batches (None: one pass over the data per epoch)
    lr : Adam learning rate
    lbfgs_iters : full-batch L-BFGS iterations after Adam (0 = none)
    lbfgs_extend, extend_tol : R-PINN joint stage: when its ``lbfgs_iters`` are spent while some
        estimate still moves by more than ``extend_tol`` of its size over the last ``patience`` epochs,
        up to ``lbfgs_extend`` more iterations until it moves less (default 0: never, for the fit's
        time: two_mass_spring seed 0 with 2500, R-PINN stage k 23 -> 9.5 % off, 44 -> 122 CPU s)
    w_y, w_r : loss weights (eq. 13)
    residual : ``"sum_of_squares"`` (default) or ``"square_of_sum"`` (the paper's ``||ARR1 + ARR2||^2``)
    arr_scale : ``"balanced"`` (default: each ARR scaled so that all ARRs together start the joint
        stage at the warm-up data loss, i.e. ``MSE_r = MSE_y``), ``"data"`` (each ARR divided by the
        RMS size of its terms on the warm-up fit) or ``"none"`` (the paper's raw relations)
    varpro : solve the parameters by linear least squares for the current network (when every
        selected ARR is affine in them) instead of by gradient steps
    continuity : join neighbouring segments' networks where the signals are continuous:
        ``"structural"`` (values and every derivative up to the ARRs' order that the model's structure
        keeps continuous across an input jump, :mod:`~rpinn.elimination.structural.continuity`), ``"values"``
        (values only) or ``"none"`` (default: independent segments). The state PINN joins its
        states' values for either of the first two (``docs/learning.md`` has the measurements)
    w_c : weight of the continuity term
    jump_margin : seconds after each input jump without residual collocation
    tol, patience : early stop when the relative change of the epoch loss stays below ``tol``
        for ``patience`` epochs
    param_tol : R-PINN joint stages: stop when every parameter estimate has stayed within
        ``param_tol`` of its size (the larger of the estimate and its guess) over the last
        ``patience`` epochs (0: never; the paper's recipe has 0)
    max_seconds : training time budget (stops training, not an error)
    seed, device, threads : determinism and hardware (``threads``: torch intra-op threads)
    balance : multiplies the target of the balanced ARR scaling (``MSE_r = balance * MSE_y`` at the start
        of the joint stage; the state PINN's residual balance too)
    smooth_inputs : state PINN: fit the measured inputs by networks (default) or use the raw samples
    balance_to_data : state PINN: scale the equations so that ``MSE_r`` starts at ``MSE_y`` (a measured
        alternative, docs/learning.md)
    """

    method: object = "rpinn"
    arrs: list | None = None
    hidden: tuple = DEFAULT_HIDDEN
    segments: bool = True
    max_features: int | None = 2
    jump_conditions: bool = True
    time_only: bool = True
    engine: object = "taylor"
    dtype: str = "float64"
    warmup_epochs: int = 60
    warmup_lbfgs: int = 300
    epochs: int = 0
    batch_size: int = 1024
    batches_per_epoch: int | None = None
    lr: float = 3e-3
    lbfgs_iters: int = 1500
    lbfgs_extend: int = 0
    extend_tol: float = 1e-2
    w_y: float = 0.5
    w_r: float = 0.5
    residual: str = "sum_of_squares"
    arr_scale: str = "balanced"
    varpro: bool = True
    continuity: str = "none"
    w_c: float = 0.01
    jump_margin: float = 0.0
    tol: float = 1e-9
    patience: int = 10
    param_tol: float = 1e-4
    max_seconds: float = 600.0
    seed: int = 0
    device: str = "cpu"
    threads: int | None = 1
    paper: bool = False
    balance: float = 1.0
    smooth_inputs: bool = True
    balance_to_data: bool = False

    def __post_init__(self):
        from .derivatives import DerivativeEngine, get_engine
        from .methods import method_named
        if not isinstance(self.engine, DerivativeEngine):
            if not isinstance(self.engine, str):
                raise TrainingError(f"unknown derivative engine {self.engine!r}", where="option engine",
                                    fix="use taylor or autograd")
            object.__setattr__(self, "engine", get_engine(self.engine))
        object.__setattr__(self, "method", method_named(self.method))
        if self.arrs is not None:
            object.__setattr__(self, "arrs", list(self.arrs))
        object.__setattr__(self, "hidden", tuple(self.hidden) if not isinstance(self.hidden, int) else (self.hidden,))
        self.validate()

    def validate(self) -> "FitConfig":
        def bad(opt, what, fix):
            raise TrainingError(what, where=f"option {opt}", fix=fix)
        for name, typ in (("warmup_epochs", int), ("warmup_lbfgs", int), ("epochs", int), ("lbfgs_iters", int),
                          ("lbfgs_extend", int),
                          ("batch_size", int), ("patience", int), ("seed", int)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, typ):
                bad(name, f"{name} = {v!r} is not an integer", f"give a whole number for {name}")
        for name in ("lr", "w_y", "w_r", "w_c", "jump_margin", "tol", "param_tol", "extend_tol", "max_seconds", "balance"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                bad(name, f"{name} = {v!r} is not a finite number", f"give a finite number for {name}")
        if self.balance <= 0:
            bad("balance", f"balance = {self.balance} is not positive", "use a positive factor, e.g. 1")
        if self.dtype not in ("float32", "float64"):
            bad("dtype", f"unknown dtype {self.dtype!r}", "use float32 or float64")
        if self.residual not in ("sum_of_squares", "square_of_sum"):
            bad("residual", f"unknown residual form {self.residual!r}", "use sum_of_squares or square_of_sum")
        if self.continuity not in ("structural", "values", "none"):
            bad("continuity", f"unknown continuity {self.continuity!r}", "use structural, values or none")
        if self.max_features is not None and (not isinstance(self.max_features, int) or self.max_features < 1):
            bad("max_features", f"max_features = {self.max_features!r}", "use a positive integer or None")
        if self.w_c < 0:
            bad("w_c", f"w_c = {self.w_c} is negative", "use 0 or more")
        if self.param_tol < 0:
            bad("param_tol", f"param_tol = {self.param_tol} is negative", "use 0 (off) or a small positive number, e.g. 1e-4")
        if self.arr_scale not in ("balanced", "data", "none"):
            bad("arr_scale", f"unknown ARR scaling {self.arr_scale!r}", "use balanced, data or none")
        if self.extend_tol < 0:
            bad("extend_tol", f"extend_tol = {self.extend_tol} is negative", "use 0 (off) or a small positive number, e.g. 1e-2")
        for name in ("warmup_epochs", "warmup_lbfgs", "epochs", "lbfgs_iters", "lbfgs_extend"):
            if getattr(self, name) < 0:
                bad(name, f"{name} = {getattr(self, name)} is negative", "use 0 or more")
        if self.batch_size < 1 or (self.batches_per_epoch is not None and self.batches_per_epoch < 1):
            bad("batch_size", "batch size and batches per epoch must be positive", "use 1 or more")
        if not self.hidden or any(int(h) < 1 for h in self.hidden):
            bad("hidden", f"bad hidden layer widths {self.hidden!r}", "give positive widths, e.g. 32,32,32")
        if self.lr <= 0 or self.w_y < 0 or self.w_r < 0 or self.w_y + self.w_r == 0:
            bad("lr/w_y/w_r", "learning rate must be positive and weights non-negative (not both zero)",
                "e.g. --lr 3e-3, w_y = w_r = 0.5")
        if self.jump_margin < 0 or self.max_seconds <= 0:
            bad("jump_margin/max_seconds", "negative margin or non-positive time budget", "check the values")
        if self.device not in ("cpu", "cuda") and not str(self.device).startswith("cuda:"):
            bad("device", f"unknown device {self.device!r}", "use cpu or cuda")
        if self.threads is not None and self.threads < 1:
            bad("threads", f"threads = {self.threads}", "use 1 or more")
        return self

    def to_dict(self) -> dict:
        """JSON-ready fields (the method and the engine by their registry names)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["method"], d["engine"] = self.method.name, self.engine.name
        d["hidden"] = list(self.hidden)
        d["arrs"] = list(self.arrs) if self.arrs is not None else None
        return d

    @classmethod
    def from_file(cls, path: str, base: "FitConfig | None" = None) -> "FitConfig":
        """The fields of a JSON object file over ``base`` (default ``FitConfig()``; e.g. ``paper()``).

        Raises
        ------
        TrainingError
            Unreadable file, invalid JSON, or keys that are not fields (naming them and the fields).
        """
        import json
        from dataclasses import fields

        try:
            with open(path) as fh:
                raw = json.load(fh)
        except OSError as exc:
            raise TrainingError(f"cannot read the configuration: {exc.strerror}", file=str(path),
                                fix="check the path") from None
        except json.JSONDecodeError as exc:
            raise TrainingError(f"invalid JSON: {exc.msg} at line {exc.lineno}", file=str(path),
                                fix="write a JSON object of FitConfig fields") from None
        known = {f.name for f in fields(cls)}
        if not isinstance(raw, dict) or set(raw) - known:
            bad = sorted(set(raw) - known) if isinstance(raw, dict) else raw
            raise TrainingError(f"unknown configuration keys {bad}", file=str(path),
                                fix=f"use fields of FitConfig: {', '.join(sorted(known))}")
        if "hidden" in raw:
            raw["hidden"] = tuple(raw["hidden"])
        try:
            return replace(base if base is not None else cls(), **raw)
        except TrainingError as exc:              # a bad value: name the file it came from
            raise exc.with_file(str(path)) from None


def paper(**overrides) -> FitConfig:
    """The seed paper's recipe as printed (Sec. IV).

    One network ``z = [u; t] -> y`` with 8 tanh hidden layers
    ``[188, 144, 64, 32, 16, 8, 4, 2]``, ``w_y = w_r = 0.5`` from the start,
    ``L_r = mean ||ARR1 + ARR2||^2`` (no per-ARR scaling), gradient steps on the
    parameters, 1000 epochs of 500 mini-batches of 200, stop when the loss
    changes by less than 1e-6. Not printed, so ours: Adam with lr 1e-3, signals
    and time standardised, float32.
    """
    base = dict(hidden=PAPER_HIDDEN, segments=False, time_only=False, warmup_epochs=0, warmup_lbfgs=0,
                epochs=1000, batch_size=200, batches_per_epoch=500, lr=1e-3, lbfgs_iters=0, lbfgs_extend=0, w_y=0.5, w_r=0.5,
                residual="square_of_sum", arr_scale="none", varpro=False, tol=1e-6, patience=1, param_tol=0.0,
                dtype="float32", paper=True)
    base.update(overrides)
    return replace(FitConfig(), **base)
