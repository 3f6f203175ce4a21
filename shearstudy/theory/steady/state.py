"""The steady state across the whole channel: :class:`SteadyState` and the mirroring of half-channel solutions.

The solvers work on 0 ≤ y ≤ Δ/2; by symmetry ν, θ are even and u_x is odd in y, so a
half-channel solution is mirrored onto −Δ/2 ≤ y ≤ Δ/2 here.  Units: y in σ, u_x in U/2,
θ in U²/8, stresses in ρ_pU²/4, heat flux in ρ_pU³/8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shearstudy.checks import number
from shearstudy.profiles import MAX_SLABS


def _mirror(half_values, parity):
    """Values on 0 ≤ y ≤ Δ/2 (y[0] = 0) extended to −Δ/2 ≤ y ≤ Δ/2: parity +1 even, −1 odd."""
    v = np.asarray(half_values, float)
    return np.concatenate([parity * v[:0:-1], v])


def _mirror_running(c, parity):
    """∫_{−Δ/2}^{y} f dy over the whole channel from c = ∫₀^{y} f dy on the half (f even: parity +1, odd: −1)."""
    end = c[-1]
    if parity > 0:
        return np.concatenate([end - c[:0:-1], end + c])
    return np.concatenate([c[:0:-1] - end, c - end])


def _running_from_bottom(y, f):
    """∫_{−Δ/2}^{y} f dy at the nodes y (trapezoid)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(y))])


@dataclass
class SteadyState:
    """A steady profile across the channel −Δ/2 ≤ y ≤ Δ/2 (units as in the module docstring).

    ``y``, ``nu``, ``theta``, ``ux`` are arrays on the solver's nodes (not
    uniform; ν, θ even and u_x odd in y).  ``p`` = P_yy and ``tau`` = P_xy
    (ρ_pU²/4), ``eps`` = (τ/p)², ``nu0``/``theta0`` at y = 0,
    ``nu_wall``/``theta_wall``/``ux_wall`` at y = +Δ/2, ``q_wall`` the heat flux
    q_y at y = +Δ/2 (ρ_pU³/8; negative when heat flows from the wall into the gas),
    ``dissipation`` = ∫₀^{Δ/2} χ dy (ρ_pU³/8); ``closure`` the constitutive relations (docs/closures.md).
    """

    y: np.ndarray
    nu: np.ndarray
    theta: np.ndarray
    ux: np.ndarray
    e: float
    p: float
    tau: float
    eps: float
    nubar: float
    height: float
    nu0: float
    nu_wall: float
    theta0: float
    theta_wall: float
    ux_wall: float
    q_wall: float = float("nan")
    dissipation: float = float("nan")
    centre: str = ""
    with_lambda: bool = True
    cooling: float = 1.0
    method: str = "quadrature"
    closure: str = "paper"
    phi: float | None = None
    Phi: float | None = None
    running: dict | None = field(default=None, repr=False)  # ∫_{−Δ/2}^{y} of nu, nu*theta, nu*ux at y

    def running_integrals(self) -> dict:
        """∫_{−Δ/2}^{y} ν dy, ∫ νθ dy, ∫ ν u_x dy at the nodes (the solver's, else trapezoid)."""
        if self.running is not None:
            return self.running
        return {"nu": _running_from_bottom(self.y, self.nu),
                "nu_theta": _running_from_bottom(self.y, self.nu * self.theta),
                "nu_ux": _running_from_bottom(self.y, self.nu * self.ux)}

    def slab_averages(self, edges) -> dict:
        """Averages over the slabs between ``edges`` (units σ, within ±Δ/2): dict of arrays nu, theta, ux.

        ν is the slab's mean area fraction; θ and u_x are ν-weighted (per
        particle) averages, which is what the DEM slab profiles measure.
        """
        edges = np.asarray(edges, float)
        run = {k: np.diff(np.interp(edges, self.y, v)) for k, v in self.running_integrals().items()}
        return {"nu": run["nu"] / np.diff(edges), "theta": run["nu_theta"] / run["nu"], "ux": run["nu_ux"] / run["nu"]}

    def to_profiles(self, h: float = 1.0):
        """Slab averages (:meth:`slab_averages`) on round(Δ/h) equal slabs as a one-window
        :class:`~shearstudy.profiles.Profiles` with ``meta["source"] == "steady"``."""
        from shearstudy.profiles import Profiles

        h = number(h, "slab width", self.height / MAX_SLABS, units=f"sigma; at most {MAX_SLABS} slabs")
        n = max(1, int(round(self.height / h)))
        edges = np.linspace(-0.5 * self.height, 0.5 * self.height, n + 1)
        avg = self.slab_averages(edges)
        meta = {"source": "steady", "method": self.method, "e": self.e, "p": self.p, "tau": self.tau,
                "eps": self.eps, "nubar": self.nubar, "height": self.height, "centre": self.centre,
                "with_lambda": self.with_lambda, "cooling": self.cooling, "phi": self.phi, "Phi": self.Phi,
                "closure": self.closure}
        return Profiles(y_edges=edges, t_start=[0.0], t_end=[0.0], nu=avg["nu"], ux=avg["ux"], uy=np.zeros(n),
                        theta=avg["theta"], meta=meta)

    def energy_budget(self) -> dict:
        """Steady energy balance over the upper half channel (docs/physics.md §4), units ρ_pU³/8.

        ``heating`` = ∫₀^{Δ/2} (−τ du_x/dy) dy = −τ u_x(Δ/2); ``wall_heat_in`` = −q_y(Δ/2);
        ``dissipation`` = ∫₀^{Δ/2} χ dy; ``residual`` = heating + wall_heat_in − dissipation (0 in a steady state).
        """
        heating = -self.tau * self.ux_wall
        out = {"heating": heating, "wall_heat_in": -self.q_wall, "dissipation": self.dissipation}
        out["residual"] = heating - self.q_wall - self.dissipation
        return out

    def summary(self) -> dict:
        """Scalars of the state (JSON-friendly)."""
        keys = ("e", "p", "tau", "eps", "nubar", "height", "nu0", "nu_wall", "theta0", "theta_wall", "ux_wall",
                "q_wall", "dissipation", "centre", "with_lambda", "cooling", "method", "phi", "Phi", "closure")
        return {k: getattr(self, k) for k in keys}


