"""Steady state with Johnson–Jackson walls (Eqs. 29–32, docs/physics.md §5): p and τ solved for, not fitted.

Beyond the paper, which fits p and τ.  The unknowns on the half channel 0 ≤ y ≤ Δ/2 are ν(y),
w = F ν′, u_x(y) and the two stresses; the conditions are ν′(0) = 0, u_x(0) = 0, the channel
mean ν̄, and the momentum and energy conditions at the top wall,

    −τ = (π/4) φ ν g θ^½ (1 − u_x),    −q_y = (π/4) ν g θ^½ [φ (1 − u_x)² − Φ θ]   at y = Δ/2,

with θ = p/α(ν), τ = −√ε p, u_x′ = −2τ/(η θ^½) and q_y = p^{3/2} w (Eqs. 48–50, :mod:`.equations`).
Both π/4 prefactors of (29) and (32) are kept (:func:`shearstudy.theory.kinetic.jj_shear`).

How it is solved (:func:`solve_jj`), each stage used only if the ones before it fail:

1. *Shooting in ε.*  For each trial ε the ν profile is a shooting (:mod:`.shooting`); the
   momentum condition then fixes p (it is linear in √p), and ε is a root of the energy condition's
   residual.  Trials go outward from the uniform-shear ε; where the profiles cease to exist between
   two trials (ν at a wall running into ν_c, or the first integral vanishing), the edge is approached
   by bisection in ln ε, because the root can sit in the thin band of ε just before the edge (wall-dense
   states of wide channels, e.g. Δ = 600, e = 0.85).  A bracket is refined by Brent's method.
2. *Continuation in Δ.*  The problem is solved at a smaller width (Δ/2, Δ/4, … by stage 1) and the
   solution carried back up in steps of Δ as a boundary-value problem
   (:func:`scipy.integrate.solve_bvp`), each step started from the last solution with its wall
   layer kept at the wall and the centre value extended over the added width.
3. *A start from the hydrodynamics.*  A coarse FiPy steady state (:mod:`shearstudy.theory.hydro`)
   is the initial guess of the boundary-value problem (the caller can also pass one, ``start``).

Whatever stage gives the first solution, it is polished with :func:`scipy.integrate.solve_bvp` on
the full system (unknowns ν, w, u_x, ∫ν dy, ∫χ dy/p^{3/2}; parameters ln p and √ε) under the mean
constraint.  Units: y in σ, u_x in U/2, θ in U²/8, stresses in ρ_pU²/4, heat flux in ρ_pU³/8.
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy.errors import InputError, NoSteadyProfile, RunAborted
from shearstudy.theory import kinetic as kt
from shearstudy.theory.steady.equations import (F_and_G, check_height, check_nubar, check_wall, overflow_is_no_profile,
                                                uniform_eps)
from shearstudy.theory.steady.quadrature import _Quadrature, one_blas_thread
from shearstudy.theory.steady.shooting import _brent, shoot_profile
from shearstudy.theory.steady.state import SteadyState, _mirror, _state_from_profile

BVP_TOL = 1e-8  # solve_bvp collocation tolerance (relative residual)
BVP_BC_TOL = 1e-10
MIN_HEIGHT = 10.0  # continuation in Δ starts no lower than this (units σ)


# -- stage 1: shooting in ε ------------------------------------------------------------------
def _jj_closure(quad: _Quadrature, prof: dict, phi: float, Phi: float) -> dict:
    """Stresses that satisfy the JJ momentum condition for this ε, and the energy condition's residual.

    With τ = −√ε p, θ = p/α and u_x = 2√(εp)·∫α^½/η dy, the momentum condition
    −τ = (π/4)φ ν g θ^½ (1 − u_x) at y = Δ/2 (Eqs. 29–30, docs/physics.md §5) is linear in
    √p: √p = c/[√ε (1 + c J)], c = (π/4)φ ν_w g_w α_w^{−½}, J = 2∫₀^{Δ/2} α^½/η dy.
    The energy condition −q_y = (π/4)ν g θ^½[φ(1−u_x)² − Φθ] (Eqs. 31–32) is
    then one equation for ε; ``residual`` is its imbalance divided by |τ|.
    """
    e, eps = quad.e, quad.eps
    nu_w = float(prof["nu"][-1])
    a_w = float(quad.coefficients(nu_w).p)
    c = float(kt.jj_shear(nu_w, 1.0 / a_w, 1.0, e, phi))
    J = 2.0 * float(prof["shear"][-1])
    root_eps = math.sqrt(eps)
    sqrt_p = c / (root_eps * (1.0 + c * J))
    p = sqrt_p * sqrt_p
    tau = -root_eps * p
    ux_w = root_eps * sqrt_p * J
    wall_in = float(kt.jj_energy(nu_w, p / a_w, 1.0 - ux_w, e, phi, Phi))
    residual = (-(p**1.5) * prof["w_wall"] - wall_in) / abs(tau)
    return {"p": p, "tau": tau, "residual": residual}


def _eps_trials(e, nubar, cooling=1.0, closure="paper"):
    """Trial ε for the JJ closure, nearest the uniform-shear value ε_u (G(ν̄) = 0) first:
    a fine grid around ε_u and a wide log grid 1e-8 .. 1."""
    uniform = uniform_eps(nubar, e, cooling, closure)
    if not uniform > 0.0:  # e = 1: no loss, no uniform state
        return np.geomspace(1e-8, 1.0, 25)
    trials = np.unique(np.concatenate([np.geomspace(1e-8, 1.0, 25), uniform * (1.0 + np.linspace(-0.5, 1.0, 31))]))
    return trials[np.argsort(np.abs(np.log(trials / uniform)))]


def _jj_by_shooting(e, phi, Phi, nubar, height, with_lambda, cooling, closure, log_tol=1e-6, edge_steps=16):
    """Solve the JJ problem as one equation in ε: returns (quad, prof, kind, closure dict).

    Each trial ε is a full shooting followed by :func:`_jj_closure`; the trials of
    :func:`_eps_trials` are taken in order (outward from the uniform-shear ε).  After each one:

    * a sign change of the energy residual between neighbouring trials is refined by Brent's method
      in ln ε (to ``log_tol``; solve_bvp polishes after);
    * a gap between a neighbour with a profile and one without is bisected in ln ε towards the edge
      of existence (at most ``edge_steps`` times, each gap once), because the root can lie in the thin
      band of ε before the edge (wall-dense states of wide channels); a sign change met there is
      refined the same way.

    Raises :class:`NoSteadyProfile` when no root is found.
    """
    cache = {}

    def trial(eps):
        if eps not in cache:
            try:
                quad, prof, kind = shoot_profile(e, eps, nubar, height, with_lambda, "auto", cooling, closure)
                cache[eps] = quad, prof, kind, _jj_closure(quad, prof, phi, Phi)
            except NoSteadyProfile:
                cache[eps] = None
        return cache[eps]

    def res(eps):
        cur = trial(eps)
        return float("nan") if cur is None else cur[3]["residual"]

    def refine(lo, hi):
        x = _brent(lambda x: res(math.exp(x)), math.log(lo), math.log(hi), res(lo), res(hi), xtol=log_tol)
        return trial(math.exp(x))

    def approach_edge(good, bad):
        """Bisect from ``good`` (a profile) towards ``bad`` (none); a bracket of a root met on the way, or None."""
        r_good = res(good)
        for _ in range(edge_steps):
            mid = math.sqrt(good * bad)
            r = res(mid)
            if not math.isfinite(r):
                bad = mid
            elif r * r_good < 0:
                return tuple(sorted((good, mid)))
            else:
                good, r_good = mid, r
        return None

    done = {}  # ε -> residual (NaN where no profile exists)
    edges_tried = set()
    for eps in _eps_trials(e, nubar, cooling, closure):
        done[eps] = res(eps)
        order = sorted(done)
        i = order.index(eps)
        for j in (i - 1, i + 1):
            if not 0 <= j < len(order):
                continue
            other = order[j]
            bracket = None
            if done[eps] * done[other] < 0:
                bracket = tuple(sorted((eps, other)))
            elif math.isfinite(done[eps]) != math.isfinite(done[other]):
                gap = tuple(sorted((eps, other)))
                if gap not in edges_tried:
                    edges_tried.add(gap)
                    good, bad = (eps, other) if math.isfinite(done[eps]) else (other, eps)
                    bracket = approach_edge(good, bad)
            if bracket is not None:
                best = refine(*bracket)
                if best is not None:
                    return best
    raise NoSteadyProfile(
        f"no steady profile satisfies the Johnson-Jackson wall conditions for e = {e:g}, phi = {phi:g}, "
        f"Phi = {Phi:g}, nubar = {nubar:g}, Delta = {height:g}: the energy condition at the wall has no root "
        f"for eps = (tau/p)^2 in 1e-8 .. 1 among the profiles that exist")


# -- the boundary-value problem ------------------------------------------------------------------
def _guess_from_profile(quad: _Quadrature, prof: dict, closure: dict) -> dict:
    """A solve_bvp start (nodes y and z = ν, w, u_x, ∫ν, ∫χ/p^{3/2}; p, ε) from a shooting profile."""
    y = prof["y"]
    keep = np.unique(np.linspace(0, y.size - 1, min(y.size, 400)).astype(int))
    y0, nu0 = y[keep], prof["nu"][keep]
    y0, idx = np.unique(y0, return_index=True)
    nu0 = nu0[idx]
    w0 = np.gradient(nu0, y0) * F_and_G(nu0, quad.e, 0.0, quad.with_lambda, coeffs=quad.coefficients(nu0))[0]
    p, tau = closure["p"], closure["tau"]
    z0 = np.vstack([nu0, w0, -2.0 * tau / math.sqrt(p) * prof["shear"][keep][idx], prof["mass"][keep][idx],
                    prof["loss"][keep][idx]])
    return {"y": y0, "z": z0, "p": p, "eps": quad.eps}


def _guess_from_nu(quad: _Quadrature, y, nu, eps, phi, p=None) -> dict:
    """A solve_bvp start from a ν profile on 0 ≤ y ≤ Δ/2 and ε: w = Fν′, and u_x, ∫ν, ∫χ integrated from it.

    p is taken from the momentum condition (29) for this profile (:func:`_jj_closure`) unless given.
    """
    y = np.asarray(y, float)
    nu = np.clip(np.asarray(nu, float), 1e-6, kt.NU_C * (1.0 - 1e-6))
    c = quad.coefficients(nu)
    a = c.p
    Fv = F_and_G(nu, quad.e, 0.0, quad.with_lambda, coeffs=c)[0]
    w = np.gradient(nu, y) * Fv
    w[0] = 0.0

    def running(f):
        return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(y))])

    shear = running(np.sqrt(a) / c.eta)
    loss = running(quad.closure.chi(c, 1.0 / a, 0.0, 2.0 * math.sqrt(eps) * np.sqrt(a) / c.eta, quad.cooling))
    if p is None:
        c_w = float(kt.jj_shear(nu[-1], 1.0 / a[-1], 1.0, quad.e, phi))
        sqrt_p = c_w / (math.sqrt(eps) * (1.0 + 2.0 * c_w * shear[-1]))
        p = sqrt_p * sqrt_p
    ux = 2.0 * math.sqrt(eps * p) * shear
    return {"y": y, "z": np.vstack([nu, w, ux, running(nu), loss]), "p": float(p), "eps": float(eps)}


def _jj_bvp(quad: _Quadrature, guess: dict, phi: float, Phi: float, nubar: float, max_nodes: int = 100000):
    """solve_bvp on 0 ≤ y ≤ Δ/2, unknowns ν, w = Fν′, u_x, ∫ν, ∫χ/p^{3/2}, and ln p, √ε, from ``guess``.

    Returns the scipy result (``status`` 0 on success).
    """
    from scipy.integrate import solve_bvp

    e, L = quad.e, quad.L

    def rhs(y, z, params):
        nu, w, ux, mass, loss = z
        ln_p, root_eps = params
        c = quad.coefficients(nu)
        a = c.p
        Fv, Gv = F_and_G(nu, e, root_eps * root_eps, quad.with_lambda, quad.cooling, coeffs=c)
        return np.vstack([w / Fv, Gv,
                          2.0 * root_eps * np.exp(0.5 * ln_p) * np.sqrt(a) / c.eta,  # −2τ/(η θ^½), τ = −√ε p
                          nu,
                          quad.closure.chi(c, 1.0 / a, 0.0, 2.0 * abs(root_eps) * np.sqrt(a) / c.eta, quad.cooling)])

    def bc(z0, zL, params):
        ln_p, root_eps = params
        p = math.exp(ln_p)
        nu_w, w_w, ux_w, mass_w, _ = zL
        theta_w = p / float(quad.coefficients(nu_w).p)
        return np.array([z0[1], z0[2], z0[3], z0[4], mass_w - nubar * L,
                         # momentum (29)-(30): −τ = (π/4) φ ν g θ^½ (1 − u_x), divided by p
                         root_eps - kt.jj_shear(nu_w, theta_w, 1.0 - ux_w, e, phi) / p,
                         # energy (31)-(32): −q_y = (π/4) ν g θ^½ [φ(1 − u_x)² − Φθ], divided by p^{3/2}
                         -w_w - kt.jj_energy(nu_w, theta_w, 1.0 - ux_w, e, phi, Phi) / p**1.5])

    with np.errstate(all="ignore"):
        return solve_bvp(rhs, bc, guess["y"], guess["z"], p=[math.log(guess["p"]), math.sqrt(guess["eps"])],
                         tol=BVP_TOL, bc_tol=BVP_BC_TOL, max_nodes=max_nodes)


def _admissible(sol) -> bool:
    """A converged solve_bvp solution with 0 < ν < ν_c, ε > 0 everywhere on its mesh."""
    if sol.status != 0:
        return False
    nu = sol.y[0]
    return bool(np.all(np.isfinite(sol.y)) and np.all(nu > 0.0) and np.all(nu < kt.NU_C) and sol.p[1] > 0.0)


def _centre_kind(nu) -> str:
    """'max' (cluster at y = 0), 'min' (wall-dense) or 'uniform' from the half-channel ν profile."""
    nu = np.asarray(nu, float)
    spread = float(nu[-1] - nu[0])
    if abs(spread) <= 1e-9 * float(np.max(nu)):
        return "uniform"
    return "max" if spread < 0 else "min"


def _state_from_bvp(quad: _Quadrature, sol, nubar: float, method: str = "bvp", centre: str | None = None,
                    n: int = 4001) -> SteadyState:
    """A :class:`SteadyState` sampled densely from solve_bvp's interpolant."""
    e, L = quad.e, quad.L
    p, root_eps = math.exp(sol.p[0]), float(sol.p[1])
    tau = -root_eps * p
    y = np.linspace(0.0, L, n)
    nu, w, ux, _, loss = sol.sol(y)
    theta = p / quad.coefficients(nu).p
    return SteadyState(
        y=_mirror(y, -1), nu=_mirror(nu, 1), theta=_mirror(theta, 1), ux=_mirror(ux, -1),
        e=e, p=p, tau=tau, eps=root_eps**2, nubar=nubar, height=2.0 * L,
        nu0=float(nu[0]), nu_wall=float(nu[-1]), theta0=float(theta[0]), theta_wall=float(theta[-1]),
        ux_wall=float(ux[-1]), q_wall=p**1.5 * float(w[-1]), dissipation=p**1.5 * float(loss[-1]),
        centre=centre or _centre_kind(nu), with_lambda=quad.with_lambda, cooling=quad.cooling, method=method,
        closure=quad.closure.name)


