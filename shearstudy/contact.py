"""The contact law of Eqs. (3)–(4) in plain numbers: constants, LAMMPS parameters, restitution, contact time.

Nothing here runs LAMMPS; ``shearstudy.dem.collide`` measures what this module predicts.

The law (Saitoh & Hayakawa 2007, Eqs. 3–4) for a pair with relative normal overlap Δ and rate v_n,

    F_n = m k_n Δ − m η_n v_n,   h_t = −m k_t w_t − m η_t c_t   (Coulomb cap μ|F_n|),

is LAMMPS's ``gran/hooke/history`` F_n = K_n δ − m_eff γ_n v_n, F_t = −(K_t ξ + m_eff γ_t v_t) with
m_eff = m_i m_j/(m_i + m_j).  Wall disks are given the mobile mass and moved (not frozen), so every
pair has m_eff = m/2 and K_n = m k_n, K_t = m k_t, γ_n = 2η_n, γ_t = 2η_t (docs/physics.md, "Contact law").

Binary collisions (docs/physics.md, "Contact law"): with the kinematic reduced mass m_red (m/2 for two
disks, m against a wall disk, which is moved and so kinematically infinitely heavy) the normal motion is
δ̈ + 2a δ̇ + ω₀² δ = 0, 2a = m_eff γ_n/m_red, ω₀² = K_n/m_red, so t_c = π/√(ω₀² − a²) and ē = exp(−a t_c).
For two disks this is ē = exp(−π η_n/√(2k_n − η_n²)) ≈ 0.885 for the paper's k_n = 3000, η_n = 3, not its
stated 0.85.  The tangential oscillator while sticking, m_t ẅ + m_eff γ_t ẇ + K_t w = 0 with
m_t = m_red/A and Walton's A = 1 + mσ²/(4I) (= 3 for disks, I = mσ²/8), gives β₀ of Appendix (A2)–(A4)
with A restored; sliding gives Walton's β = −1 + μ(1+ē)A cot γ (Eq. 7).

Units: the scene's (k in (U₀/σ)², η in U₀/σ, with U₀ = 1 the LAMMPS velocity unit); times here are in
LAMMPS time units σ/U₀ (:mod:`shearstudy.units` converts them to 2σ/U).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from shearstudy.errors import InputError

PAIRS = ("pp", "pw")  # particle–particle, particle–wall disk


def check_pair(pair: str) -> None:
    if pair not in PAIRS:
        raise InputError(f"pair = {pair!r}: must be 'pp' (two disks) or 'pw' (disk against a wall disk)")


@dataclass(frozen=True)
class LammpsParams:
    """``gran/hooke(/history)`` parameters (LAMMPS units).  ``wall_mu`` is μ of mobile–wall pairs."""

    Kn: float
    Kt: float
    gamma_n: float
    gamma_t: float
    mu: float
    history: bool
    wall_mu: float

    @property
    def wall_frictionless(self) -> bool:
        """Mobile–wall contacts have their own μ = 0 (``walls.friction = false``)."""
        return self.history and self.wall_mu != self.mu


@dataclass(frozen=True)
class PairMasses:
    """Masses and radii that set a binary contact (LAMMPS units)."""

    m_red: float  # kinematic reduced mass of the relative normal motion
    m_eff: float  # LAMMPS's m_i m_j/(m_i + m_j): multiplies γ_n and γ_t
    m_t: float  # effective mass of the tangential contact-point motion (rotation included)
    A: float  # Walton's A = m_red/m_t = 1 + mσ²/(4I)
    r_a: float  # radius of the mobile disk
    r_b: float  # radius of the partner (disk or wall disk)


@dataclass(frozen=True)
class ContactLaw:
    """Eqs. (3)–(4) for one scene: constants (scene units), masses and sizes (σ, m)."""

    kn: float
    kt: float
    eta_n: float
    eta_t: float
    mu: float
    tangential: bool = True
    mass: float = 1.0
    diameter: float = 1.0
    wall_diameter: float = 1.0
    wall_friction: bool = True

    def with_eta_n(self, eta_n: float) -> "ContactLaw":
        return replace(self, eta_n=float(eta_n))

    @property
    def lammps(self) -> LammpsParams:
        """K = m k, γ = 2η (m_eff = m/2 for every pair; module docstring)."""
        m = self.mass
        return LammpsParams(Kn=m * self.kn, Kt=m * self.kt, gamma_n=2 * self.eta_n, gamma_t=2 * self.eta_t,
                            mu=self.mu, history=self.tangential, wall_mu=self.mu if self.wall_friction else 0.0)

    @property
    def mu_effective(self) -> float:
        """μ that acts (0 when tangential forces are off)."""
        return self.mu if self.tangential else 0.0

    def masses(self, pair: str = "pp") -> PairMasses:
        """m_red, m_eff, m_t and A for two mobile disks (``pp``) or a disk against a wall disk (``pw``).

        Disk inertia I = mσ²/8 (Eq. 6).  A wall disk has the mobile mass (m_eff = m/2) but is moved, not
        integrated: kinematically infinitely heavy, and it does not spin.  Without tangential forces
        disks do not spin and A = 1.
        """
        check_pair(pair)
        m, d = self.mass, self.diameter
        inertia = m * d * d / 8
        spin = (d / 2) ** 2 / inertia if self.tangential else 0.0  # r²/I per spinning disk
        if pair == "pp":
            m_red, inv_t, r_b = m / 2, 2 / m + 2 * spin, d / 2
        else:
            m_red, inv_t, r_b = m, 1 / m + spin, self.wall_diameter / 2
        m_t = 1 / inv_t
        return PairMasses(m_red=m_red, m_eff=m / 2, m_t=m_t, A=m_red / m_t, r_a=d / 2, r_b=r_b)

    def normal_rates(self, pair: str = "pp") -> tuple[float, float]:
        """(a, ω₀²) of δ̈ + 2a δ̇ + ω₀² δ = 0 for the pair under LAMMPS's force law (LAMMPS units)."""
        law, pm = self.lammps, self.masses(pair)
        return pm.m_eff * law.gamma_n / (2 * pm.m_red), law.Kn / pm.m_red

    def contact_time(self, pair: str = "pp") -> float:
        """Continuous-time contact duration t_c = π/√(ω₀² − a²), LAMMPS time units (NaN if overdamped)."""
        a, w2 = self.normal_rates(pair)
        return math.pi / math.sqrt(w2 - a * a) if w2 > a * a else float("nan")

    def e_closed_form(self, pair: str = "pp") -> float:
        """Continuous-time normal restitution ē = exp(−a t_c) of the linear spring–dashpot (0 if overdamped)."""
        a, _ = self.normal_rates(pair)
        tc = self.contact_time(pair)
        return math.exp(-a * tc) if math.isfinite(tc) else 0.0

    def e_verlet(self, phase, dt: float, pair: str = "pp"):
        """ē of LAMMPS's integrator for a collision whose first overlapping step has δ = phase·g_n·δt.

        Exact for a head-on collision (the map is linear, so the speed drops out); ``dt`` in LAMMPS
        units.  Returns (ē, steps in contact), vectorised over ``phase``.
        """
        a, w2 = self.normal_rates(pair)
        return verlet_normal(2 * a, w2, dt, phase)

    def e_verlet_mean(self, dt: float, pair: str = "pp", n_phase: int = 256) -> float:
        """Phase-averaged ē of LAMMPS's velocity Verlet at step ``dt`` (what many collisions average to)."""
        a, w2 = self.normal_rates(pair)
        return verlet_restitution(2 * a, w2, dt, n_phase)

    def beta0(self, pair: str = "pp") -> float:
        """Walton's sticking β₀ for LAMMPS's tangential law: Appendix (A2)–(A4) with A restored.

        β₀ = −ẇ(t_c)/ẇ(0) for m_t ẅ + m_eff γ_t ẇ + K_t w = 0 over the normal contact time t_c.
        """
        law, pm = self.lammps, self.masses(pair)
        b = pm.m_eff * law.gamma_t / (2 * pm.m_t)
        om2 = law.Kt / pm.m_t - b * b
        tc = self.contact_time(pair)
        if om2 <= 0 or not math.isfinite(tc):
            raise InputError("beta0: the tangential oscillator is overdamped (k_t too small for eta_t)")
        om = math.sqrt(om2)
        return math.exp(-b * tc) * (b / om * math.sin(om * tc) - math.cos(om * tc))


