"""Implicit time stepping of the hydrodynamic system: Newton or sweeps, adaptive steps, guards, outputs.

Nonlinear solver (``Settings.nonlinear``): by default each implicit step is
solved by Newton's method on :meth:`HydroSystem.residual` — FiPy's own
finite-volume assembly of the same coefficients, done in numpy (the tests
check it against FiPy's matrix) — with a coloured finite-difference Jacobian;
2–3 iterations per step instead of 8–9 Picard sweeps that converged slowest at
the walls.  The steady state is found by :func:`steady_solve` (pseudo-transient
continuation, then Newton on the steady equations with the mass fixed).
``nonlinear="picard"`` keeps the FiPy sweep loop described next.

Each step is backward Euler (FiPy ``TransientTerm``) with nonlinear sweeps:
the lagged coefficients and the Johnson–Jackson Robin sources are recomputed
(:meth:`HydroSystem.update`) before every sweep, and the sweeps stop when the
largest update of any field (|Δν|, |Δu_x|, |Δu_y|, |Δθ|/θ) falls below
``sweep_tol``.  The step size is chosen from the local error of backward
Euler, estimated from the distance to a linear extrapolation of the two
previous states, LTE ≈ dt/(dt + dt_prev) · max|ψ − ψ_pred| (same field
norms); steps with LTE > ``lte_tol`` are retried smaller.

Guards: ν must stay in (0, ν_c) and θ > 0.  A step that breaks them (or whose
sweeps do not converge) is retried with a quarter (half) of the step; below
``dt_min`` the run stops with :class:`RunAborted` naming the time, place and
field, and the outputs computed so far are kept on the exception (``.run``).

Steady state: after the last requested time the step keeps growing (up to
``dt_steady_max``); backward Euler's fixed point is the discrete steady state,
and a state is called steady when max|Δψ|/dt < ``steady_tol`` (per unit time,
same field norms) after a step of at least ``dt_steady_min``.

The linear solver is set explicitly: scipy's ``LinearLUSolver`` with
tolerance ``solver_tol`` and criterion "RHS"; ``OMP_NUM_THREADS=1``.
"""

from __future__ import annotations

import time as _time
from dataclasses import asdict, dataclass, field

import numpy as np

from shearstudy.theory import kinetic
from shearstudy.checks import number
from shearstudy.errors import InputError, RunAborted
from shearstudy.profiles import Profiles
from shearstudy.theory.hydro.equations import FIELDS, HydroSystem


@dataclass
class Settings:
    """Numerical settings of a run (defaults: the measured ones of the closing note)."""

    # grid spacing, units σ: σ/2, because the paper's h = σ (h/Δ = 1/180) misses the 1e-3 target in ν
    # at t = 380 (1.4e-3, in the wall layer), while σ/2 gives 4.4e-4 in ~3 s CPU (analysis/hydro/results.md)
    h: float = 0.5
    dt0: float = 1e-3  # first step, units 2σ/U
    dt_max: float = 5.0  # largest step while output times remain
    dt_min: float = 1e-9  # below this the run is aborted
    lte_tol: float = 1e-4  # local error of one backward-Euler step (field norms above)
    sweep_tol: float = 1e-6  # largest field update of the last sweep
    polish_tol: float = 1e-11  # the same for the final step of a steady state
    max_sweeps: int = 20
    solver_tol: float = 1e-12  # LinearLUSolver tolerance (criterion "RHS")
    steady_tol: float = 1e-10  # max |Δψ|/dt for a steady state
    order: int = 2  # 1: backward Euler, 2: variable-step BDF2 (first step backward Euler)
    dt_steady_min: float = 1.0
    dt_steady_max: float = 1e5
    t_steady_max: float = 1e7
    nonlinear: str = "newton"  # "newton" (coloured finite-difference Jacobian) or "picard" (FiPy sweeps)

    def check(self):
        if self.order not in (1, 2):
            raise InputError(f"time order must be 1 or 2, got {self.order!r}")
        if self.nonlinear not in ("newton", "picard"):
            raise InputError(f"nonlinear solver must be 'newton' or 'picard', got {self.nonlinear!r}")
        for k, v in asdict(self).items():
            if isinstance(v, str):
                continue
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"numerical setting {k} must be positive, got {v!r}")
        return self