# -- stage 2: continuation in Δ ---------------------------------------------------------------------
def _carry(sol, L_old: float, quad: _Quadrature, phi: float, n: int = 600) -> dict:
    """Start at half-width ``quad.L`` from a solution at ``L_old``: the wall layer kept at the wall, the centre
    value extended over the added width (y_old = max(0, y − (L − L_old))), ε kept, p from the momentum condition."""
    L = quad.L
    s = np.linspace(0.0, 1.0, n)
    y = L * (1.0 - (1.0 - s) ** 2)  # nodes denser towards the wall
    y_old = np.clip(y - (L - L_old), 0.0, L_old)
    nu = sol.sol(y_old)[0]
    return _guess_from_nu(quad, y, nu, float(sol.p[1]) ** 2, phi)


def _continue_in_height(e, phi, Phi, nubar, height, with_lambda, cooling, closure, log=None):
    """Stage 2: solve at Δ/2^k by shooting (+ solve_bvp), then step Δ back up with solve_bvp.

    Returns (quad, sol) at ``height`` or raises :class:`NoSteadyProfile`.
    """
    start, sol, quad = height, None, None
    while sol is None:
        start = 0.5 * start
        if start < MIN_HEIGHT:
            raise NoSteadyProfile(f"continuation in Delta: no Johnson-Jackson steady state found at any "
                                  f"Delta >= {MIN_HEIGHT:g} below {height:g} to start from")
        try:
            q, prof, _, clo = _jj_by_shooting(e, phi, Phi, nubar, start, with_lambda, cooling, closure)
        except NoSteadyProfile:
            continue
        cand = _jj_bvp(q, _guess_from_profile(q, prof, clo), phi, Phi, nubar)
        if _admissible(cand):
            sol, quad = cand, q
    factor = 1.5
    cur = start
    while cur < height:
        nxt = min(height, cur * factor)
        q = _Quadrature(e, quad.eps, 0.5 * nxt, with_lambda, cooling, closure)
        cand = _jj_bvp(q, _carry(sol, quad.L, q, phi), phi, Phi, nubar)
        if _admissible(cand):
            sol, quad, cur = cand, q, nxt
            factor = min(1.5, factor * 1.2)
            if log is not None:
                log(f"continuation: Delta = {nxt:g}")
            continue
        factor = 1.0 + 0.5 * (factor - 1.0)
        if factor < 1.01:
            raise NoSteadyProfile(f"continuation in Delta stalled at Delta = {cur:g} on the way to {height:g}")
    return quad, sol