def _state_from_profile(quad, prof: dict, centre: str, p: float, tau: float, nubar: float) -> SteadyState:
    """θ and u_x from p and τ via Eqs. (48)–(49) (θ = p/α, E14; du_x/dy = −2τ/(ηθ^½)), u_x(0) = 0."""
    e = quad.e
    y, nu = prof["y"], prof["nu"]
    theta = p / quad.coefficients(nu).p
    ux = -2.0 * tau / math.sqrt(p) * prof["shear"]
    L = quad.L
    ux_scale = -2.0 * tau / math.sqrt(p)
    running = {"nu": _mirror_running(prof["mass"], 1),
               "nu_theta": p * _mirror_running(prof["inv_alpha"], 1),
               "nu_ux": ux_scale * _mirror_running(prof["nu_shear"], -1)}
    return SteadyState(
        y=_mirror(y, -1), nu=_mirror(nu, 1), theta=_mirror(theta, 1), ux=_mirror(ux, -1),
        e=e, p=p, tau=tau, eps=quad.eps, nubar=nubar, height=2.0 * L,
        nu0=float(nu[0]), nu_wall=float(nu[-1]), theta0=float(theta[0]), theta_wall=float(theta[-1]),
        ux_wall=float(ux[-1]), q_wall=p**1.5 * prof["w_wall"], dissipation=p**1.5 * prof["loss"][-1],
        centre=centre, with_lambda=quad.with_lambda, cooling=quad.cooling, running=running,
        closure=quad.closure.name)
