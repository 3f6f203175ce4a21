"""The dense band's own frame: its centreline, profiles across it, and its motion.

In the DEM the gas collapses into one dense band (ν up to ~0.8, 20–40σ wide) that undulates
along x by tens of σ and wanders in y, so the x-averaged profile (:mod:`shearstudy.profiles`)
smears it.  This module measures the band where it is.

Units are the paper's (Eq. 19): lengths σ, time 2σ/U, velocity U/2 (u = 2v/U), temperature U²/8
(θ = 8T/U²).  Positions are passed in σ with x ∈ [0, L) (periodic; other values are wrapped) and
y ∈ [−Δ/2, Δ/2] (Δ = ``height``); velocities in the simulation's unit together with the wall
speed U, as :class:`~shearstudy.profiles.ProfileAccumulator` takes them.

Centreline (:func:`centreline`)
    ν(x, y) is coarse-grained on ``column``-wide x-columns (default 6σ, rounded so that an integer
    number tiles L) and ``bin``-high slabs (default 1σ), smoothed in y by a Gaussian of standard
    deviation ``smooth`` (default 3σ; edge-normalised, so the walls do not depress it).  In each
    column the band position is either (``method="centroid"``, default) the centroid, weighted by
    the unsmoothed ν − ν_bg (clipped at 0), of the contiguous run of slabs around the maximum where
    the smoothed ν exceeds ν_bg + ½(ν_max − ν_bg), ν_bg being the 10th percentile of the column's
    smoothed ν (the middle of the band's half-maximum width: robust for flat-topped dense bands
    and for a band against a wall; a Gaussian band 2.5 s from a wall comes out ≈ 0.15σ towards
    the wall), or
    (``method="parabola"``) the vertex of the parabola through the maximum and its two
    neighbours.  A truncated Fourier series y_c(x) = ȳ + Σ_{m=1}^{M} Re[c_m e^{i k_m x}],
    k_m = 2πm/L, is fitted to the column values by least squares (one pass rejecting columns
    more than ``clip`` robust standard deviations off), and each c_m is divided by
    sinc(m w/L) to undo the averaging over a column of width w.  Reported: ``mean`` ȳ,
    ``amplitude`` = ½ (max − min) of the fitted y_c over x (A for a pure sinusoid A sin kx),
    ``modes`` c_m (|c_m| is the amplitude of mode m), ``dominant_mode`` argmax |c_m| and
    ``wavelength`` L / dominant_mode.
    No band: ``has_band`` is False (and mean, amplitude, wavelength, modes are NaN) unless both
    (i) the median over columns of ν_max / ν_column-mean is ≥ ``min_contrast`` (default 2.5; a
    uniform random gas of ν̄ = 0.121, N = 5000 gives ≈ 1.8) and (ii) the median jump of the
    column positions between neighbouring columns is ≤ ``max_jump`` (default Δ/10; positions of
    a uniform gas jump by ≈ 0.3 Δ).

Band frame (:class:`BandFrameAccumulator`)
    ỹ = (y − y_c(x)) / √(1 + y_c′(x)²), the distance from the centreline along its local normal
    (exact for a locally straight band).  ỹ slabs of width ``bin`` cover [−span, span] (default
    span 1.2 Δ, so any centreline in the channel fits), with edges at integer multiples of
    ``bin`` (so runs share one lattice).  Raw moments per slab and frame, as in the x-averaged
    accumulator: count, Σv_x, Σv_y, Σv_x², Σv_y², plus the accessible area of the slab: at each
    x the channel spans ỹ ∈ [(−Δ/2 − y_c)/s, (Δ/2 − y_c)/s], s = √(1 + y_c′²), and a strip of
    normal width dỹ has area s dỹ dx, so the slab area is Σ_x s dx · |slab ∩ accessible range|
    (on an x grid of ``area_dx``, default 0.5σ).  Summed over slabs it is L Δ exactly.  Then
    ν = Σ count · πd²/4 / Σ area (sums over the frames of a window), right also where only part
    of the columns reach; u, θ as in :class:`~shearstudy.profiles.ProfileAccumulator` (Eq. 11,
    relative to the slab's mean flow), from the lab-frame velocity components (not rotated to
    the band's tangent).  Errors from the scatter of ``blocks`` blocks per window.  Slabs never
    accessible in any window are dropped; in a window where a slab is not accessible its fields
    are NaN.  Frames whose centreline has no band are skipped (counted in ``meta["skipped"]``);
    a window with no band frame is all NaN, so windows stay aligned with the x-averaged ones.

Seed ensemble (:func:`average_band_frame`)
    As :func:`shearstudy.study.measurements.ensemble` averages the x-averaged profiles: within a
    seed, the windows in [t0, t1] are averaged with ν plain and u_x, u_y, θ weighted by ν (per
    particle); the seeds are then averaged plainly (``seed_weighting="plain"``, as ``ensemble``
    does) or with ν weights (``"nu"``); the error is the seed-to-seed standard error for ≥ 2
    seeds, else the block error of the one seed's windows.

Band motion
    :func:`drift`: OLS slope of y_c(t), σ/(2σ/U), with the correlated error of
    :func:`shearstudy.stats.trend` (``model="stationary"``: y_c fluctuates about the line) or the
    random-walk error √(12 D / (5 T)) + trend error in quadrature (``model="diffusive"``; the exact
    OLS-slope variance for a Brownian path of duration T).  :func:`diffusion`: D from
    MSD(τ) = 2 D τ + b (1D; b absorbs the position noise) of the drift-removed y_c, fitted over
    lags ``lag_min`` … ``lag_max`` samples in each of ``n_blocks`` segments; D = mean over the
    segments, error = their standard error; units σ²/(2σ/U).  :func:`structure_factor`:
    S(k) = |Σ_j e^{i k x_j}|² / N for k = 2πm/L, m = 1 … modes (averaged over frames if x is 2D);
    an ideal uniform random gas has ⟨S⟩ = 1 at every k.  :func:`kymograph`: ν(y, t) of a
    Profiles series for a figure.  :func:`profile_width`: full width at half maximum of a profile.

Cost (5000 disks, L = Δ = 180σ, wall clock on a 2-core machine loaded by LAMMPS runs):
:func:`centreline` ≈ 1.5 ms per frame (``"parabola"`` ≈ 1 ms); :meth:`BandFrameAccumulator.add`
≈ 1.5–4 ms per frame given the centreline; :meth:`~BandFrameAccumulator.profiles` only stacks the
fields derived at each :meth:`~BandFrameAccumulator.close_window`; :func:`diffusion` ≈ 10 ms for
20 000 samples.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np

from shearstudy import stats
from shearstudy.checks import integer, number
from shearstudy.errors import InputError
from shearstudy.bandline import (DEFAULTS, Centreline, _max_modes, fit_columns,  # noqa: F401  (re-exported)
                                 resolvable_modes)
from shearstudy.profiles import FIELDS, Profiles, flow_fields

# -- validation helpers ----------------------------------------------------------------------------------
def _array(a, name: str, n: int | None = None) -> np.ndarray:
    try:
        out = np.asarray(a, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers") from None
    if n is not None and out.size != n:
        raise InputError(f"{name} must have the same length as x ({n}; got {out.size})")
    if not np.all(np.isfinite(out)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    return out


# -- centreline (the fit itself is shearstudy.bandline's, shared with the continuum) ------------------------
class CentrelineSmoother:
    """An exponential moving average of the centreline over ``time`` (2σ/U): the band's own slowly moving frame.

    One sample's fit follows the density noise of that sample (its mean height jumps by ~1σ from one sample to
    the next in the paper scenes, while the band itself moves ~1σ in hundreds of time units).  :meth:`update`
    moves the average coefficients towards each new fit by 1 − e^{−Δt/time}; fits without a band leave it as it
    is.  ``time = 0`` returns each fit itself.
    """

    def __init__(self, time: float):
        self.time = number(time, "band_frame_time", 0.0)
        self.t: float | None = None
        self.current: Centreline | None = None

    def update(self, t: float, cl: Centreline) -> Centreline | None:
        """The smoothed centreline after the fit ``cl`` at time ``t``; None until a band has been seen."""
        if self.time == 0.0:
            return cl if cl.has_band else None
        if not cl.has_band:
            return self.current
        if self.current is None or self.current.coeffs.size != cl.coeffs.size:
            self.current, self.t = cl, float(t)
            return cl
        w = 1.0 - math.exp(-max(float(t) - self.t, 0.0) / self.time)
        self.current = Centreline(cl.length, cl.height, self.current.coeffs + w * (cl.coeffs - self.current.coeffs))
        self.t = float(t)
        return self.current


def centreline(x, y, L: float, height: float, column: float = DEFAULTS["column"], bin: float = DEFAULTS["bin"],
               smooth: float = DEFAULTS["smooth"], modes: int = DEFAULTS["modes"], method: str = DEFAULTS["method"],
               diameter: float = 1.0, min_contrast: float = DEFAULTS["min_contrast"], max_jump: float | None = None,
               clip: float = DEFAULTS["clip"]) -> Centreline:
    """The band centreline from particle positions (module docstring for the algorithm).

    Parameters
    ----------
    x, y : particle centres, σ (x periodic over L, wrapped into [0, L); y ∈ [−Δ/2, Δ/2], values
        outside are counted in the wall slabs).  Pass several frames concatenated to average them.
    L, height : box length and channel height Δ, σ.
    column : x-column width, σ (rounded to tile L; at least 2·modes + 1 columns are needed).
    bin : slab height, σ.  smooth : Gaussian smoothing width in y, σ (0: none).
    modes : number M of Fourier modes of the fit (≥ 0; 0 fits a flat line).
    method : ``"centroid"`` or ``"parabola"`` (per-column refinement).
    diameter : particle diameter d, σ (area πd²/4 per particle).
    min_contrast, max_jump : band detection thresholds (max_jump in σ, default Δ/10).
    clip : outlier rejection of columns, in robust standard deviations (0: none).
    """
    L = number(L, "L", 0.0, lo_open=True)
    height = number(height, "height", 0.0, lo_open=True)
    column = number(column, "column", 0.0, lo_open=True)
    bin = number(bin, "bin", 0.0, lo_open=True)
    smooth = number(smooth, "smooth", 0.0)
    diameter = number(diameter, "diameter", 0.0, lo_open=True)
    min_contrast = number(min_contrast, "min_contrast", 0.0)
    clip = number(clip, "clip", 0.0)
    max_jump = height / 10 if max_jump is None else number(max_jump, "max_jump", 0.0, lo_open=True)
    if method not in ("centroid", "parabola"):
        raise InputError(f"method must be 'centroid' or 'parabola' (got {method!r})")
    if column > L:
        raise InputError(f"column must be in (0, L = {L:g}] (got {column:g})")
    if bin > height / 3:
        raise InputError(f"bin must be in (0, height/3 = {height / 3:g}] (got {bin:g})")
    ncol = max(1, int(round(L / column)))
    modes = integer(modes, "modes", 0, _max_modes(L, column))
    xa = _array(x, "x")
    ya = _array(y, "y", xa.size)
    settings = {"column": L / ncol, "bin": bin, "smooth": smooth, "modes": modes, "method": method,
                "min_contrast": min_contrast, "max_jump": max_jump, "clip": clip}

    cw = L / ncol
    ny = max(3, int(round(height / bin)))
    hb = height / ny
    ic = np.clip((np.mod(xa, L) / cw).astype(int), 0, ncol - 1)
    iy = np.clip(np.floor((ya + height / 2) / hb).astype(int), 0, ny - 1)
    counts = np.bincount(ic * ny + iy, minlength=ncol * ny).reshape(ncol, ny).astype(float)
    nu = counts * (np.pi * diameter**2 / 4) / (cw * hb)
    return fit_columns(nu, L, height, hb, smooth, modes, method, min_contrast, max_jump, clip, settings)


_fit_centreline = centreline  # the name ``centreline`` is also an argument of BandFrameAccumulator.add


def profile_width(y, nu) -> float:
    """Full width at half maximum (σ) of the profile ``nu`` on slab centres ``y`` (σ), above its minimum.

    The half-maximum crossings nearest the maximum are interpolated linearly; NaN slabs are
    ignored.  A Gaussian of standard deviation s gives 2√(2 ln 2) s; a top-hat of width W gives W.
    """
    y = np.asarray(y, float)
    v = np.asarray(nu, float)
    ok = np.isfinite(v)
    y, v = y[ok], v[ok]
    if v.size < 3:
        return float("nan")
    j = int(np.argmax(v))
    base = float(v.min())
    half = base + 0.5 * (v[j] - base)
    if v[j] <= base:
        return float("nan")
    lo = j
    while lo > 0 and v[lo - 1] > half:
        lo -= 1
    hi = j
    while hi < v.size - 1 and v[hi + 1] > half:
        hi += 1
    left = y[lo] if lo == 0 else y[lo - 1] + (half - v[lo - 1]) / (v[lo] - v[lo - 1]) * (y[lo] - y[lo - 1])
    right = y[hi] if hi == v.size - 1 else y[hi] + (v[hi] - half) / (v[hi] - v[hi + 1]) * (y[hi + 1] - y[hi])
    return float(right - left)


def _ramp(e: np.ndarray, knots: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Σ_{knots_i < e} w_i (e − knots_i) at every ``e``, by sorting and prefix sums."""
    o = np.argsort(knots)
    k, ww = knots[o], w[o]
    cw = np.concatenate([[0.0], np.cumsum(ww)])
    cwk = np.concatenate([[0.0], np.cumsum(ww * k)])
    n = np.searchsorted(k, e, side="left")
    return cw[n] * e - cwk[n]


