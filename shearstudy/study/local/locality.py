"""The locality test (:mod:`shearstudy.study.local`): the channel's local constitutive ratios
against the closure measured in homogeneous shear, slab by slab.

The ``dem-calibrated`` closure (docs/closures.md §7) is ``enskog`` times ratios r_p(ν), r_η(ν), r_Γ(ν) measured
in uniform (Lees–Edwards) shear.  If the constitutive functions were local, a slab of the channel at ν and θ
would carry the stresses and the loss that closure gives at ν and θ.  The test is the study's own
:func:`~shearstudy.study.local.constitutive_test` run with ``closure = "dem-calibrated"``: per slab the
measured quantity over the closure's (module docstring of :mod:`shearstudy.study.local`, Eqs. 21 and 23),

    pressure   P_yy/(p_dc(ν) θ),   p_dc = p_enskog r_p                     [1]
    viscosity  −P_xy/((η_dc/2) θ^½ ∂_y u_x),   η_dc = η_enskog r_η         [1]
    loss       χ/χ_dc(ν, θ),   χ_dc = 2 r_Γ (1−e²)/√(2π) ν²g θ^{3/2}       [1]

This module adds what that test does not have: the fit's own uncertainty band (σ_r(ν), the knots' errors
interpolated, :meth:`shearstudy.calibration.RatioFit.error`) combined with the DEM errors, and a finer split of
the dense band into its steep edges and its core.

:func:`steady_from_profiles` builds a :class:`~shearstudy.study.local.SteadyRun` from a stored, seed-combined
steady profile when the run folders (and their per-slab stresses) are gone, with the wall stresses in place of
the local ones; :func:`locality` compares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shearstudy.checks import number
from shearstudy.errors import InputError
from shearstudy.study.local.slabs import region_stat
from shearstudy.study.local.steady import SteadyRun

#: the regions of the locality test: the wall layer, the dense band's edges and core, the dilute gas
LOCALITY_REGIONS = ("wall", "edge", "core", "dilute")
#: the constitutive elements the homogeneous shear measured, and the ratio fit (calibration.CLOSURE_RATIOS) of each
FITTED = {"pressure": "p", "viscosity": "eta", "loss": "loss"}
#: a region "differs" when its mean ratio is more than this many combined errors from 1
LOCALITY_LIMIT = 2.0


def steady_from_profiles(prof, *, label: str, e: float, ebar: float, tangential: bool, nubar: float, L: float,
                         tau: float, tau_err: float, p: float, p_err: float, chi=None, chi_err=None,
                         frame: str = "x-averaged", half_width: float | None = None) -> SteadyRun:
    """A :class:`SteadyRun` from one stored steady profile window (:class:`~shearstudy.profiles.Profiles`,
    seed-combined means ± errors of ν [1], u_x [U/2], θ [U²/8]) with the local stresses replaced by the wall's.

    In a steady state with u_y = 0 the momentum balance (docs/physics.md §1, §8) makes P_xy(y) = τ and
    P_yy(y) = p uniform, the stresses the gas exerts on the walls: ``tau``, ``p`` ± errors [ρ_pU²/4].  The
    substitution is exact for P_yy up to the y-momentum storage term, and for P_xy up to the x-momentum storage
    term (docs/physics.md §8: a wandering band carries x-momentum, so the x-averaged P_xy departs from τ at the
    band's centre).  ``chi`` ± ``chi_err`` [ρ_pU³/(8σ)] the measured loss per slab (None: not measured).  Only
    the slabs with a finite θ and ν > 0 are kept, as one contiguous range (gradients need neighbours), and with
    ``half_width`` [σ] only those whose centre lies within |y| ≤ ``half_width`` (the band frame: the ỹ-curves that
    stay inside the channel, docs/physics.md §8).
    ``e`` the closures' restitution, ``ebar`` the contact law's normal one, ``L`` the box length [σ].
    """
    nu, th = np.asarray(prof.nu[0], float), np.asarray(prof.theta[0], float)
    ok = np.isfinite(nu) & np.isfinite(th) & (nu > 0)
    if half_width is not None:
        half_width = number(half_width, "half_width", 0.0, math.inf, lo_open=True, units="sigma")
        ok &= np.abs(np.asarray(prof.y, float)) <= half_width
    if not ok.any():
        raise InputError(f"profile {label!r}: no slab with a finite θ and ν > 0")
    idx = np.flatnonzero(ok)
    lo, hi = int(idx[0]), int(idx[-1]) + 1
    if not ok[lo:hi].all():
        raise InputError(f"profile {label!r}: the slabs with a finite θ and ν > 0 are not contiguous")
    for name, v in (("tau", tau), ("tau_err", tau_err), ("p", p), ("p_err", p_err)):
        number(v, name, -math.inf, math.inf)
    n = hi - lo
    cut = slice(lo, hi)

    def col(a):
        return None if a is None else np.asarray(a, float).reshape(-1)[cut]

    full = np.full(n, np.nan)
    chi_v = col(chi) if chi is not None else full
    chi_e = col(chi_err) if chi_err is not None else full
    return SteadyRun(label=label, seeds=(-1,), e=float(e), tangential=bool(tangential), nubar=float(nubar),
                     L=float(L), y_edges=np.asarray(prof.y_edges, float)[lo:hi + 1],
                     t0=float(prof.t_start[0]), t1=float(prof.t_end[0]), n_windows=1,
                     nu=nu[cut], nu_err=col(prof.nu_err[0]), ux=col(prof.ux[0]), ux_err=col(prof.ux_err[0]),
                     theta=th[cut], theta_err=col(prof.theta_err[0]),
                     Pxy=np.full(n, float(tau)), Pxy_err=np.full(n, float(tau_err)),
                     Pyy=np.full(n, float(p)), Pyy_err=np.full(n, float(p_err)),
                     qy=full, qy_err=full, chi=chi_v, chi_err=chi_e, ebar=float(ebar), frame=frame)


def rescale_region(mean: float, err: float, fit, nu) -> tuple[float, float, float]:
    """A region's mean ratio measured/``enskog`` [1] (e.g. the study's stored local-stress statistic, ``mean`` ±
    ``err``) as a ratio to ``dem-calibrated``, which is ``enskog`` × r(ν): mean/⟨r⟩ with ⟨r⟩ the mean of the fit
    ``fit`` over the region's slab ν values ``nu`` [1].  Returns (ratio, DEM error err/⟨r⟩, fit error
    ratio·⟨σ_r⟩/⟨r⟩).  Exact when r varies little over the region; it is a region-level estimate, not slab by
    slab."""
    nu = np.asarray(nu, float)
    if nu.size == 0:
        raise InputError("nu must hold the ν of at least one slab of the region")
    r = float(np.mean(fit(nu)))
    ratio = float(mean) / r
    return ratio, float(err) / r, abs(ratio) * float(np.mean(fit.error(nu))) / r


def split_dense(region, nu, nu_dense: float) -> np.ndarray:
    """The regions of :data:`LOCALITY_REGIONS`: the study's ``dense`` slabs (:func:`classify_slabs`, ν ≥
    ``nu_dense``) split into the band's ``core``, ν ≥ ½(ν_dense + ν_peak) with ν_peak the densest dense slab,
    and its ``edge`` (the rest: the steep flanks); ``wall`` and ``dilute`` kept.  ν [1]."""
    region = np.asarray(region).astype(object)
    nu = np.asarray(nu, float)
    dense = region == "dense"
    out = region.copy()
    if dense.any():
        cut = 0.5 * (float(nu_dense) + float(np.nanmax(nu[dense])))
        out[dense & (nu >= cut)] = "core"
        out[dense & (nu < cut)] = "edge"
    return out.astype(str)


@dataclass(frozen=True)
class LocalityStat:
    """One element in one region: ``n`` slabs; ``mean`` ratio measured/``dem-calibrated`` [1] with its DEM error
    ``err_dem`` (:func:`~shearstudy.study.local.region_stat`: the larger of the slab scatter s/√n and √Σerr²/n) and
    the fit's ``err_fit`` (the mean over the slabs of ratio·σ_r(ν)/r(ν): one set of knots for every slab, so it
    does not average down), ``err`` = √(err_dem² + err_fit²); ``pull`` = (mean − 1)/err; ``beyond`` the slabs
    whose own |ratio − 1| exceeds :data:`LOCALITY_LIMIT` of their combined errors; ``differs`` whether
    |pull| > :data:`LOCALITY_LIMIT`; ``nu_range`` the slabs' (min, max) ν."""

    n: int
    mean: float
    err_dem: float
    err_fit: float
    err: float
    pull: float
    beyond: int
    differs: bool
    nu_range: tuple

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("n", "mean", "err_dem", "err_fit", "err", "pull", "beyond", "differs")} \
            | {"nu_range": list(self.nu_range)}


