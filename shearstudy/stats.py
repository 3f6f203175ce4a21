"""Errors of means and trends of correlated time series.

A DEM time series (energy, wall power, band position, an order parameter per profile window)
is correlated over many samples, so the naive error s/√N of its mean is too small by
√(2 τ_int).  This module gives the two standard remedies and a trend fit built on them.  Nothing
here knows about units: every result is in the units of the series passed in (and of ``t``
for :func:`trend`, whose slope is in units of x per unit of t).

Conventions
-----------
* Integrated autocorrelation time, in samples (Sokal's convention):

      τ_int = 1/2 + Σ_{t=1}^{W} ρ(t),      so that  Var(x̄) ≈ 2 τ_int σ² / N,

  with ρ the normalised autocorrelation function (estimated with the 1/N "biased" estimator,
  through an FFT).  White noise has τ_int = 1/2; an AR(1) series x_{n+1} = φ x_n + √(1−φ²) ξ
  has τ_int = (1+φ) / (2(1−φ)).  (Some authors quote 2 τ_int = 1 + 2 Σ ρ, which is 1 for white
  noise.)
* Automatic window (Sokal 1989, Madras & Sokal 1988): W is the smallest lag with
  W ≥ c · τ_int(W), default c = 5 (adequate for near-exponential decays; c = 4–10 are in use).
  The statistical error of τ̂ is ≈ τ̂ √(2(2W+1)/N).  The estimate is trusted (``reliable``) only
  when such a W exists and N ≥ 50 τ̂.
* Batch means: the series is cut into ``n_batches`` contiguous batches of equal length b
  (the first N mod n_batches samples are dropped from the error estimate, not from the mean);
  the error of the mean is the standard error of the batch means, valid when b ≫ 2 τ_int.
  Its own relative uncertainty is ≈ 1/√(2(n_batches − 1)) (16 % for the default 20).
* Effective number of samples: n_eff = s² / err², the number of independent samples whose
  mean would have the same error (N / (2 τ_int) for the ``"iat"`` error).
* Trend (:func:`trend`): the slope is the ordinary least-squares slope of all samples; its
  error comes from the OLS fit of the ``n_batches`` batch means (t̄_k, x̄_k) against each other,
  with the residual variance of that fit (n_batches − 2 degrees of freedom).  Batch means of a
  series correlated over ≪ one batch are nearly independent, so this error accounts for the
  correlation of the residuals without modelling it.  With n_batches = N it is the plain OLS
  slope error.  It assumes the fluctuations about the line are stationary; for a position that
  random-walks, see :func:`shearstudy.dem.band.drift`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from shearstudy.errors import InputError

DEFAULT_BATCHES = 20
SOKAL_C = 5.0
RELIABLE_N_TAU = 50.0


def _series(x, name: str = "x", min_n: int = 2) -> np.ndarray:
    """``x`` as a finite 1D float array of at least ``min_n`` samples, else :class:`InputError`."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 1D array of numbers") from None
    if a.ndim != 1:
        raise InputError(f"{name} must be a 1D array (got shape {a.shape})")
    if a.size < min_n:
        raise InputError(f"{name} must have at least {min_n} samples (got {a.size})")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    return a


