"""The heat conductivity measured in sheared channels: κ and λ of Eq. (22) as multipliers of the ``enskog`` closure's.

Homogeneous shear carries no heat flux, so the ``dem-calibrated`` closure (docs/closures.md §7) measures κ and λ in
a second setup: small steady channels of the package's own scenes at several mean area fractions ν̄, whose slabs
carry a known heat flux q_y(y) (closed by the measured energy balance, docs/physics.md §8) up the temperature and
density gradients.  Per slab of the bulk (the wall layers left out) the paper's Eq. (22) in 1D,

    q_y = −κ θ^½ ∂_yθ − λ θ^{3/2} ∂_yν        (docs/physics.md §1),

is written with the ``enskog`` coefficients κ_E(ν), λ_E(ν) at the slab's measured ν and two multipliers,

    q_y = a A + b B,    A = −κ_E θ^½ ∂_yθ,    B = −λ_E θ^{3/2} ∂_yν,

so a = κ/κ_E and b = λ/λ_E.  Slabs are pooled over runs in bins of ν and (a, b) fitted per bin
(:func:`fit_multipliers`).  Slabs at one ν in channels of different ν̄ sit at different θ and gradients, which is
what could separate a from b; but in a steady channel P_yy is uniform, and if P_yy = p(ν)θ held exactly,
∂_yθ = −θ (p′/p) ∂_yν would make A and B proportional at each ν, whatever the run (:func:`collinearity` measures
how nearly so).

The measured q_y is the heat flux in each slab's flow frame with the collisional part from the contacts
(``stress-pairs.npz``, which carries the couple part with friction): per window,
q_y = q^k_y + q^spin_y (``stress.npz``) + J^c_y − u_x P^c_xy − u_y P^c_yy, the contacts' channel-frame energy flux
less the work of their stress on the slab's mean flow (docs/physics.md §8; P^c_xy = F_x r_y, the x-force across a
y-plane).

Units (the paper's, Eqs. 19–20): y [σ], θ [U²/8], ∂_yθ [U²/(8σ)], ∂_yν [1/σ], q_y, A, B [ρ_pU³/8], κ, λ in the
paper's normalisation (docs/closures.md §1), a, b [1].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from shearstudy.errors import InputError
from shearstudy.study.local.slabs import N_BATCHES, WALL_LAYER, propagate, window_average
from shearstudy.theory import kinetic

#: a ν bin is ill-conditioned for the two-parameter fit when the weighted regressors A and B are this collinear:
#: |cos(A, B)| > 0.95, i.e. a variance inflation 1/(1 − cos²) above 10 (the usual rule of thumb)
COLLINEAR_COS = 0.95


@dataclass(frozen=True)
class ConductivitySlabs:
    """The bulk slabs of one steady run for the conductivity fit (module docstring; arrays over the slabs kept).

    ``y`` [σ]; ``nu`` [1], ``theta`` [U²/8] and their gradients ``dnu`` [1/σ], ``dtheta`` [U²/(8σ)] (central
    differences of Eq. (28), :func:`~shearstudy.study.local.slabs.slab_gradient`); ``qy`` [ρ_pU³/8] the measured
    flow-frame heat flux (contacts route) and ``qy_spin`` its spin-energy part; ``A``, ``B`` [ρ_pU³/8] the two
    terms of Eq. (22) with the ``enskog`` coefficients at the slab's ν (``kappa_E``, ``lam_E``); each with
    ``*_err``.  ``e`` the restitution of the closures (Eq. (12) with friction), ``t0``, ``t1`` [2σ/U] the steady
    interval averaged, ``steady`` whether the run met the package's criterion there; ``dropped`` the bulk stencils
    left out because a slab in them had no heat flux or ν outside (0, ν_c) (a packed, solid band)."""

    label: str
    e: float
    nubar: float
    tangential: bool
    t0: float
    t1: float
    steady: bool
    y: np.ndarray
    nu: np.ndarray
    nu_err: np.ndarray
    theta: np.ndarray
    theta_err: np.ndarray
    dnu: np.ndarray
    dnu_err: np.ndarray
    dtheta: np.ndarray
    dtheta_err: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    qy_spin: np.ndarray
    qy_spin_err: np.ndarray
    kappa_E: np.ndarray
    lam_E: np.ndarray
    A: np.ndarray
    A_err: np.ndarray
    B: np.ndarray
    B_err: np.ndarray
    dropped: int = 0

    def as_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()}


def flow_frame_heat_flux(path, t0: float, t1: float, n_batches: int = N_BATCHES):
    """The steady flow-frame heat flux per slab with its collisional part from the contacts (module docstring).

    Returns (q, q_err, q_spin, q_spin_err) [ρ_pU³/8] over the windows inside [t0, t1] (batch-means errors,
    :func:`~shearstudy.study.local.slabs.window_average`).  Needs ``stress.npz`` and ``stress-pairs.npz``
    (``measure.stress`` and ``measure.stress_pairs``)."""
    from shearstudy.dem.measurements import windows
    from shearstudy.runfolder import STRESS_PAIRS_PROFILES, STRESS_PROFILES

    path = Path(path)
    for name, key in ((STRESS_PROFILES, "measure.stress"), (STRESS_PAIRS_PROFILES, "measure.stress_pairs")):
        if not (path / name).exists():
            raise InputError(f"run = {str(path)!r} has no {name}: run it with {key} = true")
    st, pa = windows.load(path / STRESS_PROFILES), windows.load(path / STRESS_PAIRS_PROFILES)
    a, b = np.round(np.asarray(st["t_end"], float), 6), np.round(np.asarray(pa["t_end"], float), 6)
    common = np.intersect1d(a, b)
    ia, ib = np.searchsorted(a, common), np.searchsorted(b, common)
    keep = (np.asarray(st["t_start"])[ia] >= t0 - 1e-9) & (np.asarray(st["t_end"])[ia] <= t1 + 1e-9)
    if not keep.any():
        raise InputError(f"t0, t1 = {t0:g}, {t1:g}: no window of {path} with both stress files lies inside")
    ia, ib = ia[keep], ib[keep]
    ux, uy = np.nan_to_num(st["ux"][ia]), np.nan_to_num(st["uy"][ia])
    # docs/physics.md §8: q = J − u·P for the collisional part, the kinetic and spin parts already about the flow
    q = (st["qy_k"][ia] + st["qy_rot"][ia] + pa["Jy_c"][ib] - ux * pa["Pxy_c"][ib] - uy * pa["Pyy_c"][ib])
    qm, qe = window_average(q, n_batches=n_batches)
    sm, se = window_average(st["qy_rot"][ia], n_batches=n_batches)
    return qm, qe, sm, se


#: half-width of the stencils [slabs]: each point of the fit is 2·HALF_WIDTH + 1 slabs of the bulk
HALF_WIDTH = 2


def stencils(y, f, f_err, half_width: int = HALF_WIDTH):
    """Tile the slabs (centres ``y`` [σ], values ``f`` ± ``f_err``, one run's bulk, contiguous) into
    non-overlapping stencils of n = 2·``half_width`` + 1 slabs (the leftover slabs split between both ends) and
    return per stencil its centre, the mean of f and its error √Σerr²/n, and the slope of the least-squares line
    through its slabs, ∂_y f = Σ(y − ȳ)f/Σ(y − ȳ)², with error √Σ(y − ȳ)²err²/Σ(y − ȳ)² (slab errors independent).

    This departs from the central difference of Eq. (28), which the local tests use slab by slab: in a 1000-disk
    channel a 1σ slab's θ scatters by about the change of θ across two slabs, so the central difference is
    mostly noise, and neighbouring central differences share slabs (their errors are correlated, the fit's
    would not be independent).  Disjoint stencils give independent points; the 5-slab line halves the
    gradient's error against Eq. (28) (σ/√10 against σ/√2).  Units: y [σ], f as given, slope [f/σ]."""
    y, f, e = (np.asarray(a, float) for a in (y, f, f_err))
    n = 2 * int(half_width) + 1
    m = y.size // n
    if m < 1:
        raise InputError(f"half_width = {half_width}: a stencil of {n} slabs does not fit in {y.size} slabs")
    k0 = (y.size - m * n) // 2
    Y, F, E = (a[k0:k0 + m * n].reshape(m, n) for a in (y, f, e))
    yc = Y.mean(axis=1)
    d = Y - yc[:, None]
    s2 = np.sum(d * d, axis=1)
    slope = np.sum(d * F, axis=1) / s2
    slope_err = np.sqrt(np.sum(d * d * E * E, axis=1)) / s2
    return yc, F.mean(axis=1), np.sqrt(np.sum(E * E, axis=1)) / n, slope, slope_err


def run_slabs(run, t0: float | None = None, t1: float | None = None, *, wall_layer: float = WALL_LAYER,
              half_width: int = HALF_WIDTH, n_batches: int = N_BATCHES, label: str | None = None) -> ConductivitySlabs:
    """The bulk (|y| ≤ Δ/2 − ``wall_layer``) of run folder ``run`` over [t0, t1] (default: the run's steady window
    by :func:`shearstudy.study.steadystate.seed_steadiness`, [t_steady, t_end]) in the stencils of
    :func:`stencils`, as :class:`ConductivitySlabs` (one entry per stencil: its mean ν, θ, q_y and the slopes
    of ν and θ)."""
    from shearstudy.study import measurements as meas
    from shearstudy.study.local.steady import steady_run
    from shearstudy.study.steadystate import seed_steadiness

    r = meas.load_run(Path(run))
    ss = seed_steadiness(r)
    t0 = ss.t_from if t0 is None else float(t0)
    t1 = ss.t_end if t1 is None else float(t1)
    sr = steady_run(r, t0, t1, n_batches=n_batches, label=label)
    q, qe, qs, qse = flow_frame_heat_flux(r.path, t0, t1, n_batches)
    bulk = np.abs(sr.y) <= 0.5 * sr.height - wall_layer
    y = sr.y[bulk]
    # a stencil is kept when every slab in it has a heat flux and 0 < ν < ν_c (g of Eq. (24) diverges at ν_c:
    # a slab packed beyond it is a solid, not a gas the closure describes)
    good = (np.isfinite(q) & np.isfinite(sr.theta) & (sr.nu > 0) & (sr.nu < kinetic.NU_C))[bulk].astype(float)
    _, keep, _, _, _ = stencils(y, good, np.zeros_like(good), half_width)
    keep = keep > 1.0 - 1e-9
    if not keep.any():
        raise InputError(f"run = {str(run)!r}: no bulk stencil of {2 * half_width + 1} slabs holds a heat flux and "
                         f"0 < ν < {kinetic.NU_C:g} in every slab")

    def tiled(f, f_err):
        f, f_err = np.where(good > 0, f[bulk], 0.0), np.where(good > 0, f_err[bulk], 0.0)
        return [a[keep] for a in stencils(y, f, f_err, half_width)]

    yc, nu, nu_e, dnu, dnu_e = tiled(sr.nu, sr.nu_err)
    _, th, th_e, dth, dth_e = tiled(sr.theta, sr.theta_err)
    _, qm, qm_e, _, _ = tiled(q, qe)
    _, sm, sm_e, _, _ = tiled(qs, qse)
    e = sr.e
    vals = {"nu": nu, "theta": th, "dtheta": dth, "dnu": dnu}
    errs = {"nu": nu_e, "theta": th_e, "dtheta": dth_e, "dnu": dnu_e}
    A, A_err, B, B_err = regressors(vals, errs, e)
    c = kinetic.coefficients(nu, e, closure="enskog", check=False)
    return ConductivitySlabs(label=sr.label, e=e, nubar=sr.nubar, tangential=sr.tangential, t0=t0, t1=t1,
                             steady=bool(ss.steady and t0 >= ss.t_from - 1e-9), y=yc, nu=nu, nu_err=nu_e,
                             theta=th, theta_err=th_e, dnu=dnu, dnu_err=dnu_e, dtheta=dth, dtheta_err=dth_e,
                             qy=qm, qy_err=qm_e, qy_spin=sm, qy_spin_err=sm_e, kappa_E=np.asarray(c.kappa),
                             lam_E=np.asarray(c.lam), A=A, A_err=A_err, B=B, B_err=B_err,
                             dropped=int(np.sum(~keep)))


def regressors(values: dict, errors: dict, e: float):
    """A = −κ_E θ^½ ∂_yθ and B = −λ_E θ^{3/2} ∂_yν (Eq. 22 with the ``enskog`` closure, docs/closures.md §2) and
    their first-order errors from ν, θ and the gradients (``values``/``errors`` keyed nu, theta, dtheta, dnu).
    Units ρ_pU³/8."""

    def A(nu, theta, dtheta, dnu):
        return -kinetic.coefficients(nu, e, closure="enskog", check=False).kappa * np.sqrt(theta) * dtheta

    def B(nu, theta, dtheta, dnu):
        return -kinetic.coefficients(nu, e, closure="enskog", check=False).lam * theta**1.5 * dnu

    a, ae = propagate(A, values, errors)
    b, be = propagate(B, values, errors)
    return a, ae, b, be


@dataclass(frozen=True)
class MultiplierFit:
    """The fit q = a A + b B over one set of slabs (:func:`fit_multipliers`).

    ``a`` ± ``a_err`` = κ/κ_E and ``b`` ± ``b_err`` = λ/λ_E [1], ``rho_ab`` their correlation; ``cos_AB`` the
    cosine of the weighted regressors (±1: collinear) and ``ill_conditioned`` = |cos_AB| > :data:`COLLINEAR_COS`;
    ``a1`` ± ``a1_err`` the one-parameter fit with b held at 1 (enskog's λ); ``chi2``/``dof`` of the two-parameter
    fit (errors scaled by √(χ²/dof) where that exceeds 1), ``chi2_1``/``dof_1`` of the one-parameter one;
    ``da1_db`` = −Σ w A B/Σ w A², how far a₁ moves per unit change of the b it holds (a₁ is linear in b: with λ
    between 0 and 2λ_E, a₁ lies within ±|da1_db| of the value at λ_E); ``n`` slabs; ``lam_share`` the median
    |B|/(|A| + |B|) of the slabs (how much of Eq. (22) the λ term is).
    ``nu_mean`` the slabs' mean ν.  NaN where there are too few slabs (fewer than 3)."""

    n: int
    nu_mean: float
    a: float
    a_err: float
    b: float
    b_err: float
    rho_ab: float
    cos_AB: float
    ill_conditioned: bool
    chi2: float
    dof: int
    a1: float
    a1_err: float
    chi2_1: float
    dof_1: int
    da1_db: float
    lam_share: float

    def as_dict(self) -> dict:
        return asdict(self)


def _solve(q, s_q, A, s_A, B, s_B, two: bool, iterations: int = 50):
    """Effective-variance weighted least squares through the origin (errors in q and in the regressors):
    minimise Σ (q − aA − bB)²/(s_q² + a²s_A² + b²s_B²) by re-weighting until a, b settle (Orear, Am. J. Phys. 50,
    912 (1982)).  Returns (params, covariance, χ²)."""
    X = np.column_stack([A, B]) if two else A[:, None]
    y = q if two else q - B  # b held at 1: its term moves to the left-hand side, with its own error

    def variance(p):
        return s_q**2 + (p[0] * s_A) ** 2 + ((p[1] * s_B) ** 2 if two else s_B**2)

    p = np.ones(X.shape[1])
    for _ in range(iterations):
        w = 1.0 / variance(p)
        new = np.linalg.solve(X.T @ (w[:, None] * X), X.T @ (w * y))
        done = np.allclose(new, p, rtol=1e-10, atol=1e-12)
        p = new
        if done:
            break
    w = 1.0 / variance(p)
    return p, np.linalg.inv(X.T @ (w[:, None] * X)), float(np.sum(w * (y - X @ p) ** 2)), w


def fit_multipliers(q, q_err, A, A_err, B, B_err) -> MultiplierFit:
    """Fit a = κ/κ_E and b = λ/λ_E to the slabs' q = a A + b B (module docstring), with the errors of q and of the
    regressors (effective variance, :func:`_solve`), and the one-parameter fit with b = 1.  Slabs with any
    non-finite input are dropped.  Units: q, A, B and errors [ρ_pU³/8]; a, b [1]."""
    arrs = [np.asarray(x, float).ravel() for x in (q, q_err, A, A_err, B, B_err)]
    if len({x.size for x in arrs}) != 1:
        raise InputError("q, q_err, A, A_err, B, B_err must have one value per slab")
    ok = np.all([np.isfinite(x) for x in arrs], axis=0) & (arrs[1] > 0)
    q, sq, A, sA, B, sB = (x[ok] for x in arrs)
    n = int(q.size)
    nan = math.nan
    if n < 3:
        return MultiplierFit(n, nan, nan, nan, nan, nan, nan, nan, False, nan, max(n - 2, 0), nan, nan, nan,
                             max(n - 1, 0), nan, nan)
    p2, C2, chi2, w = _solve(q, sq, A, sA, B, sB, two=True)
    dof = n - 2
    scale2 = max(1.0, chi2 / dof)
    C2 = C2 * scale2
    cos = float(np.sum(w * A * B) / math.sqrt(np.sum(w * A * A) * np.sum(w * B * B)))
    p1, C1, chi2_1, w1 = _solve(q, sq, A, sA, B, sB, two=False)
    dof1 = n - 1
    C1 = C1 * max(1.0, chi2_1 / dof1)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = float(np.median(np.abs(B) / (np.abs(A) + np.abs(B))))
    return MultiplierFit(n=n, nu_mean=nan, a=float(p2[0]), a_err=float(math.sqrt(C2[0, 0])), b=float(p2[1]),
                         b_err=float(math.sqrt(C2[1, 1])), rho_ab=float(C2[0, 1] / math.sqrt(C2[0, 0] * C2[1, 1])),
                         cos_AB=cos, ill_conditioned=bool(abs(cos) > COLLINEAR_COS), chi2=chi2, dof=dof,
                         a1=float(p1[0]), a1_err=float(math.sqrt(C1[0, 0])), chi2_1=chi2_1, dof_1=dof1,
                         da1_db=float(-np.sum(w1 * A * B) / np.sum(w1 * A * A)), lam_share=share)


def binned_fits(slab_sets, edges) -> list[MultiplierFit]:
    """:func:`fit_multipliers` per ν bin [edges[i], edges[i+1]) of the slabs of every :class:`ConductivitySlabs`
    in ``slab_sets`` pooled (ν [1]); ``nu_mean`` set to the mean ν of the bin's slabs."""
    edges = np.asarray(edges, float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise InputError("edges must be an increasing list of at least two area fractions")
    cat = {k: np.concatenate([getattr(s, k) for s in slab_sets]) for k in ("nu", "qy", "qy_err", "A", "A_err",
                                                                             "B", "B_err")}
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (cat["nu"] >= lo) & (cat["nu"] < hi)
        f = fit_multipliers(cat["qy"][m], cat["qy_err"][m], cat["A"][m], cat["A_err"][m], cat["B"][m],
                            cat["B_err"][m])
        out.append(MultiplierFit(**{**asdict(f), "nu_mean": float(np.mean(cat["nu"][m])) if m.any() else math.nan}))
    return out