class StepFailed(Exception):
    def __init__(self, kind, message):
        super().__init__(message)
        self.kind = kind


def make_solver(tol):
    from fipy.solvers.scipy import LinearLUSolver

    return LinearLUSolver(tolerance=tol, criterion="RHS", iterations=10)


def _norm_change(a: dict, b: dict) -> float:
    """max(|Δν|, |Δu_x|, |Δu_y|, |Δθ|/θ) between two states."""
    th = np.maximum(np.abs(b["theta"]), 1e-300)
    return float(max(np.max(np.abs(a["nu"] - b["nu"])), np.max(np.abs(a["ux"] - b["ux"])),
                     np.max(np.abs(a["uy"] - b["uy"])), np.max(np.abs(a["theta"] - b["theta"]) / th)))


def _guard(sys: HydroSystem, t: float):
    """Raise StepFailed("guard") if ν ∉ (0, ν_c) or θ ≤ 0 or a field is not finite."""
    for name in FIELDS:
        v = sys.field(name)
        bad = ~np.isfinite(v)
        if name == "nu":
            bad |= (v <= 0) | (v >= kinetic.NU_C)
            rule = f"0 < nu < nu_c = {kinetic.NU_C}"
        elif name == "theta":
            bad |= v <= 0
            rule = "theta > 0"
        else:
            rule = "finite"
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise StepFailed("guard", f"{name} = {v[i]:.6g} breaks {rule} at y = {sys.y[i]:+.3f} (t = {t:.6g})")


def sweep_step(sys: HydroSystem, dt: float, t_new: float, solver, st: Settings, tol=None, max_sweeps=None) -> int:
    """Sweep one implicit step of size dt (old values already set) until the update is below tol; returns the sweeps."""
    prev = sys.state()
    tol = st.sweep_tol if tol is None else tol
    with np.errstate(all="ignore"):
        for k in range(1, (max_sweeps or st.max_sweeps) + 1):
            sys.update()
            sys.last_residual = float(sys.equation.sweep(var=sys.var, dt=dt, solver=solver))
            _guard(sys, t_new)
            cur = sys.state()
            change = _norm_change(cur, prev)
            prev = cur
            if change < tol:
                sys.update()  # coefficients and wall values of the converged state
                return k
    raise StepFailed("sweeps", f"sweeps did not converge in {k} (last update {change:.2e}) at t = {t_new:.6g}")