def _count(value, name: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise InputError(f"{name} must be an integer in [{lo}, {hi}] (got {value!r})")
    return int(value)


# -- batch means ---------------------------------------------------------------------------------------
def batch_means(x, n_batches: int = DEFAULT_BATCHES) -> tuple[float, float]:
    """Mean of ``x`` and its standard error from ``n_batches`` contiguous batch means.

    ``n_batches`` must lie in [2, len(x)].  Returns (mean over all samples, standard error).
    """
    a = _series(x)
    nb = _count(n_batches, "n_batches", 2, a.size)
    b = a.size // nb
    tail = a[a.size - nb * b:]
    means = tail.reshape(nb, b).mean(axis=1)
    return float(a.mean()), float(means.std(ddof=1) / math.sqrt(nb))


# -- autocorrelation --------------------------------------------------------------------------------------
def autocorrelation(x) -> np.ndarray:
    """Normalised autocorrelation ρ(t), t = 0 … N−1, with the 1/N estimator (FFT, zero-padded).

    A constant series has no defined ρ; it is returned as ρ = [1, 0, 0, …].
    """
    a = _series(x)
    d = a - a.mean()
    n = a.size
    nfft = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(d, nfft)
    acov = np.fft.irfft(f * np.conj(f), nfft)[:n]
    if acov[0] <= 0.0:
        rho = np.zeros(n)
        rho[0] = 1.0
        return rho
    return acov / acov[0]


class IAT(NamedTuple):
    """Integrated autocorrelation time (samples), its error, the window W and whether W was found."""

    tau: float
    error: float
    window: int
    reliable: bool


def iat(x, c: float = SOKAL_C) -> IAT:
    """τ_int with Sokal's automatic window (see the module docstring), as an :class:`IAT`."""
    a = _series(x)
    if not (isinstance(c, (int, float)) and math.isfinite(c) and c >= 1.0):
        raise InputError(f"c must be a number ≥ 1 (got {c!r})")
    n = a.size
    rho = autocorrelation(a)
    taus = 0.5 + np.cumsum(rho[1:])  # τ_int(W) for W = 1 … N−1
    w = np.arange(1, n)
    ok = np.flatnonzero(w >= c * taus)
    found = ok.size > 0
    i = int(ok[0]) if found else n - 2
    tau = float(max(taus[i], 0.5 / n)) if n > 1 else 0.5  # a strongly anticorrelated series can give ≤ 0
    W = int(w[i])
    err = tau * math.sqrt(2.0 * (2 * W + 1) / n)
    return IAT(tau, err, W, bool(found and n >= RELIABLE_N_TAU * tau))


def integrated_autocorrelation_time(x, c: float = SOKAL_C) -> float:
    """τ_int of ``x`` in samples: 1/2 + Σ_{t≤W} ρ(t), Sokal window W ≥ c τ_int (white noise: 1/2)."""
    return iat(x, c).tau


# -- errors of the mean ----------------------------------------------------------------------------------------
def mean_error(x, method: str = "batch", n_batches: int = DEFAULT_BATCHES, c: float = SOKAL_C) -> float:
    """Standard error of the mean of the correlated series ``x``.

    ``method``: ``"batch"`` (batch means, ``n_batches`` batches) or ``"iat"`` (s √(2 τ_int / N),
    with s the sample standard deviation and τ_int from :func:`iat` with constant ``c``).
    """
    a = _series(x)
    if method == "batch":
        return batch_means(a, n_batches)[1]
    if method == "iat":
        return float(a.std(ddof=1) * math.sqrt(2.0 * iat(a, c).tau / a.size))
    raise InputError(f"method must be 'batch' or 'iat' (got {method!r})")


class CorrelatedMean(NamedTuple):
    """Mean, its standard error, τ_int (samples, Sokal convention) and n_eff = s²/error²."""

    mean: float
    error: float
    tau_int: float
    n_eff: float


def correlated_mean(x, method: str = "iat", n_batches: int = DEFAULT_BATCHES, c: float = SOKAL_C) -> CorrelatedMean:
    """Mean of ``x`` with its error (``method`` as in :func:`mean_error`), τ_int and n_eff.

    τ_int always comes from the autocorrelation (:func:`iat`); ``n_eff`` = s²/error² is the
    number of independent samples with the same error (N for a constant series).
    """
    a = _series(x)
    err = mean_error(a, method, n_batches, c)
    tau = iat(a, c).tau
    s2 = float(a.var(ddof=1))
    n_eff = s2 / err**2 if err > 0 else float(a.size)
    return CorrelatedMean(float(a.mean()), err, tau, n_eff)


# -- trend ---------------------------------------------------------------------------------------------------------
def _ols(t: np.ndarray, x: np.ndarray) -> tuple[float, float, float]:
    """Intercept at t̄, slope and Σ(t − t̄)² of the least-squares line."""
    tc = t - t.mean()
    sxx = float(np.sum(tc * tc))  # not np.dot: threaded BLAS ddot is slow on a loaded machine
    slope = float(np.sum(tc * (x - x.mean())) / sxx)
    return float(x.mean()), slope, sxx


def nansem(a) -> np.ndarray:
    """Standard error of the mean along axis 0 over the finite entries: std (ddof = 1) / √n_finite, NaN where
    fewer than two are finite (slabs empty in all but one block, for example), without warnings."""
    a = np.asarray(a, float)
    n = np.sum(np.isfinite(a), axis=0)
    ok = n >= 2
    mean = np.nansum(a, axis=0) / np.maximum(n, 1)
    dev = np.where(np.isfinite(a), a - mean, 0.0)
    var = np.sum(dev * dev, axis=0) / np.maximum(n - 1, 1)
    return np.where(ok, np.sqrt(var / np.maximum(n, 1)), np.nan)


def trend(t, x, n_batches: int = DEFAULT_BATCHES) -> tuple[float, float]:
    """Least-squares slope dx/dt of ``x`` against ``t`` and its error from batch residuals.

    The slope uses every sample; the error comes from the line through the ``min(n_batches, N)``
    contiguous batch means (module docstring).  Units: x per unit of t.  ``t`` need not be
    sorted or evenly spaced (batches follow increasing t); N ≥ 3 and n_batches ≥ 3 are required.
    """
    tt = _series(t, "t", min_n=3)
    xx = _series(x, "x", min_n=3)
    if tt.size != xx.size:
        raise InputError(f"t and x must have the same length (got {tt.size} and {xx.size})")
    if isinstance(n_batches, bool) or not isinstance(n_batches, (int, np.integer)) or n_batches < 3:
        raise InputError(f"n_batches must be an integer ≥ 3 (got {n_batches!r})")
    if np.ptp(tt) <= 0:
        raise InputError("t must span a non-zero interval")
    if np.any(np.diff(tt) < 0):
        order = np.argsort(tt, kind="stable")
        tt, xx = tt[order], xx[order]
    _, slope, _ = _ols(tt, xx)
    nb = min(int(n_batches), tt.size)
    tb = np.array([c.mean() for c in np.array_split(tt, nb)])
    xb = np.array([c.mean() for c in np.array_split(xx, nb)])
    if np.ptp(tb) <= 0:
        raise InputError("t must span a non-zero interval across the batches")
    a, b, sxx = _ols(tb, xb)
    res = xb - (a + b * (tb - tb.mean()))
    s2 = float(np.sum(res * res)) / (nb - 2)
    return slope, float(math.sqrt(s2 / sxx))


def relaxation_time(x, dt: float = 1.0) -> float:
    """The slow relaxation time of a series sampled every ``dt`` (result in units of ``dt``): the first lag at
    which the normalised autocorrelation ρ falls below ρ(1)/e.

    Measuring from lag one rather than lag zero removes a white part of the series (noise uncorrelated from
    sample to sample, e.g. the fit noise of a band's centreline sample), which only lowers ρ(1) below 1.
    For x = s + n with s an AR(1) series of correlation time τ = −dt/ln φ and n white, ρ(k) = ρ(1) φ^(k−1), so
    the result is τ to within one sample and the estimator's scatter (≈ τ √(2τ/T) for a series of length T).
    NaN when ρ never falls that far.  A series not much longer than τ gives a τ biased low (the 1/N estimator).
    """
    a = _series(x, min_n=3)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive number (got {dt!r})")
    rho = autocorrelation(a)
    below = np.flatnonzero(rho[1:] < rho[1] / math.e)
    return float(below[0] * dt) if below.size else math.nan
