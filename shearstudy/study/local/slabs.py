"""Slab operations of the local continuum tests (:mod:`shearstudy.study.local`): window averages with
batch-means errors, gradients (Eq. 28), error propagation, the slab regions and the region statistics, and the
constants the tests share."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from shearstudy.checks import integer, number
from shearstudy.errors import InputError


#: the constitutive elements :func:`constitutive_test` compares
ELEMENTS = ("pressure", "viscosity", "conductivity", "loss", "contact")
#: the slab classes of :func:`classify_slabs`
REGIONS = ("dense", "dilute", "wall")
#: closures compared by default (names of :data:`shearstudy.theory.kinetic.CLOSURES`)
DEFAULT_CLOSURES = ("paper", "enskog", "garzo-dufty")
#: default width of the wall layer: slab centres closer than this to a wall crest [σ]
WALL_LAYER = 5.0
#: default dense-band threshold ν ≥ DENSE_FACTOR × ν̄ (ν̄ the channel mean of the run)
DENSE_FACTOR = 1.2
#: a gradient is resolved where |∂_y f| > N_SIGMA × its error
N_SIGMA = 2.0
#: batches of windows for the error of a steady mean
N_BATCHES = 10
#: a ratio "fails" when its region mean differs from 1 by more than PULL_LIMIT errors
PULL_LIMIT = 3.0
#: one (φ, Φ) "describes" a set of walls when the χ² of their scatter about the weighted mean has p ≥ CONSTANT_P
CONSTANT_P = 0.01

_QUARTER_PI = 0.25 * math.pi  # the π/4 of Eqs. (29) and (32), from m = πρ_pσ²/4


# -- input checks ------------------------------------------------------------------------------------------
# -- elementary operations (pure numpy) --------------------------------------------------------------------
def window_average(x, err=None, weights=None, n_batches: int = N_BATCHES) -> tuple[np.ndarray, np.ndarray]:
    """Mean over windows (axis 0) of ``x`` (n_windows, n_slabs) and its error, per slab.

    Mean: Σ w x / Σ w over the finite windows (w = ``weights``, default 1).  Error: the batch-means error
    (``n_batches`` contiguous batches of windows, fewer if there are fewer windows; the standard error of the
    batch means), but not less than the combined within-window error √Σ(w err)²/Σw of ``err``.  One window:
    its own ``err``.  Units those of ``x``.
    """
    x = np.atleast_2d(np.asarray(x, float))
    nw = x.shape[0]
    if nw < 1:
        raise InputError("x must hold at least one window")
    nb = integer(n_batches, "n_batches", 2)
    w = np.ones_like(x) if weights is None else np.broadcast_to(np.asarray(weights, float), x.shape).copy()
    ok = np.isfinite(x) & np.isfinite(w) & (w > 0)
    wx = np.where(ok, w, 0.0)
    sw = wx.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(sw > 0, (wx * np.where(ok, x, 0.0)).sum(axis=0) / np.where(sw > 0, sw, 1.0), np.nan)
        within = np.full(x.shape[1], np.nan)
        if err is not None:
            e = np.atleast_2d(np.asarray(err, float))
            eok = ok & np.isfinite(e)
            quad = np.sqrt((np.where(eok, wx * e, 0.0) ** 2).sum(axis=0))
            within = np.where(sw > 0, quad / np.where(sw > 0, sw, 1.0), np.nan)
            within = np.where(eok.sum(axis=0) == ok.sum(axis=0), within, np.nan)
        scatter = np.full(x.shape[1], np.nan)
        nb = min(nb, nw)
        if nb >= 2:
            parts = np.array_split(np.arange(nw), nb)
            bm = np.array([(wx[p] * np.where(ok[p], x[p], 0.0)).sum(axis=0) / wx[p].sum(axis=0) for p in parts])
            nfin = np.isfinite(bm).sum(axis=0)
            sd = np.array([np.std(bm[np.isfinite(bm[:, k]), k], ddof=1) if nfin[k] >= 2 else np.nan
                           for k in range(x.shape[1])])
            scatter = sd / np.sqrt(np.maximum(nfin, 1))
    return mean, np.fmax(scatter, within)


def contact_scale(nu, theta, ebar):
    """½(1+ē)ν²θ [ρ_pU²/4]: the collisional P_yy of hard disks per unit contact value g (the collisional part
    of Eq. (21)'s pθ with the contact law's normal restitution ē; docs/physics.md §8), so that
    g_eff = P^c_yy / contact_scale."""
    nu = np.asarray(nu, float)
    return 0.5 * (1.0 + ebar) * nu * nu * np.asarray(theta, float)


def slab_gradient(f, f_err, y) -> tuple[np.ndarray, np.ndarray]:
    """∂_y f on the slab centres ``y`` and its error (central difference of Eq. (28); module docstring).

    Interior slabs: (f_{k+1} − f_{k−1})/(y_{k+1} − y_{k−1}) ± √(err_{k+1}² + err_{k−1}²)/(y_{k+1} − y_{k−1});
    first and last slab one-sided over the neighbour.  Units: those of f per σ.
    """
    f, e, y = (np.asarray(a, float) for a in (f, f_err, y))
    if f.ndim != 1 or f.shape != e.shape or f.shape != y.shape or f.size < 2:
        raise InputError(f"f, f_err and y must be 1D arrays of one length ≥ 2 (got shapes {f.shape}, {e.shape}, "
                         f"{y.shape})")
    if np.any(np.diff(y) <= 0):
        raise InputError("y must increase strictly (slab centres from bottom to top)")
    g, ge = np.empty_like(f), np.empty_like(f)
    if f.size > 2:
        dy = y[2:] - y[:-2]
        g[1:-1] = (f[2:] - f[:-2]) / dy
        ge[1:-1] = np.hypot(e[2:], e[:-2]) / dy
    for k, (a, b) in ((0, (0, 1)), (-1, (-2, -1))):
        g[k] = (f[b] - f[a]) / (y[b] - y[a])
        ge[k] = math.hypot(e[a], e[b]) / (y[b] - y[a])
    return g, ge


def propagate(fn: Callable, values: Mapping[str, np.ndarray], errors: Mapping[str, np.ndarray]
              ) -> tuple[np.ndarray, np.ndarray]:
    """``fn(**values)`` and its first-order error for independent errors ``errors`` of some of the inputs.

    σ_f² = Σ_i (∂f/∂x_i σ_i)², the derivatives by central differences with a step 10⁻⁶ of the input's scale.
    """
    vals = {k: np.asarray(v, float) for k, v in values.items()}
    base = np.asarray(fn(**vals), float)
    var = np.zeros(np.broadcast(base, *[np.asarray(e, float) for e in errors.values()]).shape)
    for name, err in errors.items():
        x = vals[name]
        err = np.asarray(err, float)
        d = 1e-6 * np.maximum(np.abs(x), np.abs(err))
        d = np.where(d > 0, d, 1e-12)
        up, dn = dict(vals), dict(vals)
        up[name], dn[name] = x + d, x - d
        with np.errstate(invalid="ignore", divide="ignore"):
            deriv = (np.asarray(fn(**up), float) - np.asarray(fn(**dn), float)) / (2.0 * d)
        var = var + (deriv * err) ** 2
    return base, np.sqrt(var)


def classify_slabs(y, nu, height: float, wall_layer: float, nu_dense: float, centre: float = 0.0) -> np.ndarray:
    """Region of every slab (:data:`REGIONS`): ``wall`` if its centre lies within ``wall_layer`` σ of a wall crest
    (Δ/2 − |y − c| < wall_layer, Δ = ``height`` the channel between the crests, c = ``centre`` its middle; 0 gives
    no wall layer, as the band frame has none), else ``dense`` if ν ≥ ``nu_dense``, else ``dilute``."""
    y, nu = np.asarray(y, float), np.asarray(nu, float)
    height = number(height, "height", 0.0, math.inf, lo_open=True)
    wall_layer = number(wall_layer, "wall_layer", 0.0, height / 2)
    nu_dense = number(nu_dense, "nu_dense", 0.0, 1.0, lo_open=True)
    out = np.where(nu >= nu_dense, "dense", "dilute").astype(object)
    out[height / 2 - np.abs(y - float(centre)) < wall_layer] = "wall"
    return out.astype(str)


@dataclass(frozen=True)
class RegionStat:
    """Ratios measured/closure of one element in one region.

    ``n`` slabs; ``mean`` ± ``mean_err`` (the larger of the slab scatter s/√n and √Σerr²/n; one slab: its error);
    ``median`` ± ``median_err`` = √(π/2)·``mean_err`` (its asymptotic error for Gaussian scatter); ``pull`` =
    (mean − 1)/mean_err; ``verdict`` ``"consistent"`` (|pull| ≤ :data:`PULL_LIMIT`), ``"fails"`` or
    ``"no slabs"``.  Units [1].
    """

    n: int
    mean: float
    mean_err: float
    median: float
    median_err: float
    pull: float
    verdict: str


def region_stat(ratio, ratio_err) -> RegionStat:
    """:class:`RegionStat` of the finite ratios (and errors) given."""
    r, e = np.asarray(ratio, float).ravel(), np.asarray(ratio_err, float).ravel()
    ok = np.isfinite(r) & np.isfinite(e)
    r, e = r[ok], e[ok]
    n = int(r.size)
    nan = float("nan")
    if n == 0:
        return RegionStat(0, nan, nan, nan, nan, nan, "no slabs")
    mean = float(r.mean())
    within = float(math.sqrt(np.sum(e * e)) / n)
    err = max(float(r.std(ddof=1) / math.sqrt(n)), within) if n >= 2 else float(e[0])
    pull = (mean - 1.0) / err if err > 0 else (0.0 if mean == 1.0 else math.copysign(math.inf, mean - 1.0))
    return RegionStat(n, mean, err, float(np.median(r)), math.sqrt(math.pi / 2) * err, float(pull),
                      "consistent" if abs(pull) <= PULL_LIMIT else "fails")