def newton_step(sys: HydroSystem, dt, t_new: float, st: Settings, tol=None, max_iter: int = 12,
                refresh: int = 3) -> int:
    """Solve one implicit step (``dt``; None: the steady equations) by Newton's method on :meth:`HydroSystem.residual`.

    The residual is FiPy's own finite-volume assembly of the same coefficients
    (checked against FiPy's matrix in the tests), so its zero is the fixed
    point of the Picard sweeps; the Jacobian is a coloured finite difference
    (:func:`~.equations.steady_jacobian`) plus the analytic transient part,
    refreshed every ``refresh`` iterations.  The steady equations leave the
    total mass free (the mass rows sum to zero), so for ``dt=None`` the last
    mass row is replaced by Σνh = the current mass.  Updates that leave
    (0, ν_c) or θ > 0 are halved (up to 8 times).  Stops when the update is
    below ``tol`` (the sweep norm); returns the iterations.
    """
    from scipy.sparse.linalg import splu

    from shearstudy.theory.hydro.equations import steady_jacobian, transient_jacobian

    tol = st.sweep_tol if tol is None else tol
    N, h = sys.N, sys.h
    val = np.array(sys.var.value, float)
    mass = float(np.sum(val[0]) * h)
    lu = None
    change = prev = np.inf
    # the steady Jacobian of the previous step is reused while Newton contracts well (≥ ×5 per iteration);
    # otherwise it is recomputed at the current iterate (and then every ``refresh`` iterations)
    Js = getattr(sys, "_jacobian", None) if dt is not None else None
    fresh_at = None if Js is not None else 1
    stale = False
    with np.errstate(all="ignore"):
        for k in range(1, max_iter + 1):
            r = sys.residual(val, dt)
            if dt is None:
                r[0, -1] = np.sum(val[0]) * h - mass
            if not np.all(np.isfinite(r)):
                raise StepFailed("guard", f"non-finite residual at t = {t_new:.6g}")
            if stale or fresh_at == k or (fresh_at is not None and (k - fresh_at) % refresh == 0) or lu is None:
                if stale or fresh_at is not None or Js is None:
                    Js = steady_jacobian(sys, val)
                    if fresh_at is None:
                        fresh_at = k
                    stale = False
                if dt is not None:
                    J = Js + transient_jacobian(sys, val, dt)
                else:
                    J = Js.tolil()
                    J[N - 1, :] = 0.0
                    J[N - 1, :N] = h
                try:
                    lu = splu(J.tocsc())
                except RuntimeError as exc:
                    raise StepFailed("sweeps", f"singular Jacobian at t = {t_new:.6g}: {exc}") from None
            dx = lu.solve(-r.ravel()).reshape(val.shape)
            if not np.all(np.isfinite(dx)):
                raise StepFailed("sweeps", f"Newton update not finite at t = {t_new:.6g}")
            lam = 1.0
            for _ in range(9):
                new = val + lam * dx
                if np.all(new[0] > 0) and np.all(new[0] < kinetic.NU_C) and np.all(new[3] > 0):
                    break
                lam *= 0.5
            else:
                raise StepFailed("guard", f"Newton update leaves 0 < nu < nu_c, theta > 0 at t = {t_new:.6g}")
            th = np.maximum(np.abs(new[3]), 1e-300)
            change = float(max(np.max(np.abs(new[:3] - val[:3])), np.max(np.abs(new[3] - val[3]) / th)))
            val = new
            if fresh_at is None and (change > 0.2 * prev or k >= 3):
                stale = True  # the reused Jacobian contracts too slowly
            prev = change
            if change < tol and lam == 1.0:
                if dt is not None:
                    sys._jacobian = Js
                sys.var.setValue(val)
                _guard(sys, t_new)
                sys.update()
                sys.last_residual = float(np.max(np.abs(sys.residual(val, dt))))
                return k
    sys.var.setValue(val)
    sys._jacobian = None
    raise StepFailed("sweeps", f"Newton did not converge in {max_iter} iterations (last update {change:.2e}) "
                               f"at t = {t_new:.6g}")


def nonlinear_step(sys: HydroSystem, dt, t_new: float, solver, st: Settings, tol=None) -> int:
    """One implicit step with the configured nonlinear solver (:func:`newton_step` or :func:`sweep_step`)."""
    if st.nonlinear == "newton":
        return newton_step(sys, dt, t_new, st, tol=tol)
    return sweep_step(sys, dt, t_new, solver, st, tol=tol)