@dataclass(frozen=True)
class LocalityElement:
    """One element of one case and frame, per slab (the slabs the constitutive test used): ``y`` [σ], ``nu`` [1],
    ``theta`` [U²/8], ``region`` (:data:`LOCALITY_REGIONS`), ``ratio`` measured/``dem-calibrated`` [1] with
    ``err_dem`` (DEM errors, ν's through the closure), ``err_fit`` = ratio·σ_r(ν)/r(ν) and ``err`` combined;
    ``regions`` a :class:`LocalityStat` per region and ``"all"``."""

    element: str
    y: np.ndarray
    nu: np.ndarray
    theta: np.ndarray
    region: np.ndarray
    ratio: np.ndarray
    err_dem: np.ndarray
    err_fit: np.ndarray
    err: np.ndarray
    regions: dict


def _stat(ratio, err_dem, err_fit, nu) -> LocalityStat:
    if ratio.size == 0:
        nan = float("nan")
        return LocalityStat(0, nan, nan, nan, nan, nan, 0, False, (nan, nan))
    s = region_stat(ratio, err_dem)
    fit = float(np.mean(err_fit))
    err = math.hypot(s.mean_err, fit)
    pull = (s.mean - 1.0) / err if err > 0 else math.nan
    each = np.hypot(err_dem, err_fit)
    beyond = int(np.sum(np.abs(ratio - 1.0) > LOCALITY_LIMIT * each))
    return LocalityStat(s.n, s.mean, s.mean_err, fit, err, float(pull), beyond, bool(abs(pull) > LOCALITY_LIMIT),
                        (float(np.min(nu)), float(np.max(nu))))