# -- band-frame profiles -------------------------------------------------------------------------------------
class BandFrameAccumulator:
    """Profiles of ν, u_x, u_y, θ against the distance ỹ from the band centreline (module docstring).

    Parameters
    ----------
    height, length : channel height Δ and box length L, σ.
    bin : ỹ slab width, σ.  span : ỹ range [−span, span], σ (default 1.2 Δ).
    diameter : particle diameter d, σ.  U : wall speed in the simulation's velocity unit.
    blocks : blocks per window for the standard errors.
    area_dx : x spacing (σ) of the grid on which the accessible area is integrated.
    centreline_kw : keyword arguments of :func:`centreline` used when :meth:`add` gets no centreline.
    """

    def __init__(self, height: float, length: float, bin: float = 1.0, span: float | None = None,
                 diameter: float = 1.0, U: float = 1.0, blocks: int = 5, area_dx: float = 0.5,
                 centreline_kw: dict | None = None):
        self.height = number(height, "height", 0.0, lo_open=True)
        self.length = number(length, "length", 0.0, lo_open=True)
        self.bin = number(bin, "bin", 0.0, lo_open=True)
        span = 1.2 * self.height if span is None else number(span, "span", 0.0, lo_open=True)
        if span < self.height / 2:
            raise InputError(f"span must be ≥ height/2 = {self.height / 2:g} (got {span:g})")
        self.U = number(U, "U", 0.0, lo_open=True)
        self.blocks = integer(blocks, "blocks", 1)
        self.area = np.pi * number(diameter, "diameter", 0.0, lo_open=True) ** 2 / 4.0
        n = int(math.ceil(span / self.bin - 1e-9))
        self.y_edges = self.bin * np.arange(-n, n + 1, dtype=float)
        self.nbins = self.y_edges.size - 1
        nx = max(8, int(math.ceil(self.length / number(area_dx, "area_dx", 0.0, lo_open=True))))
        self._xs = (np.arange(nx) + 0.5) * self.length / nx
        self._dx = self.length / nx
        self.centreline_kw = dict(centreline_kw or {})
        self._frames: list[np.ndarray] = []
        self._skipped = 0
        self._windows: list[dict] = []  # per closed window: t0, t1, fields, errors, area, frames, skipped

    @property
    def x_grid(self) -> np.ndarray:
        """The x points (σ) on which accessible areas are integrated (every ``area_dx``)."""
        return self._xs

    # -- one frame ---------------------------------------------------------------------
    def accessible_area(self, cl: Centreline) -> np.ndarray:
        """Area (σ²) of each ỹ slab inside the channel for centreline ``cl``; sums to L Δ."""
        yc, dy = cl.evaluate_with_slope(self._xs)
        s = np.sqrt(1.0 + dy**2)
        lo = (-self.height / 2 - yc) / s
        hi = (self.height / 2 - yc) / s
        w = s * self._dx
        # F(e) = Σ_x w · |(−∞, e] ∩ [lo, hi]| = R(e; lo) − R(e; hi), R(e; a) = Σ_{a < e} w (e − a);
        # slab area = F(e_{j+1}) − F(e_j)
        F = _ramp(self.y_edges, lo, w) - _ramp(self.y_edges, hi, w)
        return np.diff(F)

    def ytilde(self, x, y, cl: Centreline) -> np.ndarray:
        """Normal distance ỹ (σ) of the points (x, y) from the centreline ``cl`` (:meth:`Centreline.ytilde`)."""
        return cl.ytilde(x, y)

    def moments(self, x, y, vx, vy, cl: Centreline) -> np.ndarray:
        """Raw moments of one frame: (6, n_bins) = count, Σvx, Σvy, Σvx², Σvy², accessible area (σ²)."""
        xa = np.mod(_array(x, "x"), self.length)
        ya = _array(y, "y", xa.size)
        vx = _array(vx, "vx", xa.size)
        vy = _array(vy, "vy", xa.size)
        yt = self.ytilde(xa, ya, cl)
        idx = np.clip(np.searchsorted(self.y_edges, yt, side="right") - 1, 0, self.nbins - 1)
        out = np.empty((6, self.nbins))
        for k, w in enumerate((None, vx, vy, vx * vx, vy * vy)):
            out[k] = np.bincount(idx, weights=w, minlength=self.nbins)
        out[5] = self.accessible_area(cl)
        return out

    def add(self, t: float, x, y, vx, vy, centreline: Centreline | None = None) -> bool:
        """Add one frame at time ``t`` (2σ/U); returns False (and counts it skipped) if there is no band.

        Without ``centreline`` it is fitted to this frame with ``centreline_kw``.
        """
        cl = centreline
        if cl is None:
            cl = _fit_centreline(x, y, self.length, self.height, **self.centreline_kw)
        if not isinstance(cl, Centreline):
            raise InputError("centreline must be a Centreline (from band.centreline) or None")
        if not cl.has_band:
            self._skipped += 1
            return False
        self._frames.append(self.moments(x, y, vx, vy, cl))
        return True

    @property
    def n_frames(self) -> int:
        """Frames with a band in the open window."""
        return len(self._frames)

    def close_window(self, t_start: float, t_end: float) -> None:
        """Close the open window [t_start, t_end] (2σ/U); a window without band frames is kept (all NaN).

        Its fields and errors are derived now, and only they, the summed accessible area and the
        frame counts are kept, so :meth:`profiles` costs little however many windows there are.
        """
        if self._frames:
            frames = np.array(self._frames)
            nb = min(self.blocks, frames.shape[0])
            chunks = np.array_split(frames, nb, axis=0)
            sums = np.array([c.sum(axis=0) for c in chunks])
            counts = np.array([c.shape[0] for c in chunks])
        else:
            sums, counts = np.zeros((0, 6, self.nbins)), np.zeros(0, int)
        vals, errs = self.window_profile(sums, counts)
        self._windows.append({"t0": float(t_start), "t1": float(t_end), "vals": vals, "errs": errs,
                              "area": sums[:, 5].sum(axis=0) if counts.size else np.zeros(self.nbins),
                              "frames": int(counts.sum()), "skipped": int(self._skipped)})
        self._frames = []
        self._skipped = 0

    # -- fields ------------------------------------------------------------------------
    def fields(self, sums: np.ndarray) -> dict:
        """Fields from raw moments ``sums`` (6, n_bins) summed over frames (NaN where no area)."""
        n, jx, jy, kxx, kyy, area = sums
        with np.errstate(invalid="ignore", divide="ignore"):
            nu = np.where(area > 0, n * self.area / area, np.nan)
        return {"nu": nu, **flow_fields(n, jx, jy, kxx, kyy, self.U)}

    def window_profile(self, sums: np.ndarray, counts: np.ndarray) -> tuple[dict, dict]:
        """Fields of a window and their standard errors from the block scatter."""
        nan = {k: np.full(self.nbins, np.nan) for k in FIELDS}
        if counts.size == 0:
            return nan, dict(nan)
        vals = self.fields(sums.sum(axis=0))
        errs = {k: v.copy() for k, v in nan.items()}
        if counts.size >= 2:
            blk = [self.fields(s) for s in sums]
            for k in FIELDS:
                errs[k] = stats.nansem(np.array([x[k] for x in blk]))
        return vals, errs

    def _keep(self) -> np.ndarray:
        area = np.array([w["area"] for w in self._windows])
        keep = np.flatnonzero(area.max(axis=0) > 0)
        return np.arange(keep[0], keep[-1] + 1) if keep.size else np.arange(0)

    def window_area(self) -> np.ndarray:
        """(n_windows, n_kept_bins) mean accessible area per band frame (σ²) on the slabs of :meth:`profiles`."""
        keep = self._keep()
        rows = [w["area"][keep] / w["frames"] if w["frames"] else np.zeros(keep.size) for w in self._windows]
        return np.array(rows)

    def profiles(self, meta: dict | None = None) -> Profiles:
        """All closed windows as a :class:`Profiles` in the band frame (``meta["frame"] = "band"``)."""
        if not self._windows:
            raise InputError("no closed band-frame window: close_window must be called after add")
        keep = self._keep()
        if keep.size == 0:
            raise InputError("no band-frame window holds a frame with a band")
        W = self._windows
        kw = {k: np.array([w["vals"][k][keep] for w in W]) for k in FIELDS}
        kw.update({k + "_err": np.array([w["errs"][k][keep] for w in W]) for k in FIELDS})
        m = dict(meta or {})
        m.update(frame="band", ytilde="normal distance from the band centreline (sigma)",
                 frames=[w["frames"] for w in W], skipped=[w["skipped"] for w in W],
                 band_bin=self.bin, centreline=dict(self.centreline_kw))
        return Profiles(y_edges=self.y_edges[keep[0]:keep[-1] + 2], t_start=[w["t0"] for w in W],
                        t_end=[w["t1"] for w in W], meta=m, **kw)