# -- the normal contact as functions of k_n, η_n ------------------------------------------------------
def e_pp(kn: float, eta_n: float) -> float:
    """Particle–particle ē = exp(−π η_n/√(2k_n − η_n²)) (0 if overdamped)."""
    disc = 2 * kn - eta_n**2
    return math.exp(-math.pi * eta_n / math.sqrt(disc)) if disc > 0 else 0.0


def contact_time_pp(kn: float, eta_n: float) -> float:
    """Particle–particle contact duration t_c = π/√(2k_n − η_n²), LAMMPS time units (NaN if overdamped)."""
    disc = 2 * kn - eta_n**2
    return math.pi / math.sqrt(disc) if disc > 0 else float("nan")


def eta_n_for_e(kn: float, target_e: float) -> float:
    """η_n whose closed-form particle–particle ē equals ``target_e``: η_n = a√(2k_n/(1+a²)), a = −ln ē/π."""
    a = -math.log(target_e) / math.pi
    return a * math.sqrt(2 * kn / (1 + a * a))


#: the most time steps per contact the measured calibration (``contact.calibrate = "measured"``) steps through
MAX_VERLET_STEPS = 1000


def verlet_normal(a2: float, w2: float, dt: float, phase):
    """LAMMPS's velocity Verlet through one normal contact, vectorised over ``phase`` ∈ (0, 1].

    Relative approach speed 1; the first step with overlap has δ = phase·dt.  Each step the force
    −ω₀²δ − 2a u uses the half-step rate u (LAMMPS computes forces between the two half kicks), the two
    half kicks make one full kick, then δ advances.  Returns (ē, steps with overlap).
    """
    s = np.atleast_1d(np.asarray(phase, dtype=float))
    d, u = s * dt, np.ones_like(s)
    n = np.zeros(s.shape, dtype=int)
    active = d > 0
    disc = w2 - a2 * a2 / 4
    max_steps = int(20 * math.pi / math.sqrt(disc) / dt) + 10 if disc > 0 else 100000
    for _ in range(max_steps):
        if not active.any():
            break
        u = np.where(active, u - dt * (w2 * d + a2 * u), u)
        d = np.where(active, d + dt * u, d)
        n += active
        active &= d > 0
    return -u, n


