"""The band centreline y_c(x) of a density field ν(x, y): one finder for the DEM and the continuum.

:func:`fit_columns` takes ν on x-columns × y-slabs and fits the periodic Fourier centreline described in
:mod:`shearstudy.dem.band` (smoothing in y, the band's position per column, the band test, the least-squares
fit with the column-width correction); :class:`Centreline` is the result.  The DEM bins its particles into
columns first (:func:`shearstudy.dem.band.centreline`); the continuum hydro passes its cell averages
(:func:`centreline_of_field`).  Pure numpy: neither the DEM nor the theory side is imported here.

Units: lengths σ, x ∈ [0, L) periodic, y ∈ [−Δ/2, Δ/2].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import gaussian_filter1d

from shearstudy.checks import integer, number
from shearstudy.errors import InputError

DEFAULTS = {"column": 6.0, "bin": 1.0, "smooth": 3.0, "modes": 3, "method": "centroid",
            "min_contrast": 2.5, "clip": 3.5}


# -- centreline -------------------------------------------------------------------------------------------
@dataclass
class Centreline:
    """A fitted band centreline y_c(x) = ȳ + Σ Re[c_m e^{2πimx/L}] (σ), with the column data it came from.

    Attributes
    ----------
    length, height : L and Δ, units σ.
    coeffs : complex (M+1,): coeffs[0] = ȳ (real), coeffs[m] = c_m; NaN when there is no band.
    has_band : whether a band was found (module docstring); otherwise every derived value is NaN.
    contrast : median over columns of ν_max / ν_column-mean (1 for a flat profile).
    column_x, column_y, column_nu : column centres (σ), band position per column (σ) and the
        smoothed peak ν per column; column_used marks the columns that entered the fit.
    settings : the parameters of :func:`centreline`.
    """

    length: float
    height: float
    coeffs: np.ndarray
    has_band: bool = True
    contrast: float = float("nan")
    column_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    column_y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    column_nu: np.ndarray = field(default_factory=lambda: np.zeros(0))
    column_used: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    settings: dict = field(default_factory=dict)

    @classmethod
    def flat(cls, y0: float, length: float, height: float) -> "Centreline":
        """A straight centreline at height ``y0`` (σ)."""
        return cls(float(length), float(height), np.array([y0], complex))

    @classmethod
    def from_modes(cls, mean: float, modes, length: float, height: float) -> "Centreline":
        """A centreline with mean height ``mean`` and complex mode amplitudes ``modes`` (c_1, c_2, …).

        A sin(2πm x/L) is c_m = −iA; A cos(2πm x/L) is c_m = A.
        """
        return cls(float(length), float(height), np.concatenate([[mean], np.asarray(modes, complex)]))

    # -- the curve -------------------------------------------------------------------
    def _k(self) -> np.ndarray:
        return 2 * np.pi * np.arange(self.coeffs.size) / self.length

    def evaluate_with_slope(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(y_c, dy_c/dx) at ``x``: Re Σ c_m e^{ik_m x} and Re Σ i k_m c_m e^{ik_m x}, k_m = 2πm/L.

        e^{ik_m x} = (e^{ik_1 x})^m by repeated multiplication: one complex exponential per point instead of
        one sine and cosine per point and mode (the worker evaluates the centreline at every disk at every
        sample); the two agree to round-off."""
        x = np.asarray(x, float)
        k1 = 2 * np.pi / self.length
        z1 = np.exp(1j * k1 * x)
        z = np.ones(x.shape, complex)
        curve, slope = np.zeros(x.shape, complex), np.zeros(x.shape, complex)
        for m in range(1, self.coeffs.size):
            z = z * z1
            curve += self.coeffs[m] * z
            slope += (1j * k1 * m * self.coeffs[m]) * z
        return float(np.real(self.coeffs[0])) + curve.real, slope.real

    def evaluate(self, x) -> np.ndarray:
        """y_c at ``x`` (σ); NaN without a band."""
        return self.evaluate_with_slope(x)[0]

    def slope(self, x) -> np.ndarray:
        """dy_c/dx at ``x`` (dimensionless)."""
        return self.evaluate_with_slope(x)[1]

    def ytilde(self, x, y) -> np.ndarray:
        """Normal distance ỹ (σ) of the points (x, y) from the centreline: (y − y_c)/√(1 + y_c′²)."""
        return self.ytilde_with_slope(x, y)[0]

    def ytilde_with_slope(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """(ỹ, y_c′) at the points (x, y): :meth:`ytilde` and the slope it was taken with, one evaluation."""
        yc, dy = self.evaluate_with_slope(x)
        return (np.asarray(y, float) - yc) / np.sqrt(1.0 + dy**2), dy

    def edges_inside(self, edges, xs) -> np.ndarray:
        """Whether each curve y = y_c + ỹ √(1 + y_c′²) of the ỹ values ``edges`` (σ) stays inside the channel
        −Δ/2 ≤ y ≤ Δ/2 at every x of ``xs`` (σ); a slab between two edges is inside when both are."""
        yc, dy = self.evaluate_with_slope(xs)
        y = yc[None, :] + np.asarray(edges, float)[:, None] * np.sqrt(1.0 + dy**2)[None, :]
        half = self.height / 2
        return np.all((y >= -half) & (y <= half), axis=1)

    @property
    def mean(self) -> float:
        """Mean height ȳ of the centreline over x, σ."""
        return float(np.real(self.coeffs[0]))

    @property
    def modes(self) -> np.ndarray:
        """Complex amplitudes c_m, m = 1 … M (σ)."""
        return self.coeffs[1:].copy()

    @property
    def amplitude(self) -> float:
        """Half the peak-to-peak excursion of y_c over x, σ (A for ȳ + A sin kx); 0 if flat."""
        if not self.has_band:
            return float("nan")
        if self.coeffs.size == 1:
            return 0.0
        xs = np.linspace(0.0, self.length, 64 * self.coeffs.size, endpoint=False)
        y = self.evaluate(xs)
        return float(0.5 * (y.max() - y.min()))

    @property
    def dominant_mode(self) -> int:
        """m of the largest |c_m| (0 for a flat or absent band)."""
        if not self.has_band or self.coeffs.size == 1:
            return 0
        return int(np.argmax(np.abs(self.coeffs[1:]))) + 1

    @property
    def wavelength(self) -> float:
        """L / dominant_mode, σ (inf for a flat centreline, NaN without a band)."""
        if not self.has_band:
            return float("nan")
        m = self.dominant_mode
        return self.length / m if m else float("inf")


def _smooth_y(nu: np.ndarray, width_bins: float) -> np.ndarray:
    """Gaussian smoothing along the last axis, normalised by the kernel weight inside the channel."""
    if width_bins <= 0:
        return nu
    num = gaussian_filter1d(nu, width_bins, axis=-1, mode="constant", cval=0.0)
    den = gaussian_filter1d(np.ones(nu.shape[-1]), width_bins, mode="constant", cval=0.0)
    return num / den


def _column_positions(s: np.ndarray, raw: np.ndarray, yb: np.ndarray, method: str) -> np.ndarray:
    """Band position (σ) in every column (rows) from the smoothed ``s`` and raw profiles on slab centres ``yb``."""
    ncol, ny = s.shape
    rows = np.arange(ncol)
    j = np.argmax(s, axis=1)
    if method == "parabola":
        jj = np.clip(j, 1, ny - 2)
        sm, s0, sp = s[rows, jj - 1], s[rows, jj], s[rows, jj + 1]
        den = sm - 2 * s0 + sp
        with np.errstate(invalid="ignore", divide="ignore"):
            d = np.where(den < 0, 0.5 * (sm - sp) / den, 0.0)
        inner = (j > 0) & (j < ny - 1)
        return yb[j] + np.where(inner, np.clip(d, -0.5, 0.5), 0.0) * (yb[1] - yb[0])
    bg = np.percentile(s, 10, axis=1)
    thr = bg + 0.5 * (s[rows, j] - bg)
    above = s > thr[:, None]
    above[rows, j] = True
    idx = np.arange(ny)
    # the contiguous run of slabs above the threshold that contains the maximum
    last_below = np.maximum.accumulate(np.where(above, -1, idx[None, :]), axis=1)[rows, j]
    next_below = np.minimum.accumulate(np.where(above, ny, idx[None, :])[:, ::-1], axis=1)[:, ::-1][rows, j]
    run = (idx[None, :] > last_below[:, None]) & (idx[None, :] < next_below[:, None])
    w = np.where(run, np.clip(raw - bg[:, None], 0.0, None), 0.0)
    tot = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(tot > 0, (w * yb[None, :]).sum(axis=1) / tot, yb[j])


def _max_modes(L: float, column: float) -> int:
    """The most Fourier modes a fit over the x-columns (about ``column`` σ each) of a box of length ``L`` can
    take: (n_columns − 1) / 2, so that the fit has no more unknowns than columns."""
    return (max(1, int(round(L / column))) - 1) // 2


def resolvable_modes(L: float, column: float = DEFAULTS["column"], modes: int = DEFAULTS["modes"]) -> int:
    """The number of Fourier modes a box of length ``L`` (σ) resolves with x-columns ``column`` wide: at most
    ``modes`` and at most :func:`_max_modes` (a dense narrow box, e.g. N = 1000 at ν̄ = 0.35 in Δ = 60σ, is
    only about six columns long)."""
    return min(int(modes), _max_modes(L, column))


def fit_columns(nu, L: float, height: float, hb: float, smooth: float, modes: int, method: str, min_contrast: float,
                max_jump: float, clip: float, settings: dict) -> Centreline:
    """The centreline from ν on x-columns × y-slabs (``nu`` shaped (n_columns, n_slabs); columns tile [0, L),
    slabs of height ``hb`` tile [−Δ/2, Δ/2]), arguments already checked (:func:`shearstudy.dem.band.centreline`
    for particles, :func:`centreline_of_field` for a continuum field): smoothing, column positions, the band test
    and the Fourier fit of :mod:`shearstudy.dem.band`'s docstring."""
    ncol, ny = nu.shape
    cw = L / ncol
    yb = -height / 2 + hb * (np.arange(ny) + 0.5)
    xc = cw * (np.arange(ncol) + 0.5)
    s = _smooth_y(nu, smooth / hb)

    col_mean = nu.mean(axis=1)
    peak = s.max(axis=1)
    filled = col_mean > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(filled, peak / col_mean, 0.0)
    contrast = float(np.median(ratio))
    yc = np.where(filled, _column_positions(s, nu, yb, method), np.nan)

    jumps = np.abs(yc - np.roll(yc, 1))
    jumps = jumps[np.isfinite(jumps)]
    median_jump = float(np.median(jumps)) if jumps.size else float("inf")
    used = filled.copy()
    nfit = 2 * modes + 1
    has_band = contrast >= min_contrast and median_jump <= max_jump and used.sum() >= nfit
    coeffs = np.full(modes + 1, np.nan, complex)
    if has_band:
        k = 2 * np.pi * np.arange(1, modes + 1) / L
        A = np.column_stack([np.ones(ncol)] + [f(kk * xc) for kk in k for f in (np.cos, np.sin)])

        def fit(mask):
            sol, *_ = np.linalg.lstsq(A[mask], yc[mask], rcond=None)
            return sol

        sol = fit(used)
        if clip > 0:
            res = yc - A @ sol
            mad = 1.4826 * np.median(np.abs(res[used] - np.median(res[used])))
            if mad > 0:
                keep = used & (np.abs(res) <= clip * mad)
                if keep.sum() >= nfit and keep.sum() < used.sum():
                    used = keep
                    sol = fit(used)
        coeffs = np.empty(modes + 1, complex)
        coeffs[0] = sol[0]
        m = np.arange(1, modes + 1)
        coeffs[1:] = (sol[1::2] - 1j * sol[2::2]) / np.sinc(m * cw / L)
    return Centreline(L, height, coeffs, bool(has_band), contrast, xc, yc, peak, used, settings)


def centreline_of_field(nu, L: float, height: float, smooth: float = DEFAULTS["smooth"], modes: int = DEFAULTS["modes"],
                        method: str = DEFAULTS["method"], min_contrast: float = DEFAULTS["min_contrast"],
                        max_jump: float | None = None, clip: float = DEFAULTS["clip"]) -> Centreline:
    """The centreline of a continuum ν(x, y) given as cell averages on a uniform grid, shape (n_x, n_y), the cells
    tiling [0, L) × [−Δ/2, Δ/2] (σ): the cells are the columns and slabs of :func:`fit_columns` (so its
    column-width correction undoes the cell averaging).  Other arguments as :func:`shearstudy.dem.band.centreline`."""
    try:
        nu = np.asarray(nu, dtype=float)
    except (TypeError, ValueError):
        raise InputError("nu must be an array of numbers") from None
    if nu.ndim != 2 or nu.shape[1] < 3 or not np.all(np.isfinite(nu)):
        raise InputError(f"nu must be a finite 2D array (n_x, n_y) with n_y >= 3 (got shape {nu.shape})")
    L = number(L, "L", 0.0, lo_open=True)
    height = number(height, "height", 0.0, lo_open=True)
    smooth = number(smooth, "smooth", 0.0)
    min_contrast = number(min_contrast, "min_contrast", 0.0)
    clip = number(clip, "clip", 0.0)
    max_jump = height / 10 if max_jump is None else number(max_jump, "max_jump", 0.0, lo_open=True)
    if method not in ("centroid", "parabola"):
        raise InputError(f"method must be 'centroid' or 'parabola' (got {method!r})")
    ncol, ny = nu.shape
    modes = integer(modes, "modes", 0, (ncol - 1) // 2)
    settings = {"column": L / ncol, "bin": height / ny, "smooth": smooth, "modes": modes, "method": method,
                "min_contrast": min_contrast, "max_jump": max_jump, "clip": clip}
    return fit_columns(nu, L, height, height / ny, smooth, modes, method, min_contrast, max_jump, clip, settings)
