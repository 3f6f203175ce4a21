"""Shooting on the centre value ν(0) until the channel mean is ν̄ (Sec. V), and the steady state for given stresses.

For given e, ν̄, Δ and ε = (τ/p)², the steady ν profile depends on ε alone
(:mod:`.equations`).  :func:`shoot_profile` walks the quadrature (53)–(54) (:mod:`.quadrature`)
from trial centre values ν₀ until the channel mean (2/Δ)∫₀^{Δ/2} ν dy equals ν̄ (the printed I₁ lacks
the 1/Δ, docs/physics.md §4), then polishes ν₀ with Brent's method (:func:`scipy.optimize.brentq`).
A centre maximum (the paper's cluster, G(ν₀) < 0) and a centre minimum (a wall-dense state,
G(ν₀) > 0) are both handled.  :func:`solve_steady` adds θ = p/α and u_x from Eqs. (48)–(49).
Units: y in σ, u_x in U/2, θ in U²/8, stresses in ρ_pU²/4.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from shearstudy.checks import number
from shearstudy.errors import InputError, NoSteadyProfile
from shearstudy.theory import kinetic as kt
from shearstudy.theory.steady.equations import check_height, check_nubar, overflow_is_no_profile
from shearstudy.theory.steady.quadrature import _Quadrature, _Shot, _uniform_profile, one_blas_thread
from shearstudy.theory.steady.state import SteadyState, _state_from_profile

MEAN_TOL = 1e-11  # shooting tolerance on the channel mean of ν


class _Close(Exception):
    """Raised by :func:`_brent` when |f| ≤ ftol: the point is good enough."""

    def __init__(self, x):
        super().__init__(x)
        self.x = x


def _brent(f, a, b, fa, fb, xtol=1e-15, ftol=0.0, maxiter=200):
    """Root of f in [a, b] (f(a)·f(b) < 0, both given) by :func:`scipy.optimize.brentq`, stopping early at |f| ≤ ftol.

    The known end values are not recomputed (each is a full quadrature walk), and an evaluation with
    |f| ≤ ftol ends the search at once (a private exception carries the point out of brentq).
    """
    known = {a: fa, b: fb}

    def g(x):
        v = known[x] if x in known else f(x)
        if abs(v) <= ftol:
            raise _Close(x)
        return v

    try:
        return brentq(g, a, b, xtol=xtol, maxiter=maxiter, disp=False)
    except _Close as hit:
        return hit.x


# -- shooting on ν(0) ----------------------------------------------------------------
def _centre_grid(centre, nubar):
    """Trial ν(0) values ordered outwards from ν̄: geometric in the distance from ν̄ (small-amplitude
    profiles) and in the distance from the far end (ν_c for a maximum, 0 for a minimum)."""
    near = np.geomspace(1e-8, 0.5, 20)
    far = 1.0 - np.geomspace(0.4, 1e-9, 14)
    fraction = np.concatenate([near, far])
    if centre == "max":
        return nubar + (kt.NU_C - nubar) * fraction
    return nubar - nubar * fraction


def _shoot(quad: _Quadrature, nubar: float, centre: str):
    """Find ν(0) whose profile has channel mean ν̄ (to MEAN_TOL).

    Walks trial centre values outward from ν̄ until the mean crosses ν̄ (so the
    solution closest to ν̄ is the one found), then polishes the bracket with
    Brent's method.  Near the edges of the set of centre values that give a
    profile at all, and near a zero ν* of G (where a profile can linger
    arbitrarily long), the mean can run through ν̄ between two trial values, so
    those edges are approached geometrically.  Returns (shot, None) on success,
    or (None, what was found) when no profile of this kind exists.
    """
    found = {"means": [], "reasons": set()}

    def walk(nu0):
        shot = quad.walk(nu0, centre)
        if shot.ok:
            found["means"].append(shot.mean)
        else:
            found["reasons"].add(shot.reason)
        return shot

    def G_zero(a, b):
        g = lambda nu: float(quad.FG(nu)[1])
        return _brent(g, a, b, g(a), g(b), xtol=1e-15)

    bracket = _scan(walk, nubar, _centre_grid(centre, nubar), G_zero)
    if bracket is None:
        return None, found
    a, b = bracket
    return (b if a is b else _polish(quad, nubar, centre, a, b)), None


def _scan(walk, nubar, trial, G_zero=None):
    """Walk the trial centre values in order; return a bracket (a, b) of ν̄, (s, s) for an exact hit, or None."""
    prev = None
    for nu0 in trial:
        shot = walk(nu0)
        if shot.ok and abs(shot.mean - nubar) <= MEAN_TOL:
            return shot, shot
        if prev is not None:
            if prev.ok and shot.ok and (prev.mean - nubar) * (shot.mean - nubar) < 0:
                return prev, shot
            if prev.ok != shot.ok:
                hit = _approach_edge(walk, nubar, *((prev, shot) if prev.ok else (shot, prev)))
                if hit is not None:
                    return hit
            if G_zero is not None and (prev.reason == "sign") != (shot.reason == "sign"):
                side = shot if prev.reason == "sign" else prev
                root = G_zero(prev.nu0, shot.nu0)
                ladder = root + (side.nu0 - root) * np.geomspace(0.5, 1e-12, 24)
                hit = _scan(walk, nubar, [side.nu0, *ladder])
                if hit is not None:
                    return hit
        prev = shot
    return None


def _approach_edge(walk, nubar, good: _Shot, bad: _Shot, steps=30):
    """Bisect from a shot that reaches the wall towards one that does not; return a bracket of ν̄ if met."""
    for _ in range(steps):
        mid = walk(0.5 * (good.nu0 + bad.nu0))
        if not mid.ok:
            bad = mid
            continue
        if (good.mean - nubar) * (mid.mean - nubar) <= 0:
            return good, mid
        good = mid
    return None


def _polish(quad, nubar, centre, a: _Shot, b: _Shot) -> _Shot:
    """Brent's method on ν(0) between two successful shots that bracket ν̄."""
    last = {}

    def f(nu0):
        shot = quad.walk(nu0, centre)
        if not shot.ok:
            raise NoSteadyProfile(f"the quadrature from nu(0) = {nu0:.12g} does not reach the wall "
                                  f"although neighbouring centre values do ({shot.reason})")
        last[nu0] = shot
        return shot.mean - nubar

    if abs(b.mean - nubar) <= MEAN_TOL:
        return b
    nu0 = _brent(f, a.nu0, b.nu0, a.mean - nubar, b.mean - nubar, ftol=MEAN_TOL)
    return last.get(nu0) or quad.walk(nu0, centre)