# -- seed ensemble ---------------------------------------------------------------------------------------------
def _average_windows(nu: np.ndarray, vals: dict) -> dict:
    """Average over axis 0: ν plain (NaN-skipping), the other fields weighted by ν."""
    w = np.where(np.isfinite(nu), nu, 0.0)
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        out = {"nu": np.nanmean(nu, axis=0)}
        for name, v in vals.items():
            ok = np.isfinite(v) & (w > 0)
            out[name] = np.where(ok, v * w, 0.0).sum(axis=0) / np.where(ok, w, 0.0).sum(axis=0)
    return out


def average_band_frame(profiles: list[Profiles], t0: float | None = None, t1: float | None = None,
                       n_blocks: int = 5, seed_weighting: str = "plain") -> Profiles:
    """Seed-ensemble average of band-frame profiles over the windows inside [t0, t1] (module docstring).

    The seeds' ỹ slabs must have one width and lie on one lattice; the result covers their union
    (NaN where a seed has no slab).  Returns a one-window Profiles with ``meta["frame"] = "band"``.
    """
    if not profiles:
        raise InputError("profiles must be a non-empty list of band-frame Profiles")
    if seed_weighting not in ("plain", "nu"):
        raise InputError(f"seed_weighting must be 'plain' or 'nu' (got {seed_weighting!r})")
    n_blocks = integer(n_blocks, "n_blocks", 1)
    h = float(np.mean(profiles[0].h))
    for p in profiles:
        if not isinstance(p, Profiles):
            raise InputError("profiles must be a list of shearstudy.profiles.Profiles")
        if not np.allclose(p.h, h, rtol=1e-9, atol=1e-12):
            raise InputError(f"profiles must share one slab width (found {float(np.mean(p.h)):g} and {h:g})")
    base = min(float(p.y_edges[0]) for p in profiles)
    offs = [(float(p.y_edges[0]) - base) / h for p in profiles]
    if any(abs(o - round(o)) > 1e-6 for o in offs):
        raise InputError("profiles must lie on one slab lattice (edges differing by whole slabs)")
    offs = [int(round(o)) for o in offs]
    nb_all = max(o + p.y.size for o, p in zip(offs, profiles))
    lo = -math.inf if t0 is None else float(t0)
    hi = math.inf if t1 is None else float(t1)

    per = []
    for o, p in zip(offs, profiles):
        keep = np.flatnonzero((p.t_start >= lo - 1e-9) & (p.t_end <= hi + 1e-9) & np.any(np.isfinite(p.nu), axis=1))
        if keep.size == 0:
            continue
        grid = {}
        for k in FIELDS + tuple(f + "_err" for f in FIELDS):
            g = np.full((keep.size, nb_all), np.nan)
            g[:, o:o + p.y.size] = getattr(p, k)[keep]
            grid[k] = g
        mean = _average_windows(grid["nu"], {k: grid[k] for k in ("ux", "uy", "theta")})
        nb = min(n_blocks, keep.size)
        if nb >= 2:
            parts = [_average_windows(grid["nu"][b], {k: grid[k][b] for k in ("ux", "uy", "theta")})
                     for b in np.array_split(np.arange(keep.size), nb)]
            err = {k: stats.nansem(np.array([q[k] for q in parts])) for k in FIELDS}
        else:
            err = {k: grid[k + "_err"][0] for k in FIELDS}
        per.append((p, mean, err))
    if not per:
        raise InputError(f"no profile has a window inside t = [{lo:g}, {hi:g}]")

    nus = np.array([m["nu"] for _, m, _ in per])
    out, err = {}, {}
    if seed_weighting == "plain" or len(per) == 1:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            out = {k: np.nanmean(np.array([m[k] for _, m, _ in per]), axis=0) for k in FIELDS}
    else:
        out = _average_windows(nus, {k: np.array([m[k] for _, m, _ in per]) for k in ("ux", "uy", "theta")})
    for k in FIELDS:
        err[k] = stats.nansem(np.array([m[k] for _, m, _ in per])) if len(per) >= 2 else per[0][2][k]
    first = per[0][0].meta
    meta = {k: v for k, v in first.items() if k not in ("frames", "skipped")}
    meta.update(frame="band", source="dem-ensemble-band", n_seeds=len(per),
                seeds=[q[0].meta.get("seed") for q in per], t0=None if t0 is None else float(t0),
                t1=None if t1 is None else float(t1), seed_weighting=seed_weighting,
                error="seed-to-seed" if len(per) >= 2 else "blocks")
    edges = base + h * np.arange(nb_all + 1)
    ts = min(float(q[0].t_start[0]) for q in per) if t0 is None else float(t0)
    te = max(float(q[0].t_end[-1]) for q in per) if t1 is None else float(t1)
    return Profiles(y_edges=edges, t_start=[ts], t_end=[te], meta=meta,
                    **out, **{k + "_err": err[k] for k in FIELDS})


