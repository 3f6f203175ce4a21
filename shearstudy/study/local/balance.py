"""The balance checks of the local tests (:mod:`shearstudy.study.local`): momentum (uniform P_xy, P_yy equal
to the walls') and energy (q_y integrated from each wall against the measured one)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shearstudy.errors import InputError
from shearstudy.study.local.slabs import N_BATCHES
from shearstudy.study.local.steady import SteadyRun, _steady_list, combine_runs


# -- 1. momentum balance -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class MomentumBalance:
    """The steady momentum balance (docs/physics.md §1 with u_y = 0, §8): uniform P_xy, P_yy equal to the walls'.

    ``y`` slab centres [σ]; ``Pxy``, ``Pyy`` (± ``*_err``) the seed-mean slab stresses [ρ_pU²/4];
    ``tau_top``, ``tau_bot``, ``p_top``, ``p_bot`` (± err) each wall's stress and ``tau_wall``, ``p_wall`` their
    mean (½(top + bottom), error ½√(err_top² + err_bot²)); ``Sxy``, ``Syy`` (± err) the storage terms
    (:func:`~shearstudy.study.local.steady.momentum_storage`: the momentum the state still moves, per unit time);
    ``Fxy``, ``Fyy`` (± err) the whole momentum flux, the stress plus what the mean flow carries (ν u_x u_y,
    ν u_y² per window: the stresses are taken about each window's mean flow, so a moving band carries momentum
    outside them); ``pxy_z``, ``pyy_z`` the pulls of the residual (F(y) + S(y) − P_wall)/√(err_F(y)² + err_wall² +
    err_S(y)²) and
    ``pxy_rms_over_err``, ``pyy_rms_over_err`` their RMS over the slabs (≈ 1 for a measurement that carries all
    the momentum flux, with correct errors); ``pxy_storage_rms``, ``pyy_storage_rms`` [ρ_pU²/4] the RMS of S
    over the slabs, and ``pxy_steady_rms_over_err``, ``pyy_steady_rms_over_err`` the pulls without it (the
    steady balance, S = 0); ``pxy_residual_rms``, ``pyy_residual_rms`` [ρ_pU²/4] the RMS over the slabs of the
    residual F + S − P_wall itself (the errors of F are batch errors of a moving state and generous: at full size
    the residual is far below them).  In the band frame F is the flux across the moving curves ỹ = const and S
    their content's change (``steady_run``), on the curves that stay inside the channel in every window (a curve
    that leaves it in some window has neither there); in files written before that measurement both are NaN and
    the pulls are the steady ones.
    ``walls_z``, ``walls_steady_z``: the walls' difference τ_top − τ_bot + dM_x/dt over its error, with and without
    the channel's x-momentum gain (the two walls differ by exactly that gain; NaN in the band frame), and
    ``p_walls_z`` the same for p with dM_y/dt.  ``seeds``, ``t0``, ``t1``, ``label``:
    what was averaged; ``frame`` the steady runs' (in the band frame ``y`` is ỹ and the stresses are forces
    across the curves ỹ = const per unit x-length, which the same balance makes uniform, docs/physics.md §8).
    """

    label: str
    seeds: tuple
    t0: float
    t1: float
    y: np.ndarray
    Pxy: np.ndarray
    Pxy_err: np.ndarray
    Pyy: np.ndarray
    Pyy_err: np.ndarray
    tau_top: float
    tau_top_err: float
    tau_bot: float
    tau_bot_err: float
    p_top: float
    p_top_err: float
    p_bot: float
    p_bot_err: float
    tau_wall: float
    tau_wall_err: float
    p_wall: float
    p_wall_err: float
    pxy_z: np.ndarray
    pyy_z: np.ndarray
    pxy_rms_over_err: float
    pyy_rms_over_err: float
    frame: str = "x-averaged"
    Sxy: np.ndarray | None = None
    Sxy_err: np.ndarray | None = None
    Syy: np.ndarray | None = None
    Syy_err: np.ndarray | None = None
    Fxy: np.ndarray | None = None
    Fxy_err: np.ndarray | None = None
    Fyy: np.ndarray | None = None
    Fyy_err: np.ndarray | None = None
    pxy_storage_rms: float = math.nan
    pyy_storage_rms: float = math.nan
    pxy_steady_rms_over_err: float = math.nan
    pyy_steady_rms_over_err: float = math.nan
    walls_z: float = math.nan
    walls_steady_z: float = math.nan
    p_walls_z: float = math.nan
    pxy_residual_rms: float = math.nan
    pyy_residual_rms: float = math.nan


#: the storage term is used when it is measured on at least this fraction of the slabs that have a stress
STORAGE_COVERAGE = 0.9


def _rms_pull(values, errors, ref, ref_err) -> tuple[np.ndarray, float]:
    z = (np.asarray(values, float) - ref) / np.sqrt(np.asarray(errors, float) ** 2 + ref_err**2)
    ok = np.isfinite(z)
    return z, float(math.sqrt(np.mean(z[ok] ** 2))) if ok.any() else float("nan")


def momentum_balance(runs, t0: float | None = None, t1: float | None = None, *,
                     n_batches: int = N_BATCHES) -> MomentumBalance:
    """P_xy(y), P_yy(y) against the wall stresses over the steady windows of ``runs`` (seeds of one case).

    ``runs``: :class:`SteadyRun` (s) or run folders (then ``t0``, ``t1`` select the windows,
    :func:`steady_run`).  Seeds are combined with :func:`combine_runs`.  Returns a :class:`MomentumBalance`.
    """
    r = combine_runs(_steady_list(runs, t0, t1, n_batches))
    tau, tau_err = 0.5 * (r.tau_top + r.tau_bot), 0.5 * math.hypot(r.tau_top_err, r.tau_bot_err)
    p, p_err = 0.5 * (r.p_top + r.p_bot), 0.5 * math.hypot(r.p_top_err, r.p_bot_err)
    _, rx_steady = _rms_pull(r.Pxy, r.Pxy_err, tau, tau_err)
    _, ry_steady = _rms_pull(r.Pyy, r.Pyy_err, p, p_err)
    # with the storage term wherever it is measured: on (nearly) every slab that has a stress (a slab empty in
    # some window has no content there and is left out of the pulls, as a slab without stress is)
    # (in the band frame only the curves ỹ = const inside the channel throughout carry a balance, steady_run: the
    # balance is tested on those)
    def covered(flux, storage, stress) -> bool:
        n_stress = np.isfinite(stress).sum()
        n = np.isfinite(flux + storage).sum()
        return n_stress > 0 and (n > 0 if r.frame == "band" else n >= STORAGE_COVERAGE * n_stress)

    with_storage = covered(r.Fxy, r.Sxy, r.Pxy) and covered(r.Fyy, r.Syy, r.Pyy)
    if with_storage:  # the whole momentum flux (the stress + the mean flow's) and what the state stores
        zx, rx = _rms_pull(r.Fxy + r.Sxy, np.hypot(r.Fxy_err, r.Sxy_err), tau, tau_err)
        zy, ry = _rms_pull(r.Fyy + r.Syy, np.hypot(r.Fyy_err, r.Syy_err), p, p_err)
    else:
        zx, rx = _rms_pull(r.Pxy, r.Pxy_err, tau, tau_err)
        zy, ry = _rms_pull(r.Pyy, r.Pyy_err, p, p_err)
    rms = (lambda a: float(math.sqrt(np.nanmean(a**2)))) if with_storage else (lambda a: math.nan)
    gap = math.hypot(r.tau_top_err, r.tau_bot_err)
    walls_steady_z = (r.tau_top - r.tau_bot) / gap
    walls_z = (r.tau_top - r.tau_bot + r.dMx_dt) / math.hypot(gap, r.dMx_dt_err)
    p_walls_z = (r.p_top - r.p_bot + r.dMy_dt) / math.hypot(math.hypot(r.p_top_err, r.p_bot_err), r.dMy_dt_err)
    return MomentumBalance(label=r.label, seeds=r.seeds, t0=r.t0, t1=r.t1, y=r.y, Pxy=r.Pxy, Pxy_err=r.Pxy_err,
                           Pyy=r.Pyy, Pyy_err=r.Pyy_err, tau_top=r.tau_top, tau_top_err=r.tau_top_err,
                           tau_bot=r.tau_bot, tau_bot_err=r.tau_bot_err, p_top=r.p_top, p_top_err=r.p_top_err,
                           p_bot=r.p_bot, p_bot_err=r.p_bot_err, tau_wall=tau, tau_wall_err=tau_err, p_wall=p,
                           p_wall_err=p_err, pxy_z=zx, pyy_z=zy, pxy_rms_over_err=rx, pyy_rms_over_err=ry,
                           frame=r.frame, Sxy=r.Sxy, Sxy_err=r.Sxy_err, Syy=r.Syy, Syy_err=r.Syy_err,
                           Fxy=r.Fxy, Fxy_err=r.Fxy_err, Fyy=r.Fyy, Fyy_err=r.Fyy_err,
                           pxy_storage_rms=rms(r.Sxy), pyy_storage_rms=rms(r.Syy),
                           pxy_steady_rms_over_err=rx_steady, pyy_steady_rms_over_err=ry_steady,
                           walls_z=float(walls_z), walls_steady_z=float(walls_steady_z), p_walls_z=float(p_walls_z),
                           pxy_residual_rms=rms(r.Fxy + r.Sxy - tau), pyy_residual_rms=rms(r.Fyy + r.Syy - p))


# -- 4. heat flux from the energy balance ---------------------------------------------------------------------
@dataclass(frozen=True)
class HeatFluxCheck:
    """The measured q_y against q_y integrated from each wall through the steady energy balance.

    ∂_y q_y = −P_xy ∂_y u_x − χ (docs/physics.md §1, u_y = 0) with P_xy = τ uniform (§4; :func:`momentum_balance`
    tests it), so ∫ P_xy ∂_y u_x dy = τ Δu_x and no derivative of u_x is needed.  At a wall crest the wall's
    energy balance (Eq. 31, exact energy conservation for the DEM) gives q_y = τ(u_w − u_x) + sΓ there, so
    the gas velocity at the crest cancels:

        from the top:     q_top(y) = τ_top (u_top − u_x(y)) + Γ + ∫_y^{Δ/2} χ dy',
        from the bottom:  q_bot(y) = τ_bot (u_bot − u_x(y)) − Γ − ∫_{−Δ/2}^y χ dy',

    with Γ the measured loss per wall (``SteadyRun.gamma_wall``) and the integrals summed over slabs (a slab's
    own χ counted over half its width).  ``y`` [σ]; ``qy`` ± ``qy_err`` the measured flux, ``q_top``, ``q_bot``
    (± err, errors of τ, u_x, Γ and χ in quadrature; correlated along y) [ρ_pU³/8]; ``top_rms_over_err``,
    ``bot_rms_over_err`` the RMS over slabs of (q_meas − q_int)/√(err_meas² + err_int²); ``balance_residual``
    [ρ_pU³/8] the global energy balance (docs/physics.md §4) τ_bot u_bot − τ_top u_top − dE/dt − ∫χ dy − 2Γ,
    the wall power the measured losses and the energy drift leave unaccounted (≈ 0 ± error; in a steady state,
    dE/dt = 0 and τ_top = τ_bot, it equals −(q_top − q_bot)), and ``dEdt`` the drift per unit length.  The
    integration assumes a steady state: a ``dEdt`` beyond its error, or a ``balance_residual`` beyond its own,
    says the windows are not steady.  With friction the measured q_y lacks the couple-stress part of q^c_y
    (docs/physics.md §8) and the balance ignores the work on the mean spin, so the check is approximate there.
    """

    label: str
    seeds: tuple
    y: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    q_top: np.ndarray
    q_top_err: np.ndarray
    q_bot: np.ndarray
    q_bot_err: np.ndarray
    gamma_wall: float
    gamma_wall_err: float
    top_rms_over_err: float
    bot_rms_over_err: float
    balance_residual: float
    balance_residual_err: float
    dEdt: float = math.nan
    dEdt_err: float = math.nan


def _losses_either_side(r: SteadyRun) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """∫_{−Δ/2}^y χ and ∫_y^{Δ/2} χ at every slab centre [ρ_pU³/8] (slab sums, a slab's own χ counted over half
    its width) and their variances from the slab errors (independent slabs)."""
    piece, piece_var = r.chi * r.h, (r.chi_err * r.h) ** 2

    def below(x, own):
        return np.concatenate([[0.0], np.cumsum(x)[:-1]]) + own * x

    def above(x, own):
        return np.concatenate([np.cumsum(x[::-1])[::-1][1:], [0.0]]) + own * x

    return below(piece, 0.5), above(piece, 0.5), below(piece_var, 0.25), above(piece_var, 0.25)


def heat_flux_check(runs, t0: float | None = None, t1: float | None = None, *,
                    n_batches: int = N_BATCHES) -> HeatFluxCheck:
    """q_y from the energy balance integrated from each wall, against the measured q_y (seeds combined).

    Needs the dissipation measurement (χ and Γ); raises :class:`InputError` without it.
    """
    r = combine_runs(_steady_list(runs, t0, t1, n_batches))
    if not (np.all(np.isfinite(r.chi)) and np.isfinite(r.gamma_wall)):
        raise InputError("runs have no dissipation measurement (measure.dissipation = true is needed for χ and Γ)")
    below, above, below_var, above_var = _losses_either_side(r)
    q_top = r.tau_top * (r.u_top - r.ux) + r.gamma_wall + above
    q_bot = r.tau_bot * (r.u_bot - r.ux) - r.gamma_wall - below
    e_top = np.sqrt((r.tau_top_err * (r.u_top - r.ux)) ** 2 + (r.tau_top * r.ux_err) ** 2 + r.gamma_wall_err**2
                    + above_var)
    e_bot = np.sqrt((r.tau_bot_err * (r.u_bot - r.ux)) ** 2 + (r.tau_bot * r.ux_err) ** 2 + r.gamma_wall_err**2
                    + below_var)
    _, top_rms = _rms_pull(r.qy - q_top, np.hypot(r.qy_err, e_top), 0.0, 0.0)
    _, bot_rms = _rms_pull(r.qy - q_bot, np.hypot(r.qy_err, e_bot), 0.0, 0.0)
    # the global balance (§4): the walls' input 2|τ|u_w = τ_bot u_bot − τ_top u_top against the measured losses;
    # it equals −(q_top − q_bot) when τ_top = τ_bot, since ∫_y^{Δ/2} χ + ∫_{−Δ/2}^y χ = ∫χ
    chi_tot, chi_tot_err = r.bulk_loss
    power = r.tau_bot * r.u_bot - r.tau_top * r.u_top
    drift, drift_err = (r.dEdt, r.dEdt_err) if np.isfinite(r.dEdt) else (0.0, 0.0)
    resid = power - drift - chi_tot - 2.0 * r.gamma_wall
    resid_err = math.sqrt((r.tau_top_err * r.u_top) ** 2 + (r.tau_bot_err * r.u_bot) ** 2 + chi_tot_err**2
                          + (2.0 * r.gamma_wall_err) ** 2 + (drift_err if np.isfinite(drift_err) else 0.0) ** 2)
    return HeatFluxCheck(label=r.label, seeds=r.seeds, y=r.y, qy=r.qy, qy_err=r.qy_err, q_top=q_top, q_top_err=e_top,
                         q_bot=q_bot, q_bot_err=e_bot, gamma_wall=r.gamma_wall, gamma_wall_err=r.gamma_wall_err,
                         top_rms_over_err=top_rms, bot_rms_over_err=bot_rms, balance_residual=float(resid),
                         balance_residual_err=float(resid_err), dEdt=float(r.dEdt), dEdt_err=float(r.dEdt_err))


# -- 7. the energy balance slab by slab, in any state -----------------------------------------------------------
@dataclass(frozen=True)
class EnergyBalance:
    """The channel-frame energy flux J_y(y) measured against J_y integrated from both walls with the storage term.

    Energy conservation averaged over x and over the interval T is exact in any state (docs/physics.md §8): the
    energy below a plane y changes by the bottom wall's power, minus the losses below and the flux across the
    plane, so  J(y) = τ_bot u_bot − Γ_bot − ∫_{−Δ/2}^y χ − Ė_below(y)  and likewise from the top,
    J(y) = τ_top u_top + Γ_top + ∫_y^{Δ/2} χ + Ė_above(y).  Their mean (Γ_top = Γ_bot = Γ, the measured mean per
    wall, cancels) is  J_int(y) = ½(τ_bot u_bot + τ_top u_top) − ½(∫_{−Δ/2}^y χ − ∫_y^{Δ/2} χ) − S_e(y)  with
    S_e = ½[ΔE_below − ΔE_above]/T of the kinetic energy (translational + spin).  In the steady state and with
    J = q_y + P_xy u_x this is the :class:`HeatFluxCheck`'s integral, with no derivative of u_x needed either.
    ``J`` ± ``J_err`` is the measured flux: kinetic (with spin) plus collisional from the contacts where the run
    measured them (``route`` "contacts": with friction it carries the couple part), else from the half-split
    per-atom virial (``route`` "per-atom": LAMMPS keeps r_x F_y only, so with friction the couple part is
    missing).  ``y`` [σ]; fluxes [ρ_pU³/8]; ``z`` the pulls (J − J_int)/√(err² + err_int²), ``rms_over_err``
    their RMS over the slabs, ``steady_rms_over_err`` the same without S_e and ``storage_rms`` the RMS of S_e.
    The elastic energy of the contacts is not in E (its change over a steady interval is far below the errors).
    """

    label: str
    seeds: tuple
    route: str
    y: np.ndarray
    J: np.ndarray
    J_err: np.ndarray
    J_int: np.ndarray
    J_int_err: np.ndarray
    Se: np.ndarray
    z: np.ndarray
    rms_over_err: float
    steady_rms_over_err: float
    storage_rms: float


def energy_balance_local(runs, t0: float | None = None, t1: float | None = None, *,
                         n_batches: int = N_BATCHES) -> EnergyBalance:
    """J_y(y) measured against the walls, the losses and the storage term (seeds combined; x-averaged frame).

    Needs the stress measurement with the channel-frame energy flux and the dissipation measurement (χ and Γ);
    raises :class:`InputError` without them."""
    r = combine_runs(_steady_list(runs, t0, t1, n_batches))
    if r.frame != "x-averaged":
        raise InputError("the local energy balance is taken in the channel frame (frame = 'x-averaged')")
    if not (np.all(np.isfinite(r.chi)) and np.isfinite(r.gamma_wall)):
        raise InputError("runs have no dissipation measurement (measure.dissipation = true is needed for χ and Γ)")
    pairs = bool(np.all(np.isfinite(r.Jy_pairs)))
    J, J_err = (r.Jy_pairs, r.Jy_pairs_err) if pairs else (r.Jy, r.Jy_err)
    if not np.all(np.isfinite(J)) or not np.all(np.isfinite(r.Se)):
        raise InputError("runs have no channel-frame energy flux and energy density in stress.npz (run them with "
                         "this version's measure.stress)")
    below, above, below_var, above_var = _losses_either_side(r)
    walls = 0.5 * (r.tau_bot * r.u_bot + r.tau_top * r.u_top)
    walls_err = 0.5 * math.hypot(r.tau_bot_err * r.u_bot, r.tau_top_err * r.u_top)
    steady = walls - 0.5 * (below - above)
    steady_err = np.sqrt(walls_err**2 + 0.25 * (below_var + above_var))
    J_int, J_int_err = steady - r.Se, np.sqrt(steady_err**2 + r.Se_err**2)
    z, rms = _rms_pull(J - J_int, np.hypot(J_err, J_int_err), 0.0, 0.0)
    _, steady_rms = _rms_pull(J - steady, np.hypot(J_err, steady_err), 0.0, 0.0)
    return EnergyBalance(label=r.label, seeds=r.seeds, route="contacts" if pairs else "per-atom", y=r.y, J=J,
                         J_err=J_err, J_int=J_int, J_int_err=J_int_err, Se=r.Se, z=z, rms_over_err=rms,
                         steady_rms_over_err=steady_rms, storage_rms=float(math.sqrt(np.mean(r.Se**2))))
