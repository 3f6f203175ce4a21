"""Johnson–Jackson walls, Eqs. (29)–(32), as Robin conditions at the wall faces of the finite-volume mesh.

The printed discretisations (35)–(37) are garbled (docs/physics.md §5, E7–E11), so
nothing here transcribes them.  Each condition is imposed at the wall *face*:
the gradient between the boundary cell centre (distance h/2) and the face is
eliminated with the condition itself, which gives the face value and a flux
that is linear in the boundary-cell value (implicit part) plus a constant
(explicit part).  The coefficients depend on ν, θ at the wall and are
recomputed at every sweep (design.md: Robin conditions inside the sweep loop).  Every function takes
one wall face (scalars, the 1D hydro) or arrays of them (one per x-column, :mod:`shearstudy.theory.hydro2d`).

Both π/4 prefactors of Eqs. (29) and (32) are kept (they live in
:func:`shearstudy.theory.kinetic.jj_shear` / :func:`~shearstudy.theory.kinetic.jj_energy`);
the paper fitted φ = 0.20, Φ = 0.24 with its own (garbled) discrete form,
docs/physics.md §5.

Convention: ``n_out`` is the outward normal of the channel at the wall
(+1 at the top wall y = +Δ/2, −1 at the bottom), ``U_w`` the wall speed
(+1 top, −1 bottom); n = −n_out points into the gas, as in docs/physics.md §5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shearstudy.theory import kinetic


@dataclass
class ShearWall:
    """Momentum condition (29)–(30) at one wall face.

    ``c`` is the traction per unit slip (π/4)φνgθ^½; the x-momentum flux into
    the gas through the face is ``c (U_w − u_face)`` = ``c_eff (U_w − u_P)``.
    """

    c: float
    c_eff: float
    u_face: float
    flux_in: float  # x-momentum entering the gas through the wall (units ρ_pU²/4)
    f_exp: float = 0.0  # flux part independent of u_P beyond c_eff·U_w (from ``extra``)


def shear_wall(nu_w, theta_w, u_P, U_w, D_w, h, e, phi, extra=0.0) -> ShearWall:
    """Robin form of Eq. (29) at a wall face.

    At the top wall (docs/physics.md §5, E7): (η/2)θ^½ ∂_y u_x = (π/4)φνgθ^½ (1 − u_x).
    With the one-sided gradient (u_f − u_P)/(h/2) along the outward normal,
    D (u_f − u_P)·2/h = c (U_w − u_f), D = (η/2)θ^½ at the wall, so
    u_f = (2D u_P/h + c U_w)/(2D/h + c) and the flux into the gas is
    c_eff (U_w − u_P), c_eff = c (2D/h)/(2D/h + c).  The same algebra holds at
    the bottom wall with U_w = −1 (the outward normal flips both sides).
    ``extra`` is an additional traction into the gas (0 for Eq. 29; a
    manufactured solution's mismatch in the tests): then D(u_f − u_P)·2/h =
    c (U_w − u_f) + extra, and the flux gains extra·k/(k + c) (``f_exp``).
    """
    c = _num(kinetic.jj_shear(nu_w, theta_w, 1.0, e, phi))
    k = 2.0 * D_w / h
    u_f = (k * u_P + c * U_w + extra) / (k + c)
    c_eff = c * k / (k + c)
    return ShearWall(c=c, c_eff=c_eff, u_face=u_f, flux_in=c * (U_w - u_f) + extra, f_exp=extra * k / (k + c))


@dataclass
class EnergyWall:
    """Energy condition (31)–(32) at one wall face.

    Heat into the gas Q = A − B θ_f (slip heating minus wall loss), written as
    Q = ``q_exp`` − ``q_imp`` θ_P after eliminating θ_f.
    """

    A: float  # slip heating (π/4)φνgθ^½ u_sl²
    B: float  # wall loss per unit θ, (π/4)Φνgθ^½
    theta_face: float
    q_imp: float
    q_exp: float
    heat_in: float  # Q = A − Bθ_f, units ρ_pU³/8

    @property
    def loss(self) -> float:
        """Γ = (π/4)Φνgθ^{3/2} at the wall, Eq. (32)."""
        return self.B * self.theta_face


def energy_wall(nu_w, theta_w, theta_P, slip, K_w, L_w, h, e, phi, Phi, extra=0.0) -> EnergyWall:
    """Robin form of Eq. (31) at a wall face.

    −n·q = jj_energy (docs/physics.md §5, E8–E11): at the top wall
    κθ^½ ∂_yθ + λθ^{3/2} ∂_yν = (π/4)νgθ^½[φ u_sl² − Φθ].  With the one-sided
    gradient along the outward normal, K (θ_f − θ_P) + L = A − B θ_f, where
    K = κθ^½/(h/2), ``L_w`` = λθ^{3/2} ∂_nν (already a flux; 0 without λ),
    A = (π/4)φνgθ^½ u_sl², B = (π/4)Φνgθ^½ (θ^½ from the previous sweep), so
    θ_f = (A − L + K θ_P)/(K + B) and Q = A − Bθ_f = [A K + B L − B K θ_P]/(K + B).
    ``extra`` is an additional heat flux into the gas (0 for Eq. 31; a manufactured
    solution's mismatch in the tests), added to A.
    """
    A = _num(kinetic.jj_energy(nu_w, theta_w, slip, e, phi, 0.0)) + extra
    B = _num(-kinetic.jj_energy(nu_w, theta_w, 0.0, e, phi, Phi) / theta_w)
    K = 2.0 * K_w / h
    theta_f = (A - L_w + K * theta_P) / (K + B)
    q_imp = B * K / (K + B)
    q_exp = (A * K + B * L_w) / (K + B)
    return EnergyWall(A=A, B=B, theta_face=theta_f, q_imp=q_imp, q_exp=q_exp, heat_in=A - B * theta_f)


def extrapolate_face(inner, boundary, lo, hi):
    """Second-order value at a wall face from the two cells next to it: (3ψ_P − ψ_{P−1})/2, kept in [lo, hi]."""
    return _num(np.clip(1.5 * boundary - 0.5 * inner, lo, hi))


def _num(x):
    """A float for a scalar, a float array otherwise: the conditions hold one wall face (1D) or a row of them
    (the 2D hydro, one per column)."""
    return float(x) if np.ndim(x) == 0 else np.asarray(x, float)