# -- stage 3: a start from the hydrodynamics -------------------------------------------------------
def _guess_from_start(quad: _Quadrature, start, phi: float) -> dict:
    """A solve_bvp start from a hydrodynamic steady state: a :class:`~shearstudy.theory.hydro.HydroRun`, a
    :class:`~shearstudy.profiles.Profiles` (last window; p, τ from ``meta['outputs']``) or a dict with
    arrays ``y``, ``nu``, ``ux`` over the whole channel and scalars ``p``, ``tau``."""
    if hasattr(start, "states") and hasattr(start, "outputs"):  # HydroRun
        st, out = start.states[-1], start.outputs[-1]
        fields = {"y": start.system.y, "nu": st["nu"], "ux": st["ux"], "p": out["p"], "tau": out["tau"]}
    elif hasattr(start, "nu") and hasattr(start, "meta"):  # Profiles
        out = (start.meta.get("outputs") or [{}])[-1]
        if "p" not in out or "tau" not in out:
            raise InputError("start profiles carry no p and tau (meta['outputs']): give a hydro steady state")
        fields = {"y": start.y - 0.5 * (start.y_edges[0] + start.y_edges[-1]), "nu": start.nu[-1],
                  "ux": start.ux[-1], "p": out["p"], "tau": out["tau"]}
    else:
        fields = dict(start)
    y = np.asarray(fields["y"], float)
    nu = np.asarray(fields["nu"], float)
    p, tau = float(fields["p"]), float(fields["tau"])
    if not (p > 0.0 and math.isfinite(tau) and tau != 0.0):
        raise InputError(f"start state has p = {p!r}, tau = {tau!r}: a sheared steady state needs p > 0, tau != 0")
    # symmetrise onto 0 ≤ y ≤ Δ/2 (ν even), and put nodes at the centre and at the wall
    half = np.linspace(0.0, quad.L, 400)
    nu_half = 0.5 * (np.interp(half, y, nu) + np.interp(-half, y, nu))
    return _guess_from_nu(quad, half, nu_half, (tau / p) ** 2, phi, p)