# -- band motion ---------------------------------------------------------------------------------------------------
class Drift(NamedTuple):
    """Drift speed of the band centre (σ per 2σ/U) and its standard error."""

    speed: float
    error: float


class Diffusion(NamedTuple):
    """Diffusion coefficient of the band centre, MSD = 2 D t (σ² per 2σ/U), and its standard error."""

    coefficient: float
    error: float


def _even_times(t, name="t") -> tuple[np.ndarray, float]:
    tt = np.asarray(t, float)
    d = np.diff(tt)
    if tt.ndim != 1 or tt.size < 2 or not np.all(np.isfinite(tt)) or np.any(d <= 0):
        raise InputError(f"{name} must be a finite, increasing 1D array of at least 2 times")
    dt = float(np.mean(d))
    if np.max(np.abs(d - dt)) > 1e-6 * dt:
        raise InputError(f"{name} must be evenly spaced (relative spread of the steps ≤ 1e-6)")
    return tt, dt


def _msd(z: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Mean-square displacement of the series ``z`` at integer ``lags`` (all pairs i, i + lag), via an FFT."""
    n = z.size
    z = z - z.mean()
    nfft = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(z, nfft)
    corr = np.fft.irfft(f * np.conj(f), nfft)[:n]  # Σ_i z_i z_{i+k}
    c2 = np.concatenate([[0.0], np.cumsum(z * z)])
    head = c2[n - lags]  # Σ_{i < n−k} z_i²
    tail = c2[n] - c2[lags]  # Σ_{i ≥ k} z_i²
    return (head + tail - 2.0 * corr[lags]) / (n - lags)


def diffusion(t, yc, n_blocks: int = 10, lag_min: int = 1, lag_max: int | None = None) -> Diffusion:
    """Diffusion coefficient of the band centre height ``yc`` (σ) sampled at even times ``t`` (2σ/U).

    The OLS drift of the whole series is removed; in each of ``n_blocks`` segments the MSD at lags
    ``lag_min`` … ``lag_max`` samples (default max(4, segment/10)) is fitted by 2 D τ + b.  Result:
    mean and standard error of the segments' D, units σ²/(2σ/U).  D means something only where the
    MSD grows linearly over the lag range: a position that merely fluctuates about its mean, with a
    correlation time comparable to the lags, gives a spurious D > 0 (raise ``lag_min`` past that
    time, or check that D is stable against it).
    """
    tt, dt = _even_times(t)
    y = _array(yc, "yc", tt.size)
    n_blocks = integer(n_blocks, "n_blocks", 2)
    seg = tt.size // n_blocks
    if seg < 8:
        raise InputError(f"n_blocks must be ≤ len(t)/8 = {tt.size // 8} for MSD segments of ≥ 8 samples (got {n_blocks})")
    lag_min = integer(lag_min, "lag_min", 1, seg - 2)
    lag_max = max(lag_min + 3, seg // 10) if lag_max is None else lag_max
    lag_max = integer(lag_max, "lag_max", lag_min + 1, seg - 1)
    _, v, _ = stats._ols(tt, y)
    d = y - v * tt
    lags = np.arange(lag_min, lag_max + 1)
    Ds = np.array([0.5 * stats._ols(lags * dt, _msd(d[b * seg:(b + 1) * seg], lags))[1] for b in range(n_blocks)])
    return Diffusion(float(Ds.mean()), float(Ds.std(ddof=1) / math.sqrt(n_blocks)))


def drift(t, yc, n_batches: int = stats.DEFAULT_BATCHES, model: str = "stationary",
          n_blocks: int = 10) -> Drift:
    """Drift speed of the band centre height ``yc`` (σ) at times ``t`` (2σ/U), σ/(2σ/U), with its error.

    ``model="stationary"``: error of :func:`shearstudy.stats.trend` (``n_batches`` batches),
    right when y_c fluctuates about the line with a correlation time ≪ T/n_batches.
    ``model="diffusive"``: y_c random-walks about the line; the error adds √(12 D⁺/(5T)) (D⁺ =
    max(D, 0) from :func:`diffusion` with ``n_blocks``; T the duration; needs even times) to the
    trend error in quadrature.  Which model holds shows in the MSD: bounded → stationary, growing
    linearly → diffusive (the stationary error is then far too small; the diffusive one is far too
    large for a bounded wander, whose spurious D inflates it).
    """
    if model not in ("stationary", "diffusive"):
        raise InputError(f"model must be 'stationary' or 'diffusive' (got {model!r})")
    slope, err = stats.trend(t, yc, n_batches)
    if model == "diffusive":
        tt = np.asarray(t, float)
        D = max(diffusion(t, yc, n_blocks=n_blocks).coefficient, 0.0)
        err = math.sqrt(err**2 + 12.0 * D / (5.0 * float(np.ptp(tt))))
    return Drift(float(slope), float(err))


def structure_factor(x, L: float, modes: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """S(k) = |Σ_j exp(i k x_j)|² / N of the particle density along x, for k = 2πm/L, m = 1 … ``modes``.

    ``x``: positions (σ) of one frame (1D) or of several frames (2D, frames × particles; S is
    averaged over frames).  Returns (k in 1/σ, S).  An ideal uniform random gas has ⟨S⟩ = 1; a
    density modulation 1 + a cos(k x) raises ⟨S(k)⟩ to 1 + (N − 1) a²/4.
    """
    L = number(L, "L", 0.0, lo_open=True)
    modes = integer(modes, "modes", 1)
    xa = np.asarray(x, float)
    if xa.ndim == 1:
        xa = xa[None, :]
    if xa.ndim != 2 or xa.shape[1] < 1 or not np.all(np.isfinite(xa)):
        raise InputError("x must be a finite 1D (particles) or 2D (frames × particles) array")
    k = 2 * np.pi * np.arange(1, modes + 1) / L
    S = np.zeros(modes)
    for frame in xa:
        rho = np.exp(1j * np.multiply.outer(k, frame)).sum(axis=1)
        S += np.abs(rho) ** 2 / frame.size
    return k, S / xa.shape[0]


def kymograph(profiles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, y, ν) of a Profiles series (or a list of them, joined in order) for a figure.

    t: window centres (2σ/U), y: slab centres (σ), ν: shape (len(y), len(t)), so that
    ``pcolormesh(t, y, nu)`` draws it.
    """
    if isinstance(profiles, Profiles):
        p = profiles
    else:
        seq = list(profiles)
        if not seq or not all(isinstance(q, Profiles) for q in seq):
            raise InputError("profiles must be a Profiles or a non-empty list of Profiles")
        p = seq[0]
        for q in seq[1:]:
            if not np.allclose(p.y_edges, q.y_edges):
                raise InputError("profiles must share their slabs to join in a kymograph")
            p = p.concat(q)
    return p.t.copy(), p.y.copy(), p.nu.T.copy()
