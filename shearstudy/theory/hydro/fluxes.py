"""The face fluxes of the hydrodynamic equations, shared by the 1D (:mod:`.equations`) and 2D
(:mod:`shearstudy.theory.hydro2d`) finite-volume assemblies.

Eqs. (21)–(22) in two dimensions (docs/physics.md §1 and §11): with D̂ the traceless symmetric rate,

    P_ij = [pθ − ξθ^½ ∇·u] δ_ij − η θ^½ D̂_ij,    q = −κ θ^½ ∇θ − λ θ^{3/2} ∇ν.

Through a face of unit normal n (x or y) with tangent t, the viscous traction is

    P_nt = −(η/2) θ^½ (∂_n u_t + ∂_t u_n),
    P_nn − pθ = −(ξ + η/2) θ^½ ∂_n u_n − (ξ − η/2) θ^½ ∂_t u_t,

so that with ∂_x = 0 and n = y these are the 1D P_xy and P_yy − pθ of docs/physics.md §1.  The
coefficients are evaluated once per face by :func:`transport` through the 1D flux functions of
:mod:`shearstudy.theory.kinetic` with unit gradients (the same calls the 1D hydro always made), and
every flux and the viscous heating are built from them here, so 1D and 2D share one set.

Units: the paper's (Eqs. 19–20): stresses ρ_pU²/4, heat flux ρ_pU³/8, gradients per σ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shearstudy.theory import kinetic


@dataclass
class Transport:
    """Face transport coefficients (arrays shaped like the face values; units ρ_pU²/4 per unit rate, or ρ_pU³/8).

    ``shear`` = (η/2)θ^½, ``normal`` = (ξ + η/2)θ^½ (or (η/2)θ^½ without bulk viscosity, Eq. 41 corrected,
    docs/physics.md §2), ``cross`` = ``normal`` − 2 ``shear`` (the coefficient of the tangential divergence in
    P_nn: (ξ − η/2)θ^½), ``conduction`` = κθ^½, ``dufour`` = λθ^{3/2} (0 without λ, E12).
    """

    shear: np.ndarray
    normal: np.ndarray
    conduction: np.ndarray
    dufour: np.ndarray

    @property
    def cross(self):
        return self.normal - 2.0 * self.shear


def transport(nu, theta, e, coeffs, model) -> Transport:
    """The coefficients of Eqs. (21)–(22) at faces with values ``nu``, ``theta`` (``coeffs`` the closure's at ``nu``).

    Evaluated as the fluxes of :mod:`shearstudy.theory.kinetic` with unit gradients: (η/2)θ^½ = −P_xy(∂u = 1),
    (ξ + η/2)θ^½ = P_yy(∂u = 0) − P_yy(∂u = 1), κθ^½ = −q_y(∂θ = 1, ∂ν = 0), λθ^{3/2} = −q_y(∂θ = 0, ∂ν = 1).
    ``model`` is a :class:`~.equations.Model` (which terms are kept).
    """
    shear = -kinetic.P_xy(nu, theta, 1.0, e, coeffs=coeffs)
    if model.bulk_viscosity:
        normal = kinetic.P_yy(nu, theta, 0.0, e, coeffs=coeffs) - kinetic.P_yy(nu, theta, 1.0, e, coeffs=coeffs)
    else:
        normal = shear
    conduction = -kinetic.q_y(nu, theta, 1.0, 0.0, e, with_lambda=False, coeffs=coeffs)
    if model.with_lambda:
        dufour = -kinetic.q_y(nu, theta, 0.0, 1.0, e, with_lambda=True, coeffs=coeffs)
    else:
        dufour = np.zeros_like(np.asarray(nu, float))
    return Transport(shear=shear, normal=normal, conduction=conduction, dufour=dufour)


def traction(tr: Transport, dn_un, dn_ut, dt_un, dt_ut):
    """Viscous traction (P_nt, P_nn − pθ) through a face (Eq. 21, module docstring), units ρ_pU²/4.

    ``dn_un`` = ∂_n u_n, ``dn_ut`` = ∂_n u_t, ``dt_un`` = ∂_t u_n, ``dt_ut`` = ∂_t u_t at the face.
    """
    return -tr.shear * (dn_ut + dt_un), -tr.normal * dn_un - tr.cross * dt_ut


def heat_flux(tr: Transport, dn_theta, dn_nu):
    """Normal heat flux q_n = −κθ^½ ∂_nθ − λθ^{3/2} ∂_nν through a face (Eq. 22), units ρ_pU³/8."""
    return -tr.conduction * dn_theta - tr.dufour * dn_nu


def heating(tr: Transport, dn_un, dn_ut, dt_un, dt_ut):
    """The part of the viscous heating −P^visc : ∇u carried by a face's traction, −P_nt ∂_n u_t − (P_nn − pθ) ∂_n u_n
    (units ρ_pU³/(8σ)).

    Summed over the x and y faces of a cell it is the whole −P^visc : ∇u (the four products of Eq. 27);
    with ∂_t = 0 it is the 1D (η/2)θ^½(∂_y u_x)² + (ξ + η/2)θ^½(∂_y u_y)² of docs/physics.md §1.
    """
    return tr.shear * (dn_ut * (dn_ut + dt_un)) + tr.normal * (dn_un * dn_un) + tr.cross * (dt_ut * dn_un)