def _hydro_start(e, phi, Phi, nubar, height, closure, with_lambda):
    """Stage 3 without a given start: a coarse FiPy steady state from a uniform state (h = Δ/100 in [1, 4] σ)."""
    from shearstudy.theory.hydro import HydroSystem, integrate, uniform_state

    h = float(np.clip(height / 100.0, 1.0, 4.0))
    model = "full" if with_lambda else "reduced"
    sys = HydroSystem(height, h, e, model, phi=phi, Phi=Phi, closure=closure)
    sys.set_state(**uniform_state(sys.y, nubar, height, theta0=1.0))
    return integrate(sys, 0.0, [], steady=True)


# -- the solver -----------------------------------------------------------------------------------------
def solve_jj(e, phi, Phi, nubar, height, with_lambda=True, cooling=1.0, closure="paper", closure_params=None,
             start=None, use_hydro=True) -> SteadyState:
    """Steady state with Johnson–Jackson walls (Eqs. 29–32, docs/physics.md §5): ν, θ, u_x and p, τ solved for.

    ``phi`` is the roughness and ``Phi`` the hardness of the walls (paper: 0.20, 0.24); the π/4
    prefactors of (29) and (32) are kept.  ``closure``/``closure_params``: the constitutive relations
    (docs/closures.md); ``cooling`` an extra loss prefactor.  ``start``: an initial guess from a
    hydrodynamic steady state (see :func:`_guess_from_start`), tried first.  ``use_hydro``: allow the
    last-resort start from a coarse FiPy steady state (stage 3 of the module docstring).

    Returns the solve_bvp solution (``method`` "bvp", or "bvp (continuation in Delta)", "bvp (from the
    hydrodynamic steady state)"), or the shooting one (``method`` "shooting (...)") if solve_bvp does
    not converge from a shooting solution.  Raises :class:`NoSteadyProfile` when nothing is found.
    """
    e = kt.check_e(e)
    phi, Phi = check_wall(phi, Phi)
    nubar, height = check_nubar(nubar), check_height(height)
    model = kt.get_closure(closure, closure_params)
    with one_blas_thread(), overflow_is_no_profile(f"phi = {phi:g}, Phi = {Phi:g}"):
        return _solve_jj(e, phi, Phi, nubar, height, with_lambda, cooling, model, start, use_hydro)