def verlet_restitution(a2: float, w2: float, dt: float, n_phase: int = 256) -> float:
    """Phase-averaged ē of velocity Verlet for δ̈ + a2 δ̇ + w2 δ = 0 (what many LAMMPS collisions average to)."""
    e, _ = verlet_normal(a2, w2, dt, (np.arange(n_phase) + 0.5) / n_phase)
    return float(e.mean())


@lru_cache(maxsize=64)
def eta_n_for_verlet_e(kn: float, target_e: float, dt: float) -> float:
    """η_n whose particle–particle ē measured in LAMMPS at step ``dt`` (LAMMPS units) equals ``target_e``.

    For two disks a2 = 2η_n and w2 = 2k_n (m_eff = m_red = m/2, γ_n = 2η_n); the measured ē is the phase
    average of the exact integrator map (checked against LAMMPS collisions in the tests).
    """
    # imported here: scipy.optimize takes about half a second to import, which every worker process and every
    # command that reads a scene would pay at start-up, and only a scene with contact.target_e needs it
    from scipy.optimize import brentq

    closed = eta_n_for_e(kn, target_e)  # the continuous-time solution: a close bracket
    steps = contact_time_pp(kn, closed) / dt
    if not steps <= MAX_VERLET_STEPS:  # each trial steps through a contact: finer steps took minutes
        raise InputError(f"the measured calibration steps through {steps:.3g} time steps per contact, at most "
                         f"{MAX_VERLET_STEPS} (where it approaches the closed form: use contact.calibrate = "
                         "'closed-form')")
    lo, hi = 0.5 * closed, min(2.0 * closed, 0.9 * math.sqrt(2 * kn))
    e_lo, e_hi = verlet_restitution(2 * lo, 2 * kn, dt), verlet_restitution(2 * hi, 2 * kn, dt)
    if not e_hi <= target_e <= e_lo:
        raise InputError(f"LAMMPS's integrator at this time step gives ē from {e_hi:.4g} to {e_lo:.4g} for η_n in "
                         f"[{lo:.4g}, {hi:.4g}] (underdamped): no η_n gives ē = {target_e:g}")
    return float(brentq(lambda eta: verlet_restitution(2 * eta, 2 * kn, dt) - target_e, lo, hi, xtol=1e-12))


# -- tangential restitution (Eq. 7) ----------------------------------------------------------------------
def cot_gamma_c(beta0: float, ebar: float, mu: float, A: float = 3.0) -> float:
    """Critical angle of Eq. (7): cot γ_c = (1+β₀)/[μ(1+ē)A] (docs/physics.md; the printed form lacks A)."""
    return (1 + beta0) / (mu * (1 + ebar) * A) if mu > 0 else float("inf")


def beta_walton(gamma_deg, ebar: float, beta0: float, mu: float, A: float = 3.0):
    """Walton's β(γ), Eq. (7): −1 + μ(1+ē)A cot γ when sliding (γ ≥ γ_c), β₀ when sticking (γ ≤ γ_c)."""
    g = np.radians(np.asarray(gamma_deg, dtype=float))
    with np.errstate(divide="ignore"):
        cot = np.cos(g) / np.sin(g)
    return np.minimum(-1.0 + mu * (1 + ebar) * A * cot, beta0)


# -- what the kinetic theory takes from the contact law -----------------------------------------------------
def renormalised_e(ebar, mu):
    """Eq. (12) (Yoon & Jenkins): e ≈ ē − μ + 2μ²(1+ē), the restitution with tangential friction μ absorbed.

    ē = 0.85, μ = 0.2 give e = 0.798 (the paper's rotational case).
    """
    return ebar - mu + 2.0 * mu * mu * (1.0 + ebar)


def theory_restitution(law: ContactLaw) -> dict:
    """The e a run's kinetic theory uses: closed-form particle–particle ē, renormalised by Eq. (12) when
    the disks have friction; JSON-ready (``e``, ``ebar``, ``mu``, ``how``)."""
    ebar = law.e_closed_form("pp")
    mu = law.mu_effective
    e = renormalised_e(ebar, mu) if mu > 0 else ebar
    how = "closed-form ebar, Eq. (12) with mu" if mu > 0 else "closed-form ebar"
    return {"e": float(e), "ebar": float(ebar), "mu": float(mu), "how": how}