def steady_solve(sys: HydroSystem, st: Settings, dt0: float = 1.0, dt_final: float = 1e8, t0: float = 0.0,
                 progress=None) -> dict:
    """The discrete steady state by pseudo-transient continuation, then Newton on the steady equations.

    Backward-Euler steps of the same discrete equations (mass conserved
    exactly) with a step that grows ×4 after an easy step (≤ 4 iterations),
    ×1.5 otherwise, and shrinks ×4 after a failure, until dt ≥ ``dt_final``;
    then Newton on the steady residual with the mass fixed, to ``polish_tol``.
    Returns statistics (pseudo-time reached, steps, iterations, final residual).
    On failure raises :class:`RunAborted` with ``.t`` the pseudo-time of the last accepted state
    (which the system then holds).  ``progress``: called as ``progress(t, dt)`` after each step.
    """
    dt, t = dt0, t0
    stats = {"steps": 0, "rejected": 0, "iterations": 0}
    sys.a0, sys.hist = 1.0, 0.0 * sys.hist

    def abort(message):
        err = RunAborted(message)
        err.t = t
        return err

    while dt < dt_final:
        if stats["steps"] + stats["rejected"] >= 400:
            raise abort(f"pseudo-transient continuation: no steady state after {stats['steps']} steps "
                        f"(t = {t:.6g}, dt = {dt:.3g})")
        old = sys.state()
        sys.update_old()
        try:
            k = newton_step(sys, dt, t + dt, st)
        except StepFailed:
            sys.restore(old)
            stats["rejected"] += 1
            dt *= 0.25
            if dt < st.dt_min:
                raise abort(f"pseudo-transient continuation to a steady state failed at t = {t:.6g}") from None
            continue
        stats["steps"] += 1
        stats["iterations"] += k
        t += dt
        if progress is not None:
            progress(t, dt)
        dt *= 4.0 if k <= 4 else 1.5
    before = sys.state()
    try:
        stats["iterations"] += newton_step(sys, None, t, st, tol=st.polish_tol, max_iter=30, refresh=1)
    except StepFailed as exc:
        sys.restore(before)
        raise abort(f"Newton on the steady equations failed after continuation to t = {t:.6g}: {exc}") from None
    stats["t"] = t
    stats["residual"] = sys.last_residual
    return stats


def energy_balance(sys: HydroSystem) -> dict:
    """Steady energy balance (docs/physics.md §4) over the whole channel, from the discrete fluxes.

    wall work = Σ_walls U_w × (x-momentum flux into the gas) = 2|τ|u_w in steady
    state; bulk loss = Σ χ h (Eq. 23); wall loss = Σ Γ (Eq. 32); slip heating is
    part of the work.  ``residual`` = work − bulk − wall loss.
    """
    sys.update()
    work = sum(w["shear"].flux_in * (s * sys.wall_speed) for w, s in ((sys.wall["top"], 1.0), (sys.wall["bottom"], -1.0)))
    bulk = float(np.sum(sys.chi_cells) * sys.h)
    wall = float(sys.wall["top"]["energy"].loss + sys.wall["bottom"]["energy"].loss)
    res = work - bulk - wall
    return {"wall_work": float(work), "bulk_loss": bulk, "wall_loss": wall, "residual": float(res),
            "relative": float(res / work) if work else float("nan")}


def diagnostics(sys: HydroSystem, t: float) -> dict:
    """The per-output numbers of the CLI's --json: ν(0), θ(0), u_x on the walls, wall p and τ, mass."""
    ws = sys.wall_stresses()
    return {"t": float(t), "nu0": sys.at_centre("nu"), "theta0": sys.at_centre("theta"),
            "ux_wall": ws["ux_wall"], "p": ws["p"], "tau": ws["tau"], "mass": sys.mass()}


@dataclass
class HydroRun:
    """What a run computed: output states, their diagnostics, solver statistics."""

    system: HydroSystem
    settings: Settings
    t0: float
    outputs: list = field(default_factory=list)  # dicts of diagnostics
    states: list = field(default_factory=list)  # dicts of field arrays
    stats: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    steady: dict | None = None  # steady-state time and energy balance, if reached

    def record(self, t: float, label: str):
        d = diagnostics(self.system, t)
        d["label"] = label
        self.outputs.append(d)
        self.states.append(self.system.state())

    def profiles(self) -> Profiles:
        """The outputs in the shared profile format (err arrays NaN)."""
        s = self.system
        times = [o["t"] for o in self.outputs]
        meta = {"source": "hydro", "model": s.model.name, "closure": s.closure.name,
                "closure_params": s.closure.params, "e": s.e, "phi": s.phi, "Phi": s.Phi, "h": s.h,
                "height": s.height, "wall_speed": s.wall_speed, "t0": self.t0, "labels": [o["label"] for o in self.outputs],
                "outputs": self.outputs, "solver": self.stats, "settings": asdict(self.settings),
                "steady": self.steady}
        meta.update(self.meta)
        kw = {k: np.array([st[k] for st in self.states]) for k in FIELDS}
        return Profiles(y_edges=s.y_edges, t_start=times, t_end=times, meta=meta, **kw)