def _no_profile_message(e, eps, nubar, height, found: dict) -> str:
    """Explain why no steady profile exists and which ν̄ the shooting could reach."""
    parts = [f"no steady profile for e = {e:g}, eps = (tau/p)^2 = {eps:.6g}, nubar = {nubar:g}, Delta = {height:g}."]
    for centre, info in found.items():
        kind = "a density maximum (cluster)" if centre == "max" else "a density minimum (wall-dense)"
        why = []
        if "sign" in info["reasons"]:
            why.append("G(nu(0)) has the wrong sign for trial nu(0): " +
                       ("viscous heating exceeds the collisional loss there" if centre == "max"
                        else "the collisional loss exceeds viscous heating there"))
        if "turns" in info["reasons"]:
            why.append("the first integral (53) vanishes before the wall for trial nu(0)")
        if "bound" in info["reasons"]:
            why.append("nu reaches " + ("0" if centre == "max" else f"nu_c = {kt.NU_C}") + " before the wall for trial nu(0)")
        means = info["means"]
        if means:
            rng = f"admissible mean area fractions found: {min(means):.6g} .. {max(means):.6g}"
            if nubar > max(means):
                rng += (f"; a larger nubar would need nu(0) to pass nu_c = {kt.NU_C}" if centre == "max"
                        else f"; a larger nubar would need nu at the wall to pass nu_c = {kt.NU_C}")
        else:
            rng = "no centre value gives a monotone profile"
        parts.append(f"With {kind} at y = 0: {rng}" + (f" ({'; '.join(why)})" if why else "") + ".")
    return " ".join(parts)


