"""The steady equations of Sec. V: F(ν), G(ν) of Eqs. (50)–(52) corrected, and the parameter guards.

With u_y = 0, P_yy = p and P_xy = τ are constants (Eqs. 47–49), θ = p/α(ν) with α = ν[1+(1+e)νg]/2
(docs/physics.md §4, E14), du_x/dy = −2τ/(η θ^½), and the energy equation (46) becomes
d/dy[F(ν) ν′] = G(ν) (Eq. 50) with the heat flux q_y = p^{3/2} F ν′.  Units: y in σ, stresses in
ρ_pU²/4, heat flux in ρ_pU³/8; F, G are per p^{3/2} (so dimensionless in these units).

Every coefficient comes from :func:`shearstudy.theory.kinetic.coefficients` of the chosen closure
(docs/closures.md), evaluated once per node.
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np

from shearstudy.errors import InputError, NoSteadyProfile
from shearstudy.theory import kinetic as kt


def F_and_G(nu, e, eps, with_lambda=True, cooling=1.0, closure="paper", closure_params=None, coeffs=None):
    """F(ν) and G(ν) of Eqs. (51)–(52), corrected (docs/physics.md §4).

    F = α^{−3/2}[α′ κ/α − λ] with α = ν[1+(1+e)νg]/2 (the printed α is inverted, E14) and
    α′ = ½ + r d(ν²g)/dν, r = (1+e)/2 (E15); q_y = p^{3/2} F dν/dy.
    G = ε·2α^½/η − f (1−e) ξ_I α^{−3/2}, ε = (τ/p)²: viscous heating minus collisional loss, with ξ_I = (1+e)ν²g/√(2π) (so that (1−e)ξ_I θ^{3/2} is
    Eq. 23 at u_y = 0) and f = ``cooling`` × the closure's loss factor (docs/closures.md; ``ekt`` with
    the steady shear ratio |u_x′|/θ^½ = 2√ε α/η).
    ``with_lambda=False`` drops λ (the reduced model's steady state, docs/physics.md §2).
    ``coeffs``: precomputed :class:`~shearstudy.theory.kinetic.Coefficients` at ``nu``.
    """
    c = coeffs if coeffs is not None else kt.coefficients(nu, e, closure, closure_params, check=False)
    a = c.p  # α(ν), E14
    bracket = c.dp * c.kappa / a
    if with_lambda:
        bracket = bracket - c.lam
    root_a = np.sqrt(a)
    a32 = a * root_a
    loss = cooling * c.chi_factor
    if c.closure == "ekt":
        loss = loss * c.model.reduction(c, 2.0 * math.sqrt(max(float(eps), 0.0)) * a / c.eta)
    return bracket / a32, eps * 2.0 * root_a / c.eta - loss * (1.0 - e) * c.loss_base / a32


def F(nu, e, with_lambda=True, closure="paper", closure_params=None):
    """F(ν) of Eq. (51) corrected (E14, E15); see :func:`F_and_G`."""
    return F_and_G(nu, e, 0.0, with_lambda, 1.0, closure, closure_params)[0]


def G(nu, e, eps, cooling=1.0, closure="paper", closure_params=None):
    """G(ν) of Eq. (52) with α of E14; see :func:`F_and_G`."""
    return F_and_G(nu, e, eps, True, cooling, closure, closure_params)[1]


def uniform_eps(nubar, e, cooling=1.0, closure="paper", closure_params=None) -> float:
    """ε = (τ/p)² of uniform shear at ν̄, where G(ν̄) = 0 (dimensionless; 0 at e = 1).

    ε_u = f (1−e) ξ_I η/(2α²) (:func:`F_and_G`); ``ekt`` solves the implicit equation (its loss
    depends on ε through the shear ratio) by fixed-point iteration.
    """
    c = kt.coefficients(nubar, e, closure, closure_params, check=False)
    a = float(c.p)
    base = float(cooling * c.chi_factor * (1.0 - e) * c.loss_base * c.eta / (2.0 * a * a))
    if c.closure != "ekt" or base <= 0.0:
        return base
    eps = base
    for _ in range(200):
        new = base * float(c.model.reduction(c, 2.0 * math.sqrt(eps) * a / c.eta))
        if abs(new - eps) <= 1e-15 * eps:
            break
        eps = new
    return eps


@contextmanager
def overflow_is_no_profile(what: str):
    """Extreme but allowed parameters (p = 1e308, phi = 1e-320) overflow or divide by zero inside the
    equations: say that no steady profile was found for them, in one line, instead of a traceback."""
    try:
        with np.errstate(over="raise"):  # numpy's overflow too: a warning on stderr, then inf in the profile
            yield
    except (OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        raise NoSteadyProfile(f"no steady profile for {what}: the equations overflow floating point "
                              f"({exc})") from None


def check_height(height) -> float:
    """Channel width Δ (units σ) as a float; :class:`InputError` unless Δ > 0."""
    try:
        h = float(height)
    except (TypeError, ValueError):
        h = float("nan")
    if not (h > 0.0 and math.isfinite(h)):
        raise InputError(f"channel height Delta = {height!r} must be a positive number (units sigma)")
    return h


def check_nubar(nubar) -> float:
    """Mean area fraction ν̄ as a float; :class:`InputError` unless 0 < ν̄ < ν_c."""
    return float(kt.check_nu(float(nubar)))


def check_wall(phi, Phi) -> tuple[float, float]:
    """Johnson–Jackson roughness φ > 0 and hardness Φ ≥ 0 (Eqs. 29–32) as floats; :class:`InputError` otherwise."""
    phi, Phi = float(phi), float(Phi)
    if not (phi > 0.0 and math.isfinite(phi)):
        raise InputError(f"wall roughness phi = {phi!r} must be positive (the paper uses 0.20)")
    if not (Phi >= 0.0 and math.isfinite(Phi)):
        raise InputError(f"wall hardness Phi = {Phi!r} must be non-negative (the paper uses 0.24)")
    return phi, Phi