def locality(test, fits: dict, closure: str | None = None) -> dict[str, LocalityElement]:
    """The locality test on a :class:`~shearstudy.study.local.ConstitutiveTest` ``test`` that compared the
    ``dem-calibrated`` closure (key ``closure``, default the first whose name starts with ``dem-calibrated``),
    with the ratio fits ``fits`` it was built from (:func:`shearstudy.calibration.closure_fits`).

    Per element of :data:`FITTED`: the slabs the test used, their ratio measured/closure and its DEM error
    (the test's), the fit's error ratio·σ_r(ν)/r(ν) for the element's ratio r, the combined error in quadrature,
    the regions of :func:`split_dense` (dense threshold: the test's own) and a :class:`LocalityStat` per region.
    Elements without a used slab (the loss where it was not measured) are left out.  Ratios [1].
    """
    keys = [k for k in test.closures if k.startswith("dem-calibrated")] if closure is None else [closure]
    if not keys or keys[0] not in test.comparisons:
        raise InputError(f"closure = {closure!r}: the constitutive test did not compare dem-calibrated; "
                         f"it compared {', '.join(test.closures)}")
    missing = [r for r in FITTED.values() if r not in fits]
    if missing:
        raise InputError(f"fits lack the ratio(s) {', '.join(missing)}; allowed: a closure_fits(mu) result")
    key = keys[0]
    region = split_dense(test.region, test.nu, min(test.nu_dense))
    out = {}
    for el, rname in FITTED.items():
        c = test.comparisons[key][el]
        used = c.used
        if not used.any():
            continue
        nu = test.nu[used]
        fit = fits[rname]
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.asarray(fit.error(nu), float) / np.asarray(fit(nu), float)
        ratio, err_dem = c.ratio[used], c.ratio_err[used]
        err_fit = np.abs(ratio) * rel
        reg = region[used]
        stats = {r: _stat(ratio[reg == r], err_dem[reg == r], err_fit[reg == r], nu[reg == r])
                 for r in LOCALITY_REGIONS}
        stats["all"] = _stat(ratio, err_dem, err_fit, nu)
        out[el] = LocalityElement(el, test.y[used], nu, test.theta[used], reg, ratio, err_dem, err_fit,
                                  np.hypot(err_dem, err_fit), stats)
    return out
