"""Implicit time stepping of the 2D hydrodynamics: BDF2 (first step backward Euler) with Newton's method.

Each step solves residual(ψ) = 0 (:meth:`~.equations.Hydro2D.residual` with the transient term) by Newton's
method with the coloured finite-difference Jacobian of the steady residual plus the analytic transient part
(:meth:`~.equations.Hydro2D.mass_matrix`).  The Jacobian is kept across steps while Newton contracts well
(the same policy as the 1D hydro's :func:`shearstudy.theory.hydro.solve.newton_step`) and rebuilt otherwise.
A step whose Newton iteration fails, or leaves 0 < ν < ν_c, θ > 0, is retried with half the step.

The step is chosen by the caller's schedule (``dt``, optionally growing by ``grow`` per step up to
``dt_max``); the local error is not estimated (the 1D hydro's estimator is for its accuracy tests; the 2D runs
are checked against the linear theory instead, :mod:`.stability`).  Units: time 2σ/U.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shearstudy.errors import RunAborted
from shearstudy.theory.hydro2d.equations import Hydro2D, check_state


@dataclass
class Run2D:
    """What :func:`integrate` computed: the times and states it kept, and solver statistics."""

    times: list = field(default_factory=list)
    states: list = field(default_factory=list)
    stats: dict = field(default_factory=lambda: {"steps": 0, "newton": 0, "jacobians": 0, "retries": 0})


class _Newton:
    def __init__(self, sys: Hydro2D):
        self.sys = sys
        self.Js = None

    def solve(self, val, dt, old, a0, hist, tol, max_iter=12, stats=None):
        from scipy.sparse.linalg import splu

        sys = self.sys
        M = sys.mass_matrix(val)
        lu = None
        fresh = self.Js is None
        prev = np.inf
        for k in range(1, max_iter + 1):
            r = sys.residual(val, dt, old, a0, hist)
            if not np.all(np.isfinite(r)):
                return None, k
            if lu is None:
                if self.Js is None:
                    self.Js = sys.jacobian(val)
                    fresh = True
                    if stats is not None:
                        stats["jacobians"] += 1
                lu = splu((self.Js + (a0 / dt) * M).tocsc())
            dx = lu.solve(-r.ravel()).reshape(val.shape)
            lam = 1.0
            for _ in range(9):
                new = val + lam * dx
                if check_state(sys, new) is None:
                    break
                lam *= 0.5
            else:
                return None, k
            th = np.maximum(np.abs(new[3]), 1e-300)
            change = float(max(np.max(np.abs(new[:3] - val[:3])), np.max(np.abs(new[3] - val[3]) / th)))
            val = new
            if change < tol and lam == 1.0:
                return val, k
            if not fresh and (change > 0.2 * prev or k >= 3):
                self.Js, lu = None, None  # a stale Jacobian contracts too slowly: rebuild at the iterate
            prev = change
        self.Js = None
        return None, max_iter


def integrate(sys: Hydro2D, t_end: float, dt: float, t0: float = 0.0, order: int = 2, grow: float = 1.0,
              dt_max: float | None = None, keep_every: float | None = None, tol: float = 1e-9,
              callback=None) -> Run2D:
    """Integrate the system's state from ``t0`` to ``t_end`` (2σ/U) with steps ``dt`` (× ``grow`` each step,
    at most ``dt_max``); keeps the state every ``keep_every`` time units (and the first and last).
    ``tol``: Newton stops when the largest update (|Δν|, |Δu|, |Δθ|/θ) is below it.  ``callback(t, sys)`` after
    every step.  Raises :class:`RunAborted` (with ``.run``) when the step falls below 1e-9·dt."""
    run = Run2D()
    nw = _Newton(sys)
    t = float(t0)
    run.times.append(t)
    run.states.append(sys.val.copy())
    next_keep = t + keep_every if keep_every else None
    prev = None  # (state before the last step, its dt)
    dt0 = float(dt)
    while t < t_end * (1 - 1e-12):
        step = min(dt, t_end - t)
        old = sys.val.copy()
        if order == 2 and prev is not None:
            w = step / prev[1]
            a0 = (1 + 2 * w) / (1 + w)
            hist = (w * w / (1 + w)) / step * sys.transient_change(old, prev[0])
            guess = old + w * (old - prev[0])
            if check_state(sys, guess) is not None:
                guess = old
        else:
            a0, hist, guess = 1.0, None, old
        new, k = nw.solve(guess, step, old, a0, hist, tol, stats=run.stats)
        run.stats["newton"] += k
        if new is None:
            run.stats["retries"] += 1
            dt = 0.5 * step
            prev = None
            if dt < 1e-9 * dt0:
                err = RunAborted(f"2D hydro: Newton failed at t = {t:.6g} with dt = {step:.3g}")
                err.run = run
                raise err
            continue
        sys.val = new
        prev = (old, step)
        t += step
        run.stats["steps"] += 1
        dt = step * grow if dt_max is None else min(step * grow, dt_max)
        if callback is not None:
            callback(t, sys)
        if next_keep is not None and t >= next_keep - 1e-9:
            run.times.append(t)
            run.states.append(sys.val.copy())
            next_keep += keep_every
    if run.times[-1] != t:
        run.times.append(t)
        run.states.append(sys.val.copy())
    return run