def _centres(centre, nubar, quad) -> list[str]:
    """Which kinds of centre to try: ``auto`` tries first the one the sign of G(ν̄) suggests."""
    if centre in ("max", "min"):
        return [centre]
    if centre != "auto":
        raise InputError(f"centre must be 'auto', 'max' or 'min', got {centre!r}")
    heating_wins = quad.FG(nubar)[1] > 0  # G(ν̄) > 0: the centre is a density minimum
    return ["min", "max"] if heating_wins else ["max", "min"]


def shoot_profile(e, eps, nubar, height, with_lambda=True, centre="auto", cooling=1.0, closure="paper",
                  closure_params=None):
    """The half-channel ν profile for ε = (τ/p)² (it depends on ε alone).

    Returns (quadrature, profile dict of :meth:`_Quadrature.profile`, centre kind
    "max", "min" or "uniform").  Raises :class:`NoSteadyProfile` with the
    admissible range found when none exists.  ``closure``: a name of
    :data:`shearstudy.theory.kinetic.CLOSURES` or a closure object (docs/closures.md).
    """
    e = kt.check_e(e)
    nubar, height = check_nubar(nubar), check_height(height)
    try:
        eps = float(eps)
    except (TypeError, ValueError):
        eps = float("nan")
    if not (eps >= 0.0 and math.isfinite(eps)):
        raise InputError(f"eps = (tau/p)^2 = {eps!r} must be a non-negative number")
    quad = _Quadrature(e, eps, 0.5 * height, with_lambda, cooling, kt.get_closure(closure, closure_params))
    with one_blas_thread():
        return _profile_for(quad, nubar, centre, e, eps, height)


def _profile_for(quad, nubar, centre, e, eps, height):
    """The body of :func:`shoot_profile` for a checked ``quad``."""
    c = quad.coefficients(nubar)
    heating = eps * 2.0 * math.sqrt(c.p) / c.eta
    if centre == "auto" and abs(quad.FG(nubar)[1]) <= 1e-9 * heating:  # G(ν̄) = 0: uniform shear
        return quad, _uniform_profile(quad, nubar), "uniform"
    found = {}
    for kind in _centres(centre, nubar, quad):
        shot, info = _shoot(quad, nubar, kind)
        if shot is not None:
            return quad, quad.profile(shot, kind), kind
        found[kind] = info
    raise NoSteadyProfile(_no_profile_message(e, eps, nubar, height, found))


def solve_steady(e, tau, p, nubar, height, with_lambda=True, centre="auto", cooling=1.0, closure="paper",
                 closure_params=None) -> SteadyState:
    """Steady state of Sec. V for given stresses: shoot ν(0) on Eq. (54), then θ, u_x from Eqs. (48)–(49).

    Parameters (paper units): ``e`` restitution (0, 1]; ``tau`` = P_xy and
    ``p`` = P_yy > 0 (ρ_pU²/4); ``nubar`` mean area fraction (0, ν_c);
    ``height`` Δ (σ); ``with_lambda`` keeps λ in F (False: reduced model, docs/physics.md §2);
    ``centre`` "auto", "max" (cluster at y = 0) or "min" (wall-dense);
    ``cooling`` an extra χ prefactor (E3); ``closure``/``closure_params`` the constitutive
    relations (:func:`shearstudy.theory.kinetic.get_closure`, docs/closures.md).  The paper's cases:
    e = 0.85, τ = −0.0017, p = 0.1 and e = 0.798, τ = −0.0017, p = 0.06, ν̄ = 0.121, Δ = 180.
    """
    p, tau = number(p, "normal stress p", units="rho_p U^2/4"), number(tau, "shear stress tau", units="rho_p U^2/4")
    if not (p > 0.0 and math.isfinite(p)):
        raise InputError(f"normal stress p = {p!r} must be positive (units rho_p U^2/4)")
    if not math.isfinite(tau):
        raise InputError(f"shear stress tau = {tau!r} must be a finite number (units rho_p U^2/4)")
    with overflow_is_no_profile(f"tau = {tau:g}, p = {p:g}"):
        quad, prof, kind = shoot_profile(e, (tau / p) ** 2, nubar, height, with_lambda, centre, cooling, closure,
                                         closure_params)
        return _state_from_profile(quad, prof, kind, p, tau, float(nubar))