def _solve_jj(e, phi, Phi, nubar, height, with_lambda, cooling, model, start, use_hydro) -> SteadyState:
    """The stages of :func:`solve_jj` (module docstring) for checked arguments."""
    failures = []
    if start is not None:
        quad = _Quadrature(e, 0.0, 0.5 * height, with_lambda, cooling, model)
        sol = _jj_bvp(quad, _guess_from_start(quad, start, phi), phi, Phi, nubar)
        if _admissible(sol):
            return _finish(quad, sol, nubar, phi, Phi, "bvp (from the given start)")
        failures.append(f"from the given start: {sol.message}")
    try:
        quad, prof, kind, clo = _jj_by_shooting(e, phi, Phi, nubar, height, with_lambda, cooling, model)
    except NoSteadyProfile as exc:
        failures.append(str(exc))
    else:
        sol = _jj_bvp(quad, _guess_from_profile(quad, prof, clo), phi, Phi, nubar)
        if _admissible(sol):
            return _finish(quad, sol, nubar, phi, Phi, "bvp", kind)
        state = _state_from_profile(quad, prof, kind, clo["p"], clo["tau"], nubar)
        state.method = f"shooting (solve_bvp did not converge: {sol.message})"
        state.phi, state.Phi = phi, Phi
        return state
    try:
        quad, sol = _continue_in_height(e, phi, Phi, nubar, height, with_lambda, cooling, model)
        return _finish(quad, sol, nubar, phi, Phi, "bvp (continuation in Delta)")
    except NoSteadyProfile as exc:
        failures.append(str(exc))
    if use_hydro:
        try:
            run = _hydro_start(e, phi, Phi, nubar, height, model, with_lambda)
        except RunAborted as exc:
            failures.append(f"hydrodynamic start: {exc}")
        else:
            quad = _Quadrature(e, 0.0, 0.5 * height, with_lambda, cooling, model)
            sol = _jj_bvp(quad, _guess_from_start(quad, run, phi), phi, Phi, nubar)
            if _admissible(sol):
                return _finish(quad, sol, nubar, phi, Phi, "bvp (from the hydrodynamic steady state)")
            failures.append(f"from the hydrodynamic steady state: {sol.message}")
    raise NoSteadyProfile("; ".join(failures))


def _finish(quad, sol, nubar, phi, Phi, method, centre=None) -> SteadyState:
    state = _state_from_bvp(quad, sol, nubar, method, centre)
    state.phi, state.Phi = phi, Phi
    return state