def _parse_times(t0, times):
    """The output times, sorted: finite and not before t0 (a NaN once hung the integration)."""
    t0 = number(t0, "initial time t0", units="2 sigma/U")
    return sorted(number(t, "output time", t0, units="2 sigma/U; not before t0") for t in times)


def integrate(sys: HydroSystem, t0: float, times=(), steady: bool = False, settings: Settings | None = None,
              record_initial: bool = True, progress=None) -> HydroRun:
    """Integrate from the system's current state at t0 through ``times``, then (``steady``) to steady state.

    Returns a :class:`HydroRun`; raises :class:`RunAborted` (with ``.run``,
    the outputs so far) when a step cannot be made or the steady solver gives up
    (then the last state it reached is recorded too, labelled "last").
    ``progress``: called as ``progress(t, dt)`` after each accepted step (units 2σ/U).
    """

    def give_up(exc, t_last):
        stats["wall_s"] = _time.perf_counter() - wall0
        if t_last is not None and (not run.outputs or t_last > run.outputs[-1]["t"]):
            run.record(t_last, "last")
        err = RunAborted(f"hydro run stopped: {exc}; {len(run.outputs)} output(s) kept")
        err.run = run
        return err

    st = (settings or Settings()).check()
    targets = _parse_times(t0, times)
    solver = make_solver(st.solver_tol)
    run = HydroRun(system=sys, settings=st, t0=float(t0))
    stats = {"steps": 0, "rejected_lte": 0, "rejected_guard": 0, "rejected_sweeps": 0, "sweeps": 0,
             "dt_min": np.inf, "dt_max": 0.0, "solver": "scipy LinearLUSolver", "solver_tolerance": st.solver_tol,
             "solver_criterion": "RHS", "sweep_tol": st.sweep_tol, "lte_tol": st.lte_tol, "steady_tol": st.steady_tol}
    run.stats = stats
    wall0 = _time.perf_counter()
    t = float(t0)
    try:
        _guard(sys, t)
    except StepFailed as exc:
        raise InputError(f"initial state is not admissible: {exc}") from None
    sys.update()
    if record_initial:
        run.record(t, "initial")
    hist = hist2 = None  # (state before the previous step, its dt), and the one before
    dt = st.dt0
    i_target = 0
    steady_phase = False
    while True:
        if i_target < len(targets):
            t_goal = targets[i_target]
            if t_goal - t <= 1e-12 * max(1.0, abs(t)):
                run.record(t_goal, "t")
                i_target += 1
                continue
            dt_try = min(dt, st.dt_max, t_goal - t)
        elif steady and not steady_phase:
            if st.nonlinear == "newton":
                try:
                    ss = steady_solve(sys, st, dt0=max(dt, st.dt_steady_min), t0=t, progress=progress)
                except RunAborted as exc:
                    raise give_up(exc, getattr(exc, "t", None)) from None
                stats["steady_solver"] = ss
                stats["sweeps"] += ss["iterations"]
                run.record(ss["t"], "steady")
                run.steady = {"t": ss["t"], "rate": 0.0, "method": "pseudo-transient continuation + Newton",
                              "residual": ss["residual"], "energy_balance": energy_balance(sys)}
                break
            steady_phase = True
            continue
        elif steady_phase:
            if t - t0 > st.t_steady_max:
                raise give_up(f"no steady state by t = {t:.6g} (criterion max|dpsi|/dt < {st.steady_tol:g})", t)
            dt_try = min(dt, st.dt_steady_max)
        else:
            break
        old = sys.state()
        sys.update_old()
        bdf2 = st.order == 2 and hist is not None
        if bdf2:
            prev_state, dt_prev = hist
            w = dt_try / dt_prev
            sys.a0 = (1 + 2 * w) / (1 + w)
            sys.hist = (w * w / (1 + w)) / dt_try * sys.conserved_change(old, prev_state)
            # initial guess: linear extrapolation (kept only if admissible)
            guess = {k: old[k] + w * (old[k] - prev_state[k]) for k in ("nu", "ux", "uy", "theta", "Pi")}
            guess["theta_wall"] = old["theta_wall"]
            sys.restore(guess)
            try:
                _guard(sys, t)
            except StepFailed:
                sys.restore(old)
        else:
            sys.a0, sys.hist = 1.0, 0.0 * sys.hist
        try:
            n_sw = nonlinear_step(sys, dt_try, t + dt_try, solver, st)
        except StepFailed as exc:
            sys.restore(old)
            stats["rejected_" + exc.kind] += 1
            dt = dt_try * (0.25 if exc.kind == "guard" else 0.5)
            if dt < st.dt_min:
                stats["wall_s"] = _time.perf_counter() - wall0
                err = RunAborted(f"hydro run stopped: {exc}; step size fell below {st.dt_min:g}; "
                                 f"{len(run.outputs)} output(s) kept")
                err.run = run
                raise err from None
            continue
        stats["sweeps"] += n_sw
        new = sys.state()
        # local error estimate against polynomial extrapolation of the history
        if hist is None:
            lte = 0.0
        elif bdf2 and hist2 is not None:
            # quadratic extrapolation through the last three states; BDF2's error ≈ (2/11)·distance (constant steps)
            (s2, dt2), (s1, dt1) = hist2, hist
            ta, tb, tc, tn = -(dt1 + dt2), -dt1, 0.0, dt_try
            la = (tn - tb) * (tn - tc) / ((ta - tb) * (ta - tc))
            lb = (tn - ta) * (tn - tc) / ((tb - ta) * (tb - tc))
            lc = (tn - ta) * (tn - tb) / ((tc - ta) * (tc - tb))
            pred = {k: la * s2[k] + lb * s1[k] + lc * old[k] for k in FIELDS}
            lte = 2.0 / 11.0 * _norm_change(new, pred)
        else:
            prev_state, dt_prev = hist
            pred = {k: old[k] + dt_try * (old[k] - prev_state[k]) / dt_prev for k in FIELDS}
            lte = dt_try / (dt_try + dt_prev) * _norm_change(new, pred)
        expo = 1.0 / 3.0 if bdf2 else 0.5
        if lte > st.lte_tol and dt_try > st.dt_min * 4:
            sys.restore(old)
            stats["rejected_lte"] += 1
            dt = dt_try * max(0.2, 0.9 * (st.lte_tol / lte) ** expo)
            continue
        # accepted
        stats["steps"] += 1
        stats["dt_min"] = min(stats["dt_min"], dt_try)
        stats["dt_max"] = max(stats["dt_max"], dt_try)
        rate = _norm_change(new, old) / dt_try
        t += dt_try
        if progress is not None:
            progress(t, dt_try)
        hist2, hist = hist, (old, dt_try)
        grow = 2.0 if lte == 0 else min(2.0, 0.9 * (st.lte_tol / lte) ** expo)
        dt = max(dt, dt_try * grow) if dt_try < dt else dt_try * grow
        if steady_phase and dt_try >= st.dt_steady_min and rate < st.steady_tol:
            try:  # polish the last step's sweeps so that the balances close to solver tolerance
                stats["sweeps"] += sweep_step(sys, dt_try, t, solver, st, tol=st.polish_tol, max_sweeps=200)
            except StepFailed as exc:
                stats["polish"] = str(exc)
            run.record(t, "steady")
            run.steady = {"t": t, "rate": rate, "energy_balance": energy_balance(sys)}
            break
    stats["wall_s"] = _time.perf_counter() - wall0
    stats["dt_min"] = float(stats["dt_min"]) if np.isfinite(stats["dt_min"]) else None
    return run
