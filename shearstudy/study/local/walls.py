"""The Johnson–Jackson wall constants measured at the DEM's walls (:mod:`shearstudy.study.local`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np
from scipy.stats import chi2 as _chi2_dist

from shearstudy.study.local.slabs import _QUARTER_PI, CONSTANT_P, N_BATCHES, propagate
from shearstudy.study.local.steady import SteadyRun, _steady_list
from shearstudy.theory import kinetic


# -- 3. wall laws -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WallPoint:
    """The Johnson–Jackson constants measured at one wall of one seed (docs/physics.md §5, Eqs. 29–32).

    "At the wall" means the slab next to the wall crest (centre h/2 inside it): its ν, θ, u_x and q_y stand for
    the gas at the wall; the wall stress τ is the one the gas exerts on that wall (wall forces), equal to P_xy
    there by the momentum balance.  s = +1 at the top wall (n = −y into the gas), −1 at the bottom.

    ``slip`` = s(u_w − u_x) [U/2] (|u_sl|, Eq. 29); ``omega`` = νgθ^½ (Eq. 30) [1];
    ``phi`` = −τ/((π/4) Ω slip) (Eq. 29); ``gamma`` [ρ_pU³/8] the measured mobile–wall loss per wall and unit
    length (``SteadyRun.gamma_wall``, the two-wall mean) and ``Phi`` = Γ/((π/4) Ω θ) (Eq. 32);
    ``Phi_q`` from the energy condition (Eq. 31) with the measured heat flux, Γ_q = s q_y − slip τ;
    ``Phi_balance`` from the global balance, Γ_bal = ½(wall power − dE/dt − ∫χ dy);
    ``jj_residual`` [ρ_pU³/8] = −s q_y + slip τ + Γ (zero if Eq. 31 holds with the measured Γ).  Each with
    ``*_err``.  ``case``, ``seed``, ``wall`` ("top"/"bottom") identify it.

    At the crest itself energy conservation makes Eq. (31) exact, q_y = τ(u_w − u_x,crest) + sΓ
    (:func:`heat_flux_check` uses it); evaluated with the slab's u_x and q_y instead, the residual also holds
    the half slab between its centre and the crest (its viscous heating τ Δu_x and loss χh/2).
    """

    case: str
    seed: int
    wall: str
    u_w: float
    nu: float
    nu_err: float
    theta: float
    theta_err: float
    slip: float
    slip_err: float
    omega: float
    omega_err: float
    tau: float
    tau_err: float
    qy: float
    qy_err: float
    phi: float
    phi_err: float
    gamma: float
    gamma_err: float
    Phi: float
    Phi_err: float
    Phi_q: float
    Phi_q_err: float
    Phi_balance: float
    Phi_balance_err: float
    jj_residual: float
    jj_residual_err: float


@dataclass(frozen=True)
class Constancy:
    """Whether one value describes a set of measurements: weighted mean ± error, χ² of the scatter about it with
    ``dof`` = n − 1, its p-value and ``constant`` = p ≥ :data:`CONSTANT_P` (None if n < 2)."""

    quantity: str
    group: str
    n: int
    mean: float
    mean_err: float
    chi2: float
    dof: int
    p_value: float
    constant: bool | None


def constancy(values, errors, quantity: str = "", group: str = "") -> Constancy:
    """:class:`Constancy` of the finite ``values`` with positive finite ``errors``."""
    v, e = np.asarray(values, float).ravel(), np.asarray(errors, float).ravel()
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    v, e = v[ok], e[ok]
    n = int(v.size)
    nan = float("nan")
    if n == 0:
        return Constancy(quantity, group, 0, nan, nan, nan, 0, nan, None)
    w = 1.0 / e**2
    mean = float(np.sum(w * v) / np.sum(w))
    err = float(1.0 / math.sqrt(np.sum(w)))
    if n < 2:
        return Constancy(quantity, group, 1, mean, err, 0.0, 0, nan, None)
    c2 = float(np.sum(w * (v - mean) ** 2))
    p = float(_chi2_dist.sf(c2, n - 1))
    return Constancy(quantity, group, n, mean, err, c2, n - 1, p, p >= CONSTANT_P)


@dataclass(frozen=True)
class WallLaws:
    """The measured wall constants of every case, seed and wall (:class:`WallPoint`) and whether a constant
    describes them: ``constancy[(quantity, group)]`` a :class:`Constancy` for quantity ``phi``, ``Phi``
    (direct loss), ``Phi_q`` (heat flux) and ``jj_residual`` (expected 0 rather than constant) over each case
    and over ``"all"``."""

    points: tuple
    constancy: dict

    @property
    def cases(self) -> tuple:
        return tuple(dict.fromkeys(p.case for p in self.points))

    def values(self, name: str, case: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The ``name`` (a :class:`WallPoint` field) of every point of ``case`` (None: all) and its errors."""
        pts = [p for p in self.points if case is None or p.case == case]
        return (np.array([getattr(p, name) for p in pts], float),
                np.array([getattr(p, name + "_err") for p in pts], float))

    def describes_all(self) -> bool | None:
        """True if one φ and one (direct) Φ fit every wall of every seed and case within errors."""
        a, b = self.constancy[("phi", "all")].constant, self.constancy[("Phi", "all")].constant
        return None if a is None or b is None else bool(a and b)

    def table(self) -> str:
        """Markdown: every wall point, then the constancy tests."""
        rows = ["| case | seed | wall | slip [U/2] | τ [ρ_pU²/4] | φ [1] | Φ (direct) [1] | Φ (q_y) [1] | "
                "JJ residual [ρ_pU³/8] |", "|" + "---|" * 9]
        for p in self.points:
            rows.append(f"| {p.case} | {p.seed} | {p.wall} | {p.slip:.3g} ± {p.slip_err:.2g} | {p.tau:.3g} ± "
                        f"{p.tau_err:.2g} | {p.phi:.3g} ± {p.phi_err:.2g} | {_fmt(p.Phi, p.Phi_err)} | "
                        f"{_fmt(p.Phi_q, p.Phi_q_err)} | {_fmt(p.jj_residual, p.jj_residual_err)} |")
        rows += ["", "| quantity | group | n | weighted mean | χ²/dof | p | one value fits |", "|" + "---|" * 7]
        for (q, g), c in self.constancy.items():
            fits = "—" if c.constant is None else ("yes" if c.constant else "no")
            chi = f"{c.chi2:.3g}/{c.dof}" if c.dof else "—"
            pv = f"{c.p_value:.2g}" if np.isfinite(c.p_value) else "—"
            rows.append(f"| {q} | {g} | {c.n} | {_fmt(c.mean, c.mean_err)} | {chi} | {pv} | {fits} |")
        return "\n".join(rows)


def _fmt(v: float, e: float) -> str:
    return "missing" if not np.isfinite(v) else (f"{v:.3g} ± {e:.2g}" if np.isfinite(e) else f"{v:.3g}")


def _wall_point(r: SteadyRun, wall: str) -> WallPoint:
    top = wall == "top"
    k, s = (-1, 1.0) if top else (0, -1.0)
    u_w = r.u_top if top else r.u_bot
    tau, tau_err = (r.tau_top, r.tau_top_err) if top else (r.tau_bot, r.tau_bot_err)
    chi_tot, chi_tot_err = r.bulk_loss
    gamma_bal = 0.5 * (r.wall_power - r.dEdt - chi_tot)
    gamma_bal_err = 0.5 * math.sqrt(r.wall_power_err**2 + r.dEdt_err**2 + chi_tot_err**2)
    vals = {"nu": r.nu[k], "theta": r.theta[k], "ux": r.ux[k], "tau": tau, "qy": r.qy[k], "gamma": r.gamma_wall,
            "gbal": gamma_bal}
    errs = {"nu": r.nu_err[k], "theta": r.theta_err[k], "ux": r.ux_err[k], "tau": tau_err, "qy": r.qy_err[k],
            "gamma": r.gamma_wall_err, "gbal": gamma_bal_err}

    def omega(nu, theta, **_):  # Eq. (30): Ω = ν g θ^½ (ν g = ν²g/ν, g of Eq. 24)
        return kinetic.nu2g(nu, r.e) / nu * np.sqrt(theta)

    def slip(ux, **_):  # |u_sl| = s(u_w − u_x) at the wall slab
        return s * (u_w - ux)

    fns = {
        "slip": lambda **v: slip(**v),
        "omega": lambda **v: omega(**v),
        # Eq. (29): −n·P·t = (π/4) φ Ω |u_sl|, with −n·P·t = −τ at either wall
        "phi": lambda **v: -v["tau"] / (_QUARTER_PI * omega(**v) * slip(**v)),
        # Eq. (32): Γ = (π/4) Φ Ω θ
        "Phi": lambda **v: v["gamma"] / (_QUARTER_PI * omega(**v) * v["theta"]),
        # Eq. (31): n·q = −u_sl·P·n − Γ, i.e. −s q_y = −slip τ − Γ, solved for Γ
        "Phi_q": lambda **v: (s * v["qy"] - slip(**v) * v["tau"]) / (_QUARTER_PI * omega(**v) * v["theta"]),
        "Phi_balance": lambda **v: v["gbal"] / (_QUARTER_PI * omega(**v) * v["theta"]),
        "jj_residual": lambda **v: -s * v["qy"] + slip(**v) * v["tau"] + v["gamma"],
    }
    out = {}
    for name, fn in fns.items():
        with np.errstate(invalid="ignore", divide="ignore"):
            val, err = propagate(fn, vals, errs)
        out[name], out[name + "_err"] = float(val), float(err)
    return WallPoint(case=r.label, seed=r.seeds[0] if len(r.seeds) == 1 else -1, wall=wall, u_w=float(u_w),
                     nu=float(r.nu[k]), nu_err=float(r.nu_err[k]), theta=float(r.theta[k]),
                     theta_err=float(r.theta_err[k]), tau=float(tau), tau_err=float(tau_err), qy=float(r.qy[k]),
                     qy_err=float(r.qy_err[k]), gamma=float(r.gamma_wall), gamma_err=float(r.gamma_wall_err), **out)


def wall_laws(runs, t0: float | None = None, t1: float | None = None, *, n_batches: int = N_BATCHES) -> WallLaws:
    """φ and Φ of Eqs. (29)–(32) at both walls of every seed, grouped by case.

    ``runs``: a sequence of :class:`SteadyRun` (grouped by their ``label``), of run folders (with ``t0``,
    ``t1``; grouped by scene name), or a mapping case → such a sequence.  Returns :class:`WallLaws`.
    """
    if isinstance(runs, Mapping):
        steady = [replace(r, label=str(case)) for case, rr in runs.items() for r in _steady_list(rr, t0, t1, n_batches)]
    else:
        steady = _steady_list(runs, t0, t1, n_batches)
    points = tuple(_wall_point(r, w) for r in steady for w in ("bottom", "top"))
    result = {}
    groups = [*dict.fromkeys(p.case for p in points), "all"]
    for q in ("phi", "Phi", "Phi_q", "jj_residual"):
        for g in groups:
            pts = [p for p in points if g == "all" or p.case == g]
            result[(q, g)] = constancy([getattr(p, q) for p in pts], [getattr(p, q + "_err") for p in pts], q, g)
    return WallLaws(points=points, constancy=result)
