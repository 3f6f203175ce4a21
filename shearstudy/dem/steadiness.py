"""When a sheared run is steady, judged from its physics: energy balance, order parameters, profiles.

Inputs are plain arrays, so a running DEM worker and the offline study call the same code.
Units (the paper's, Eqs. 19–20): time 2σ/U; energy mU²/2 (the ``E`` column: kinetic +
rotational + elastic); power (mU²/2)/(2σ/U) (the power P(t) put in by the walls); lengths σ;
ν dimensionless, θ in U²/8.  Order parameters keep whatever units they come in (typically
``nu_peak``, the band centre height in σ and the band width in σ).

Blocks
    The profile windows (given by their end times; a window starts where the previous one
    ended, the first at ``window_start[0]`` or the first sample) that start at or after
    ``t_min`` are cut into consecutive blocks of ``windows_per_block`` windows; an incomplete
    last block is left out until it completes.  Block k spans [t0_k, t1_k] from the start of its
    first window to the end of its last; the energy samples with t0_k ≤ t ≤ t1_k belong to it.

Per block
    * Energy balance: ⟨P⟩ ± its batch-means error (:func:`shearstudy.stats.batch_means`,
      ``n_batches`` batches); dE/dt ± error from the linear fit of E(t) over the block
      (:func:`shearstudy.stats.trend`, correlated errors from batch residuals); loss =
      ⟨P⟩ − dE/dt, error = the two errors in quadrature (their covariance is neglected).
    * Order parameters: block mean of the window values ± their standard error.
    * Profiles: block-mean ν (plain) and θ (ν-weighted) over the block's windows, with errors
      from the scatter of ``profile_subblocks`` sub-blocks of windows (default: every window its
      own; errors from only ~5 sub-blocks have so few degrees of freedom that the χ² of test (c)
      has a heavy tail), or as returned by the ``profiles`` callable.

Criterion (``n_sigma`` = 2, ``energy_tol`` = 0.1, ``chi2_max`` = 2 by default)
    The stretch of blocks from block k to the last block K−1 (at least two blocks) is steady when

    (a) every block in it balances energy:  loss > 0  and  |dE/dt| − n_sigma·err(dE/dt) ≤
        energy_tol · loss  (dE/dt is below 10 % of the loss, or consistent with being so);
    (b) no order parameter trends over the stretch: the least-squares straight line through the
        block means of blocks k … K−1 against block centre time, each mean weighted by its
        number n_j of windows with error √(V/n_j) (V the within-block variance of the window
        values pooled over the stretch, so a block with an accidentally small scatter cannot
        dominate), gives a change Δq = slope · (t_{K−1} − t_k) with |Δq| ≤ n_sigma · err(Δq), the
        error being scaled by √(χ²/dof) when that exceeds 1 (≥ 3 blocks; this absorbs
        correlations between windows).  An order parameter with fewer than two finite block means
        in the stretch is not tested.  On white noise Δq/err has unit spread, so each order
        parameter raises a false alarm for ≈ 5 % of stretches (≈ 10 % for three); a false alarm
        only moves t_steady later;
    (c) every block but the last agrees with the next: the reduced χ² of the ν and θ profile
        difference, Σ (a − b)² / (σ_a² + σ_b²) / n over the slabs with finite positive errors,
        is ≤ chi2_max (not applied when no profiles are given).

    Rule "settled" (``rule``, a scene's ``time.steady_rule``) replaces (b): every order parameter has settled over
    the stretch, each block mean within BLOCK_SIGMA times its scatter (its error, the stretch mean's and the block
    means' wander beyond their errors, from their median absolute deviation) plus one window spread of the
    stretch's mean, and the stretch's straight line changes by at most DRIFT_TOL times the block means' scatter
    about it (within ``n_sigma`` errors); and test (c) divides each block's χ² by the median χ² of the run's later
    half when that exceeds 1 (a wandering band moves its x-averaged profiles by more than one block's windows
    say, in every block alike).  The trend test's power grows with the stretch, so on a band whose
    structure wanders over 10³ time units its onset chases the end of the data; the settled rule's allowance is
    the wander itself (docs/physics.md §9).

    ``t_steady`` is t0 of the earliest such k, None if there is none.  Only (b) is a property of
    the stretch; (a) and (c) are tested block by block, and a block's ``steady`` flag in the
    records says that (a), (c) hold for it and (b) holds for the stretch starting at it (the last
    block: (a) only).  The result also gives the energy balance over [t_steady, end]: dE/dt from
    one linear fit, loss, and ``energy_ratio`` = |dE/dt| / loss with its propagated error.

Assumptions
    The energy errors need batches (block length / ``n_batches``) longer than ~2 τ_int of E(t)
    and P(t); the order-parameter and profile errors treat the windows of a block as
    independent: if windows are correlated, the Birge factor of (b) compensates when the block
    means scatter more than their errors, while (c) errs towards "unsteady".  Completed
    blocks are final: a tracker recomputes a block only if its windows, bounds or number of
    energy samples change.

Cost
    The stateless :func:`steadiness` computes every block; :class:`SteadinessTracker` keeps
    each completed block's energy, order-parameter and profile results and recomputes only new
    blocks, the trend tests (vectorised suffix sums, O(K) per order parameter) and the χ² of new
    pairs.  Measured (wall clock, 2-core machine loaded by LAMMPS runs, load ≈ 6) for 1000
    windows of 4 time units (40 000 energy samples), 100 blocks, 3 order parameters, 180- or
    360-slab ν, θ arrays: ``steadiness`` ≈ 0.4 s per call; ``SteadinessTracker.update`` called
    at every window boundary ≈ 9 ms per call on average (≈ 13 ms at 1000 windows and when a block
    completes), ≈ 9 s summed over all 1000 calls of the run.  The test suite checks that the
    tracker agrees with the stateless result.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Callable, Mapping

import numpy as np

from shearstudy import stats
from shearstudy.checks import number
from shearstudy.dem.band import _average_windows
from shearstudy.errors import InputError
from shearstudy.profiles import Profiles
from shearstudy.scene import STEADY_RULES

DEFAULTS = {"windows_per_block": 10, "t_min": 0.0, "energy_tol": 0.1, "n_sigma": 2.0, "chi2_max": 2.0,
            "n_batches": 10}
#: the fewest blocks over which the scatter of the block slopes dE/dt is estimated (criterion (a))
SPREAD_BLOCKS = 6
#: with correlated errors, a single block fails (a) only beyond this many of its errors; the stretch as a
#: whole is held at ``n_sigma`` (one block in twenty lies beyond 2σ by chance in a steady state)
BLOCK_SIGMA = 3.0
#: how test (b) judges the order parameters (module docstring; ``time.steady_rule``): "trend", no straight-line
#: change over the stretch beyond ``n_sigma`` errors; "settled", every block's mean within BLOCK_SIGMA times its
#: scatter (errors and the block means' own wander) plus a window spread of the stretch's mean, and no drift
#: through the stretch beyond DRIFT_TOL times the block means' scatter about their straight line
RULES = STEADY_RULES
#: rule "settled": the change over a stretch its straight line may show, in units of the block means' own scatter
#: about that line (their wander)
DRIFT_TOL = 4.0
#: rule "settled": the fewest blocks of a stretch from which the block means' slow wander is estimated
WANDER_BLOCKS = 4


@dataclass
class BlockRecord:
    """One block's tests (units in the module docstring; NaN where not computable)."""

    index: int
    t0: float
    t1: float
    windows: tuple[int, int]  # window indices [first, last + 1)
    n_samples: int
    power: float
    power_err: float
    dEdt: float
    dEdt_err: float
    loss: float
    loss_err: float
    energy_ok: bool
    order: dict = field(default_factory=dict)  # name -> (block mean, error)
    trend: dict = field(default_factory=dict)  # name -> (change over this block … end, error)
    trend_ok: bool = True
    chi2: float = float("nan")  # against the next block
    chi2_ok: bool = True
    steady: bool = False
    #: rule "settled": name -> (|block mean − the onset stretch's mean|, what test (b) allows), for the blocks of
    #: the steady stretch
    settle: dict = field(default_factory=dict)


@dataclass
class Steadiness:
    """Result of the steadiness analysis: where the steady state starts and the evidence."""

    t_steady: float | None
    steady: bool
    t_end: float
    blocks: list[BlockRecord]
    dEdt: float
    dEdt_err: float
    loss: float
    loss_err: float
    energy_ratio: float
    energy_ratio_err: float
    criterion: str
    settings: dict

    def as_dict(self) -> dict:
        """JSON-serialisable form (NaN kept as float NaN; tuples as lists)."""
        d = asdict(self)
        for b in d["blocks"]:
            b["windows"] = list(b["windows"])
            b["order"] = {k: list(v) for k, v in b["order"].items()}
            b["trend"] = {k: list(v) for k, v in b["trend"].items()}
            b["settle"] = {k: list(v) for k, v in b["settle"].items()}
        return d


# -- input checks ---------------------------------------------------------------------------------------
def _vec(a, name: str, n: int | None = None, finite: bool = True) -> np.ndarray:
    try:
        v = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 1D array of numbers") from None
    if v.ndim != 1:
        raise InputError(f"{name} must be a 1D array (got shape {v.shape})")
    if n is not None and v.size != n:
        raise InputError(f"{name} must have {n} values, one per {'sample' if name in ('E', 'P') else 'window'} (got {v.size})")
    if finite and not np.all(np.isfinite(v)):
        raise InputError(f"{name} must be finite (no NaN or inf)")
    return v


def _detrend(x, y) -> np.ndarray:
    """y minus its least-squares quadratic in x (a slow relaxation left in the data must not pose as correlation)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < 4 or np.ptp(x) == 0:
        return y - np.mean(y)
    s = (x - x.mean()) / np.ptp(x)
    A = np.vstack([s * s, s, np.ones_like(s)]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return y - A @ coef


# -- the tracker -----------------------------------------------------------------------------------------
class SteadinessTracker:
    """Incremental steadiness analysis: call :meth:`update` with the arrays so far (module docstring).

    Parameters are those of :func:`steadiness`.  Completed blocks are cached (keyed by their window
    range and bounds, and recomputed if those change, e.g. after a resume rewrote the arrays).
    """

    def __init__(self, windows_per_block: int = DEFAULTS["windows_per_block"], t_min: float = DEFAULTS["t_min"],
                 energy_tol: float = DEFAULTS["energy_tol"], n_sigma: float = DEFAULTS["n_sigma"],
                 chi2_max: float = DEFAULTS["chi2_max"], n_batches: int = DEFAULTS["n_batches"],
                 profile_subblocks: int | None = None, correlated: bool = True,
                 reported: tuple[str, ...] | None = None, rule: str = "trend", drift_tol: float | None = DRIFT_TOL):
        if rule not in RULES:
            raise InputError(f"rule = {rule!r} must be one of {', '.join(RULES)}")
        self.rule = rule
        self.tail_start: float | None = None  # set by update (the start of the blocks passing (a) and (c))
        self.drift_tol = None if drift_tol is None else number(drift_tol, "drift_tol", 0.0)
        self.correlated = bool(correlated)
        #: order parameters whose trends (b) reports but does not judge (default: the band's position)
        self.reported = tuple(POSITION_NAMES if reported is None else reported)
        self.inflation: dict = {}
        if profile_subblocks is not None and (isinstance(profile_subblocks, bool) or not isinstance(
                profile_subblocks, (int, np.integer)) or profile_subblocks < 2):
            raise InputError(f"profile_subblocks must be None or an integer ≥ 2 (got {profile_subblocks!r})")
        self.profile_subblocks = None if profile_subblocks is None else int(profile_subblocks)
        if isinstance(windows_per_block, bool) or not isinstance(windows_per_block, (int, np.integer)) \
                or windows_per_block < 2:
            raise InputError(f"windows_per_block must be an integer ≥ 2 (got {windows_per_block!r})")
        if isinstance(n_batches, bool) or not isinstance(n_batches, (int, np.integer)) or n_batches < 3:
            raise InputError(f"n_batches must be an integer ≥ 3 (got {n_batches!r})")
        self.windows_per_block = int(windows_per_block)
        self.t_min = number(t_min, "t_min") if t_min is not None else 0.0
        self.energy_tol = number(energy_tol, "energy_tol", 0.0, lo_open=True)
        self.n_sigma = number(n_sigma, "n_sigma", 0.0, lo_open=True)
        self.chi2_max = number(chi2_max, "chi2_max", 0.0, lo_open=True)
        self.n_batches = int(n_batches)
        self._blocks: dict[int, tuple] = {}  # k -> (key, energy dict, order dict, profile dict | None)
        self._chi2: dict[int, tuple] = {}  # k -> (key pair, chi2)

    @property
    def settings(self) -> dict:
        return {"windows_per_block": self.windows_per_block, "t_min": self.t_min, "energy_tol": self.energy_tol,
                "n_sigma": self.n_sigma, "chi2_max": self.chi2_max, "n_batches": self.n_batches,
                "profile_subblocks": self.profile_subblocks, "correlated": self.correlated,
                "rule": self.rule, "drift_tol": self.drift_tol,
                "inflation": self.inflation}

    # -- per-block pieces ----------------------------------------------------------------------
    def _energy(self, t, E, P, i0: int, i1: int) -> dict:
        """Energy balance of the samples i0 … i1−1."""
        n = int(i1 - i0)
        out = {"n_samples": n, "power": math.nan, "power_err": math.nan, "dEdt": math.nan, "dEdt_err": math.nan}
        if n >= 3 and t[i1 - 1] > t[i0]:
            nb = min(self.n_batches, n)
            out["power"], out["power_err"] = stats.batch_means(P[i0:i1], nb)
            out["dEdt"], out["dEdt_err"] = stats.trend(t[i0:i1], E[i0:i1], nb)
        out["loss"] = out["power"] - out["dEdt"]
        out["loss_err"] = math.hypot(out["power_err"], out["dEdt_err"])
        return out

    @staticmethod
    def _order(order: dict, i0: int, i1: int) -> dict:
        out = {}
        for name, v in order.items():
            x = v[i0:i1]
            ok = np.isfinite(x)
            m = float(x[ok].mean()) if ok.any() else math.nan
            var = float(x[ok].var(ddof=1)) if ok.sum() >= 2 else math.nan
            out[name] = (m, math.sqrt(var / ok.sum()) if ok.sum() >= 2 else math.nan, var, int(ok.sum()))
        return out

    def _profile_arrays(self, nu, theta, i0: int, i1: int) -> dict:
        a, b = nu[i0:i1], theta[i0:i1]
        mean = _average_windows(a, {"theta": b})
        nb = min(self.profile_subblocks or (i1 - i0), i1 - i0)
        if nb == i1 - i0:  # one sub-block per window: its averages are the window's own values
            th = np.where(np.isfinite(b) & np.isfinite(a) & (a > 0), b, np.nan)
            return {"nu": mean["nu"], "theta": mean["theta"], "nu_err": stats.nansem(a), "theta_err": stats.nansem(th)}
        parts = [_average_windows(a[s], {"theta": b[s]}) for s in np.array_split(np.arange(i1 - i0), nb)]
        return {"nu": mean["nu"], "theta": mean["theta"],
                "nu_err": stats.nansem(np.array([p["nu"] for p in parts])),
                "theta_err": stats.nansem(np.array([p["theta"] for p in parts]))}

    @staticmethod
    def _profile_call(fn, t0: float, t1: float) -> dict:
        r = fn(t0, t1)
        if isinstance(r, Profiles):
            return {k: np.asarray(getattr(r, k)[0], float) for k in ("nu", "nu_err", "theta", "theta_err")}
        try:
            return {k: np.asarray(r[k], float).ravel() for k in ("nu", "nu_err", "theta", "theta_err")}
        except (KeyError, TypeError, IndexError):
            raise InputError("profiles callable must return a Profiles or a mapping with nu, nu_err, "
                             "theta, theta_err") from None

    @staticmethod
    def chi2(a: dict, b: dict) -> float:
        """Reduced χ² of the ν and θ difference of two block profiles (module docstring, test (c))."""
        tot, n = 0.0, 0
        for k in ("nu", "theta"):
            d = a[k] - b[k]
            s2 = a[k + "_err"] ** 2 + b[k + "_err"] ** 2
            ok = np.isfinite(d) & np.isfinite(s2) & (s2 > 0)
            tot += float(np.sum(d[ok] ** 2 / s2[ok]))
            n += int(ok.sum())
        return tot / n if n else math.nan

    # -- correlated samples and windows ----------------------------------------------------------
    def _inflation(self, t, E, P, ws, order, nu_a, first: int, K: int) -> dict:
        """Variance inflation factors for samples and windows that are correlated in time.

        Estimated on the later half of the analysed range (after ``t_min``; a linear trend removed, so a
        transient does not pose as correlation): τ_int of E(t) and P(t) (:func:`shearstudy.stats.iat`, time
        units) against the batch length of a block's energy errors, g = max(1, 2τ/batch); τ_int of each order
        parameter's window series and of the bulk slabs' ν(t) (median over slabs), in windows, g = max(1, 2τ).
        The block errors of tests (a)–(c) are scaled by √g (the χ² of (c) divided by g).  White noise: g = 1.
        """
        out: dict = {"order": {}}
        if K < 1:
            return out
        wpb = self.windows_per_block
        t_lo = ws[first] if first < len(ws) else t[0]
        mid = t_lo + 0.5 * (t[-1] - t_lo)
        k = t >= mid
        if k.sum() >= 50:
            dt = float(np.median(np.diff(t[k])))
            batch = wpb * (float(np.median(np.diff(ws))) if len(ws) > 1 else dt) / self.n_batches
            for name, x in (("E", E), ("P", P)):
                y = _detrend(t[k], x[k])
                tau = stats.iat(y).tau * dt if np.all(np.isfinite(y)) and np.ptp(y) > 0 else 0.0
                out["tau_" + name] = tau
                out[name] = max(1.0, 2 * tau / batch)
        iw = np.arange(len(ws))
        later = iw[iw >= first + (len(ws) - first) // 2]
        if later.size >= 8:
            for name, x in order.items():
                y = x[later]
                ok = np.isfinite(y)
                if ok.sum() >= 8 and np.ptp(y[ok]) > 0:
                    out["order"][name] = max(1.0, 2 * stats.iat(_detrend(later[ok], y[ok])).tau)
            if nu_a is not None:
                taus = []
                sub = nu_a[later]
                for j in range(sub.shape[1]):
                    y = sub[:, j]
                    if np.all(np.isfinite(y)) and np.ptp(y) > 0:
                        taus.append(stats.iat(_detrend(later, y)).tau)
                if taus:
                    out["profiles"] = max(1.0, 2 * float(np.median(taus)))
        return out

    # -- the trend test, all stretches at once ----------------------------------------------------
    def _trends(self, tc: np.ndarray, means: np.ndarray, var: np.ndarray, counts: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Change over blocks k … K−1 and its error, for every k (NaN if < 2 finite block means).

        ``var``: within-block variance of the window values, ``counts``: their number per block.
        The error of block j's mean in the stretch from k is √(V_k / n_j), V_k the pooled
        within-block variance of blocks k … K−1 (pooling keeps a block with an accidentally small
        scatter from dominating the fit); then the Birge factor √(χ²/dof) when > 1.
        """
        K = tc.size
        ok = np.isfinite(means) & (counts >= 1)
        n = np.where(ok, counts, 0).astype(float)
        dof_w = np.where(ok & np.isfinite(var) & (counts >= 2), counts - 1.0, 0.0)
        v = np.where(dof_w > 0, var, 0.0)
        q = np.where(ok, means - (np.nanmean(means) if ok.any() else 0.0), 0.0)
        x = (tc - tc[-1]) / max(tc[-1] - tc[0], 1e-300)  # centred on the end, O(1)
        rs = lambda a: np.cumsum(a[::-1])[::-1]  # noqa: E731  suffix sums over blocks k … K−1
        S0, S1, S2 = rs(n), rs(n * x), rs(n * x * x)
        Q0, Q1, Q2 = rs(n * q), rs(n * x * q), rs(n * q * q)
        npts = rs(ok.astype(float))
        with np.errstate(invalid="ignore", divide="ignore"):
            V = rs(dof_w * v) / rs(dof_w)  # pooled within-block variance
            scale = np.nanmax(np.abs(q)) if ok.any() else 0.0
            V = np.maximum(np.where(np.isfinite(V), V, 0.0), (1e-12 * max(scale, 1e-300)) ** 2)
            det = S0 * S2 - S1 * S1
            slope = (S0 * Q1 - S1 * Q0) / det
            icpt = (S2 * Q0 - S1 * Q1) / det
            chi2 = np.maximum(Q2 - icpt * Q0 - slope * Q1, 0.0) / V
            birge = np.where(npts >= 3, np.sqrt(np.maximum(chi2 / np.maximum(npts - 2, 1), 1.0)), 1.0)
            span = x[-1] - x
            change = slope * span
            err = np.sqrt(V * S0 / det) * birge * span
        bad = (npts < 2) | ~np.isfinite(change) | ~(det > 0)
        change[bad] = np.nan
        err[bad] = np.nan
        return change[:K - 1], err[:K - 1]

    def _chi2_against_wander(self, records: list) -> None:
        """Rule "settled", test (c) against the profiles' own wander: each block's χ² divided by the median χ² of the
        run's later half of blocks when that exceeds 1 (a steady band that wanders moves its x-averaged profiles
        from block to block by more than the windows' scatter says, in every block alike; a transient stands out
        of it).  The factor is kept in ``inflation["profiles_wander"]``."""
        chi = np.array([r.chi2 for r in records[:-1]], float)
        later = chi[chi.size // 2:]
        later = later[np.isfinite(later)]
        factor = max(1.0, float(np.median(later))) if later.size >= WANDER_BLOCKS else 1.0
        self.inflation["profiles_wander"] = factor
        for r in records[:-1]:
            if np.isfinite(r.chi2):
                r.chi2 = r.chi2 / factor
                r.chi2_ok = bool(r.chi2 <= self.chi2_max)

    def _settled(self, q: list, k: int, g: float, trend: tuple | None = None) -> tuple[bool, list]:
        """Rule "settled", test (b) for one order parameter over the stretch k … K−1 (module docstring).

        Every block mean m_j must lie within BLOCK_SIGMA·√(e_j² + e_ref² + w²) + s of the stretch's mean: e_j its
        error (inflated by the windows' correlation ``g``), e_ref the stretch mean's, w² the block means' scatter
        beyond their errors (from their median absolute deviation, at least WANDER_BLOCKS blocks) and s the window
        values' own spread (their within-block standard deviation pooled over the stretch).  With ``trend`` (the
        stretch's straight-line change and its error, from the trend test) and ``drift_tol`` set, the change must
        also be within ``n_sigma`` errors of at most ``drift_tol`` times the block means' scatter about that line.
        ``q``: per-block arrays of (mean, standard error, variance, count) over all K blocks.  Returns
        (ok, [(j, (|m_j − mean|, allowed)), …]); fewer than two finite block means: not tested (ok)."""
        m, sem, var, cnt = (a[k:] for a in q)
        ok = np.isfinite(m) & (cnt >= 1)
        if ok.sum() < 2:
            return True, []
        w = cnt[ok]
        ref = float(np.sum(w * m[ok]) / np.sum(w))
        e = sem[ok] * math.sqrt(g)
        e = np.where(np.isfinite(e), e, 0.0)
        e_ref = float(np.sqrt(np.sum((w * e) ** 2)) / np.sum(w))
        dof = np.where(np.isfinite(var[ok]) & (w >= 2), w - 1.0, 0.0)
        spread = math.sqrt(float(np.sum(dof * np.nan_to_num(var[ok])) / np.sum(dof))) if dof.sum() > 0 else 0.0
        # the slow wander the window errors miss: the block means' scatter over the stretch beyond their own
        # errors, from their median absolute deviation (a transient in less than half the stretch does not enter it)
        wander2 = 0.0
        if ok.sum() >= WANDER_BLOCKS:
            mad = 1.4826 * float(np.median(np.abs(m[ok] - np.median(m[ok]))))
            wander2 = max(0.0, mad * mad - float(np.mean(e * e)))
        dev = np.abs(m[ok] - ref)
        allowed = BLOCK_SIGMA * np.sqrt(e * e + e_ref * e_ref + wander2) + spread
        idx = k + np.flatnonzero(ok)
        settled = bool(np.all(dev <= allowed))
        if self.drift_tol is not None and trend is not None and np.isfinite(trend[0]) and np.isfinite(trend[1]):
            # and no drift through the stretch: a wander scatters about its straight line, a drift does not
            scatter = 0.0
            if ok.sum() >= 4:
                x = idx.astype(float)
                scatter = float(np.std(m[ok] - np.polyval(np.polyfit(x, m[ok], 1), x), ddof=2))
            settled = settled and abs(trend[0]) - self.n_sigma * trend[1] <= self.drift_tol * scatter
        return settled, [(int(j), (float(d), float(a))) for j, d, a in zip(idx, dev, allowed)]

    # -- the analysis -----------------------------------------------------------------------------
    def update(self, t, E, P, window_end, order: Mapping[str, np.ndarray] | None = None,
               profiles: Mapping | Profiles | Callable | None = None, window_start=None) -> Steadiness:
        """Steadiness of the run from the arrays so far (see :func:`steadiness` for the arguments)."""
        t = _vec(t, "t")
        if t.size < 3 or np.any(np.diff(t) < 0):
            raise InputError("t must be a non-decreasing array of at least 3 sample times")
        E = _vec(E, "E", t.size)
        P = _vec(P, "P", t.size)
        we = _vec(window_end, "window_end")
        if np.any(np.diff(we) <= 0):
            raise InputError("window_end must be strictly increasing")
        nw = we.size
        if window_start is None:
            first_start = we[0] - (we[1] - we[0]) if nw > 1 else t[0]
            ws = np.concatenate([[first_start], we[:-1]]) if nw else we
        else:
            ws = _vec(window_start, "window_start", nw)
        order = {} if order is None else dict(order)
        for name in list(order):
            order[name] = _vec(order[name], f"order[{name!r}]", nw, finite=False)
        prof_fn, nu_a, th_a = None, None, None
        if callable(profiles):
            prof_fn = profiles
        elif profiles is not None:
            src = profiles
            try:
                nu_a = np.asarray(src.nu if isinstance(src, Profiles) else src["nu"], float)
                th_a = np.asarray(src.theta if isinstance(src, Profiles) else src["theta"], float)
            except (KeyError, TypeError):
                raise InputError("profiles must be a Profiles, a mapping with 'nu' and 'theta' "
                                 "(n_windows × n_bins) or a callable (t0, t1) -> block profiles") from None
            if nu_a.ndim != 2 or nu_a.shape[0] != nw or th_a.shape != nu_a.shape:
                raise InputError(f"profiles nu and theta must have shape (n_windows = {nw}, n_bins) "
                                 f"(got {nu_a.shape} and {th_a.shape})")

        first = int(np.searchsorted(ws, self.t_min - 1e-9, side="left"))
        wpb = self.windows_per_block
        K = (nw - first) // wpb
        blocks = []
        i0s = first + wpb * np.arange(K)
        t0s, t1s = ws[i0s], we[i0s + wpb - 1]
        s0s, s1s = np.searchsorted(t, t0s, side="left"), np.searchsorted(t, t1s, side="right")
        for k in range(K):
            i0, i1 = int(i0s[k]), int(i0s[k]) + wpb
            t0, t1 = float(t0s[k]), float(t1s[k])
            key = (i0, i1, t0, t1)
            cached = self._blocks.get(k)
            if cached is None or cached[0] != key or cached[1]["n_samples"] != int(s1s[k] - s0s[k]):
                en = self._energy(t, E, P, int(s0s[k]), int(s1s[k]))
                op = self._order(order, i0, i1)
                if prof_fn is not None:
                    pr = self._profile_call(prof_fn, t0, t1)
                elif nu_a is not None:
                    pr = self._profile_arrays(nu_a, th_a, i0, i1)
                else:
                    pr = None
                cached = (key, en, op, pr)
                self._blocks[k] = cached
                self._chi2.pop(k, None)
                self._chi2.pop(k - 1, None)
            blocks.append(cached)
        for k in [k for k in self._blocks if k >= K]:
            del self._blocks[k]

        if self.correlated:
            if getattr(self, "_inflation_key", None) != (K, first):  # re-estimated when a block completes
                self._inflation_cache = self._inflation(t, E, P, ws, order, nu_a, first, K)
                self._inflation_key = (K, first)
            g = self._inflation_cache
        else:
            g = {}
        self.inflation = g
        records = []
        for k, (key, en, op, pr) in enumerate(blocks):
            # batch errors of a block assume batches longer than the correlation time; the power's are scaled
            # for it; dE/dt's are taken from the scatter of the block slopes below (E fluctuates slowly)
            de = en["dEdt_err"]
            pe = en["power_err"] * math.sqrt(g.get("P", 1.0))
            le = math.hypot(pe, de)
            ok_a = bool(np.isfinite(en["loss"]) and en["loss"] > 0
                        and abs(en["dEdt"]) - self.n_sigma * de <= self.energy_tol * en["loss"])
            records.append(BlockRecord(index=k, t0=key[2], t1=key[3], windows=(key[0], key[1]),
                                       n_samples=en["n_samples"], power=en["power"], power_err=pe,
                                       dEdt=en["dEdt"], dEdt_err=de, loss=en["loss"],
                                       loss_err=le, energy_ok=ok_a,
                                       order={name: (v[0], v[1] * math.sqrt(g.get("order", {}).get(name, 1.0)))
                                              for name, v in op.items()}))
        if K >= 2:
            tc = np.array([0.5 * (r.t0 + r.t1) for r in records])
            for name in order:
                m, _, v, c = (np.array(a, float) for a in zip(*(blocks[k][2][name] for k in range(K))))
                v = v * g.get("order", {}).get(name, 1.0)  # correlated windows: the variance of a mean grows
                change, err = self._trends(tc, m, v, c)
                for k in range(K - 1):
                    records[k].trend[name] = (float(change[k]), float(err[k]))
            for k in range(K - 1):
                r = records[k]
                r.trend_ok = _structure_ok(r, self.n_sigma, self.reported)  # the reported ones are not judged
                if blocks[k][3] is not None:
                    pair = (blocks[k][0], blocks[k + 1][0])
                    hit = self._chi2.get(k)
                    if hit is None or hit[0] != pair:
                        hit = (pair, self.chi2(blocks[k][3], blocks[k + 1][3]))
                        self._chi2[k] = hit
                    r.chi2 = float(hit[1]) / g.get("profiles", 1.0)
                    r.chi2_ok = bool(np.isfinite(r.chi2) and r.chi2 <= self.chi2_max)
                r.steady = r.energy_ok and r.trend_ok and r.chi2_ok
            records[-1].steady = records[-1].energy_ok
            if self.rule == "settled":
                self._chi2_against_wander(records)

        # earliest k with (b) for the stretch k … K−1 and (a), (c) for every block from k on.  With correlated
        # errors, (a) of each block in the stretch uses as dE/dt error the larger of its batch error and the
        # scatter of the block slopes over the stretch: E fluctuates on times comparable to a block, and that
        # scatter is what a block's slope really varies by in a steady state.
        t_steady, k_steady = None, None
        if K >= 2:
            slopes = np.array([r.dEdt for r in records])
            loss = np.array([r.loss for r in records])
            err0 = np.array([r.dEdt_err for r in records])

            tcs = np.array([0.5 * (r.t0 + r.t1) for r in records])

            def energy_ok_from(k):
                """(a) for the blocks k … K−1: each block's |dE/dt| within the tolerance at BLOCK_SIGMA of its error,
                and the stretch's mean |dE/dt| within it at n_sigma of the mean's error."""
                s = slopes[k:]
                spread = 0.0
                # the scatter of the slopes about their own trend (a relaxation is smooth), over the stretch but
                # over at least SPREAD_BLOCKS blocks: a short tail alone cannot estimate it, and without it the
                # last blocks would be judged by their batch errors, which miss E's slow fluctuation
                j = max(0, min(k, K - SPREAD_BLOCKS))
                ref = slopes[j:]
                ok = np.isfinite(ref)
                if self.correlated and ok.sum() >= 4:
                    spread = float(np.std(_detrend(tcs[j:][ok], ref[ok]), ddof=3))
                err = np.maximum(err0[k:], spread)
                tol = self.energy_tol * loss[k:]
                if not self.correlated:
                    return np.isfinite(loss[k:]) & (loss[k:] > 0) & (np.abs(s) - self.n_sigma * err <= tol)
                # with correlated errors one block in twenty lies beyond 2σ by chance: single blocks are held
                # at BLOCK_SIGMA (an outlier is a real event), the balance itself over the whole stretch
                each = np.isfinite(loss[k:]) & (loss[k:] > 0) & (np.abs(s) - BLOCK_SIGMA * err <= tol)
                fin = np.isfinite(s)
                mean_err = math.sqrt(float(np.sum(err[fin] ** 2))) / max(1, fin.sum())
                whole = abs(float(np.nanmean(s))) - self.n_sigma * mean_err <= self.energy_tol * float(np.nanmean(loss[k:]))
                return each & whole

            # (b) holds for the stretch from k, and the band's structure (peak ν, width; not its position, which
            # wanders) holds still over the stretch's second half: a straight line from an early block can hide
            # a rise and a fall that cancel (a band that grows, then straightens), and asking (b) of every block
            # of the stretch would fail a steady run by chance (one trend test in twenty does)
            # rule "settled": (b) asks each block's mean to lie near the mean of the stretch it starts or belongs to
            judged = {name: [np.array(a, float) for a in zip(*(blocks[j][2][name] for j in range(K)))]
                      for name in order if name not in self.reported} if self.rule == "settled" else {}
            tail_ok, k_tail = True, K
            for k in range(K - 1, -1, -1):
                r = records[k]
                ok_e = bool(np.all(energy_ok_from(min(k, max(0, K - 3)))))
                r.energy_ok = bool(energy_ok_from(min(k, max(0, K - 3)))[k - min(k, max(0, K - 3))])
                tail_ok = tail_ok and ok_e and (k == K - 1 or r.chi2_ok)
                if not tail_ok:
                    break
                k_tail = k
                mid = k + (K - k) // 2
                if self.rule == "trend" and k <= K - 2 and r.trend_ok and (
                        mid > K - 2 or _structure_ok(records[mid], self.n_sigma, self.reported)):
                    k_steady = k
            #: the start of the tail of blocks that pass (a) and (c) (None: not even the last two blocks)
            self.tail_start = records[k_tail].t0 if k_tail <= K - 2 else None
            if self.rule == "settled":
                # the earliest start of the energy- and profile-steady tail whose order parameters have settled
                verdicts: dict = {}
                for k in range(k_tail, K - 1):
                    verdicts = {}
                    for name in judged:
                        verdicts[name] = self._settled(judged[name], k, g.get("order", {}).get(name, 1.0),
                                                       records[k].trend.get(name))
                        if not verdicts[name][0]:
                            break
                    else:
                        k_steady = k
                        break
                for r in records:
                    r.settle = {}
                if k_steady is not None:  # each block's deviation and allowance in the onset's stretch
                    for name, (_, pairs) in verdicts.items():
                        for j, pair in pairs:
                            records[j].settle[name] = pair
                for r in records:
                    r.steady = (k_steady is not None and r.index >= k_steady and r.energy_ok
                                and (r.chi2_ok or r is records[-1]))
            else:
                for r in records:
                    r.steady = r.energy_ok and r.trend_ok and (r.chi2_ok or r is records[-1])
            if k_steady is not None:
                t_steady = records[k_steady].t0

        res = {"dEdt": math.nan, "dEdt_err": math.nan, "loss": math.nan, "loss_err": math.nan,
               "ratio": math.nan, "ratio_err": math.nan}
        if t_steady is not None:
            t1 = records[-1].t1
            i0, i1 = np.searchsorted(t, t_steady, side="left"), np.searchsorted(t, t1, side="right")
            if i1 - i0 >= 3:
                nb = min(self.n_batches * 2, i1 - i0)
                pm, pe = stats.batch_means(P[i0:i1], nb)
                d, de = stats.trend(t[i0:i1], E[i0:i1], nb)
                span = (t[i1 - 1] - t[i0]) / nb  # batch length: errors need batches beyond the correlation time
                pe *= math.sqrt(max(1.0, g.get("tau_P", 0.0) * 2 / span)) if g else 1.0
                if g:  # batches of one block each for the slope: E's correlation time is comparable to a block
                    nblk = max(2, int(round((t[i1 - 1] - t[i0]) / (records[0].t1 - records[0].t0))))
                    de = max(de, stats.trend(t[i0:i1], E[i0:i1], nblk)[1]) if nblk >= 3 else de
                loss, le = pm - d, math.hypot(pe, de)
                ratio = abs(d) / loss if loss > 0 else math.nan
                rerr = math.hypot(de / loss, abs(d) * le / loss**2) if loss > 0 else math.nan
                res = {"dEdt": d, "dEdt_err": de, "loss": loss, "loss_err": le, "ratio": ratio, "ratio_err": rerr}
        return Steadiness(t_steady=t_steady, steady=t_steady is not None,
                          t_end=float(records[-1].t1) if records else float(we[-1]) if nw else float(t[-1]),
                          blocks=records, dEdt=res["dEdt"], dEdt_err=res["dEdt_err"], loss=res["loss"],
                          loss_err=res["loss_err"], energy_ratio=res["ratio"], energy_ratio_err=res["ratio_err"],
                          criterion=self.criterion(list(order), profiles is not None, records),
                          settings=self.settings)

    def _b_text(self, ops: str) -> str:
        if self.rule == "settled":
            drift = ("" if self.drift_tol is None else
                     f", and its straight line over the stretch changes by at most {self.drift_tol:g} × the block "
                     f"means' scatter about it, within {self.n_sigma:g} errors")
            return (f"every order parameter ({ops}) has settled over the stretch: each block's mean lies within "
                    f"{BLOCK_SIGMA:g} × its scatter (its error, the stretch mean's and the block means' own wander "
                    f"from their median absolute deviation) plus one window spread of the stretch's mean" + drift)
        return (f"no order parameter ({ops}) trends over the stretch: the straight line through the block means "
                f"(errors from the within-block scatter pooled over the stretch, scaled by √(χ²/dof) when > 1) "
                f"changes by at most {self.n_sigma:g} errors")

    def criterion(self, names: list[str], with_profiles: bool = True, records=None) -> str:
        """The criterion as one paragraph for a report."""
        span = ""
        if records:
            span = f" ({records[0].t1 - records[0].t0:g} time units 2σ/U each)"
        ops = ", ".join(names) if names else "none given"
        c = ("reduced χ² of the ν, θ profile difference of consecutive blocks ≤ "
             f"{self.chi2_max:g}" if with_profiles else "profile χ² test not applied (no profiles given)")
        return (f"Blocks of {self.windows_per_block} profile windows{span} from t = {self.t_min:g}. "
                f"The run is steady from the start t_steady of the earliest stretch of ≥ 2 blocks lasting to the "
                f"end in which (a) every block balances energy: loss = ⟨P⟩ − dE/dt > 0 and "
                f"|dE/dt| − {self.n_sigma:g}·err ≤ {self.energy_tol:g}·loss (dE/dt from a linear fit of E over the "
                f"block, errors from batch means); (b) {self._b_text(ops)}; (c) {c}."
                + (" Every error is scaled for correlated samples and windows by √(2τ_int/batch), τ_int "
                   "measured on the later half of the run." if self.correlated else ""))


def steadiness(t, E, P, window_end, order: Mapping[str, np.ndarray] | None = None,
               profiles: Mapping | Profiles | Callable | None = None, window_start=None,
               windows_per_block: int = DEFAULTS["windows_per_block"], t_min: float = DEFAULTS["t_min"],
               energy_tol: float = DEFAULTS["energy_tol"], n_sigma: float = DEFAULTS["n_sigma"],
               chi2_max: float = DEFAULTS["chi2_max"], n_batches: int = DEFAULTS["n_batches"],
               profile_subblocks: int | None = None) -> Steadiness:
    """Where the run becomes steady, by the criterion of the module docstring.

    Parameters
    ----------
    t : (n,) sample times, 2σ/U, non-decreasing.
    E : (n,) total energy (kinetic + rotational + elastic), mU²/2.
    P : (n,) power put in by the walls, (mU²/2)/(2σ/U).
    window_end : (n_w,) end times of the profile windows, 2σ/U, increasing.
    order : name -> (n_w,) order parameter per window (e.g. nu_peak, band centre height, band width);
        NaN values are skipped.
    profiles : per-window ν and θ profiles — a :class:`~shearstudy.profiles.Profiles` or a mapping
        with ``nu``, ``theta`` of shape (n_w, n_bins) — or a callable ``(t0, t1) ->`` block profile
        (a one-window Profiles, e.g. :func:`shearstudy.study.measurements.ensemble`, or a mapping with
        ``nu``, ``nu_err``, ``theta``, ``theta_err``); None skips test (c).
    window_start : (n_w,) window start times (default: the previous window's end).
    windows_per_block : windows per block (≥ 2).  t_min : first time (2σ/U) a block may start.
    energy_tol, n_sigma, chi2_max : thresholds of tests (a), (a)/(b), (c).
    n_batches : batches for the errors of the energy balance (≥ 3).
    profile_subblocks : sub-blocks of windows for the errors of block profiles given as arrays
        (default: one per window).
    """
    tracker = SteadinessTracker(windows_per_block, t_min, energy_tol, n_sigma, chi2_max, n_batches,
                                profile_subblocks)
    return tracker.update(t, E, P, window_end, order, profiles, window_start)


# -- a run's own inputs ----------------------------------------------------------------------------------
#: the order parameters the criterion watches (names of ``shearstudy.dem.order``): the peak ν of the smoothed
#: x-averaged profile, where it is (the band centre height, σ) and the width of the dense band (σ)
ORDER_NAMES = ("nu_peak", "y_peak", "cluster_width")
#: order parameters that give the band's position, not its structure.  Test (b) reports their trends but does not
#: judge them: a steady band wanders, with a correlation time (700–1100 time units in the paper scenes) no run of
#: a few thousand units can resolve, so a wander looked like a drift and the onset chased it (docs/physics.md §9).
#: What the steady theory needs of the state is judged: its structure, its energy balance and its profiles, and
#: without a band its momentum content (:func:`tracker_for`).
POSITION_NAMES = ("y_peak", "band_centre")
#: the x-momentum content the criterion watches (:func:`momentum_order`)
MOMENTUM_NAME = "x_momentum"


def momentum_order(prof: Profiles) -> dict:
    """Per window: ½[M_below − M_above] of x-momentum at the channel's centre y_mid, ρ_p (U/2) σ per unit length,
    with M_below = ∫_{bottom}^{y_mid} ν u_x dy and M_above = ∫_{y_mid}^{top} ν u_x dy (empty slabs hold none).
    Its change over an interval, divided by the interval, is the storage term at the centre, which the momentum
    balance needs where it does not vanish (docs/physics.md §8): a state whose shear profile still changes
    moves it, however well it balances energy."""
    from shearstudy.profiles import momentum_content

    M = momentum_content(prof.nu, prof.ux, prof.h)
    edges = np.asarray(prof.y_edges, float)
    mid = 0.5 * (edges[0] + edges[-1])
    k = int(np.clip(np.searchsorted(edges, mid, side="right") - 1, 0, edges.size - 2))
    f = (mid - edges[k]) / (edges[k + 1] - edges[k])  # M is linear inside a slab
    below = M[:, k] + f * (M[:, k + 1] - M[:, k])
    return {MOMENTUM_NAME: below - 0.5 * M[:, -1]}


def structure_order(order: Mapping[str, np.ndarray]) -> dict:
    """The order parameters of the band's structure only, without its position (:data:`POSITION_NAMES`): what the
    criterion watches in the band's own frame, which follows the band wherever it goes."""
    return {k: v for k, v in order.items() if k not in POSITION_NAMES}


def _structure_ok(record, n_sigma: float, reported=POSITION_NAMES) -> bool:
    """(b) for a block's stretch on the order parameters that are judged (not the ``reported`` ones)."""
    return all(not np.isfinite(c) or abs(c) <= n_sigma * s for name, (c, s) in record.trend.items()
               if name not in reported)
#: the same three measured in the band's own frame when the run has the band measurement (``measure.band``):
#: the x-averaged peak also grows as an undulating band straightens, which is not the band changing
#: and the amplitude of its undulation: a band that is still bending (the undulation grows from a flat warm start
#: over ~1000 time units, with the box's longest wavelengths) is not the steady state, however still its
#: cross-section holds
BAND_ORDER_NAMES = ("band_nu_peak", "band_centre", "band_width", "band_amplitude")


def band_order(band_profiles, centre_per_window, amplitude_per_window=None) -> dict:
    """Per window: the peak of the band-frame ν (running mean over 5σ, as the x-averaged order parameter), the
    band's full width at half maximum (σ), its centreline height (σ) and, when given, the amplitude of the
    centreline's undulation (σ, the window's mean of ½(max − min) over x); NaN where a window has no band."""
    from shearstudy.dem.band import profile_width
    from shearstudy.dem.order import smoothed

    h = float(np.mean(band_profiles.h))
    peak, width = [], []
    for nu in band_profiles.nu:
        if np.any(np.isfinite(nu)):
            s = smoothed(np.nan_to_num(nu), h, 5.0)
            peak.append(float(np.max(s)))
            width.append(float(profile_width(band_profiles.y, np.nan_to_num(nu))))
        else:
            peak.append(math.nan)
            width.append(math.nan)
    out = {"band_nu_peak": np.array(peak), "band_width": np.array(width),
           "band_centre": np.asarray(centre_per_window, float)}
    if amplitude_per_window is not None:
        out["band_amplitude"] = np.asarray(amplitude_per_window, float)
    return out


def wall_power(ts: Mapping[str, np.ndarray], scene) -> np.ndarray:
    """Power the walls put into the gas, P = −(F_top·v_top + F_bot·v_bot), in (mU²/2)/(2σ/U), per sample.

    F are the time-averaged forces of the gas on each wall (LAMMPS units); v the wall velocities (±U/2, or
    the Eq. 8 walls' own from the series).
    """
    top, bot = scene.units.wall_velocity
    vt = ts["vwall_top"] if scene.walls.dynamics == "eq8" else top
    vb = ts["vwall_bot"] if scene.walls.dynamics == "eq8" else bot
    return -(np.asarray(ts["fx_top"]) * vt + np.asarray(ts["fx_bot"]) * vb) / scene.units.power


def tracker_for(scene) -> SteadinessTracker:
    """The criterion with the scene's block length (``time.steady_block``, whole profile windows) and rule for the
    band's order parameters (``time.steady_rule``).

    With a band tracked (``measure.band``) the x-momentum content is reported, not judged, like the band's
    position: in the paper's band it drifts as the band wanders (docs/physics.md §9), and the momentum balance
    carries that storage explicitly (§8).  Without a band its drift is a state still changing, and is judged."""
    reported = POSITION_NAMES + ((MOMENTUM_NAME,) if scene.measure.band else ())
    return SteadinessTracker(windows_per_block=max(2, round(scene.time.steady_block / scene.measure.window)),
                             reported=reported, rule=scene.time.steady_rule)


#: the frames a run's steadiness is judged in (:func:`of_run`)
FRAMES = ("channel", "band")


def criterion_energy(folder, ts=None) -> np.ndarray:
    """The energy the criterion balances, per sample of a run folder's time series (mU²/2): the kinetic and
    rotational E of ``timeseries.csv`` plus, where the run measured it (``measure.dissipation``), the elastic
    energy of its contacts, which a dense band stores and releases.  The running worker adds the same E_el of
    each sample (:class:`shearstudy.dem.worker.StopAtSteady`), so a run's stop and the study judge one E."""
    ts = folder.timeseries() if ts is None else ts
    E = np.asarray(ts["E"], float).copy()
    dis = folder.dissipation_series()
    if dis is not None and dis["t"].size == ts["t"].size:
        E = E + dis["E_el"]
    return E


def run_inputs(folder, scene=None, frame: str = "channel") -> dict:
    """The criterion's inputs from a run folder: t, E (kinetic + elastic when the run measured it), P, the
    windows' end times, their order parameters and the x-averaged profiles.

    ``frame = "band"``: the state as the band's own frame sees it, for measurements made in that frame (the
    band-frame stress): the order parameters of the band's structure only (peak ν and width in its frame, not
    the centre's height, which the frame removes) and the band-frame profiles for test (c); the energy balance
    is the same.  It needs the band measurement on every window (else InputError)."""
    if frame not in FRAMES:
        raise InputError(f"frame = {frame!r} must be one of {', '.join(FRAMES)}")
    from shearstudy.dem.order import order_parameters

    scene = scene or folder.scene()
    ts = folder.timeseries()
    E = criterion_energy(folder, ts)
    prof = folder.profiles()
    op = order_parameters(prof, nubar=scene.box.nubar)
    order = {k: np.asarray(op[k], float) for k in ORDER_NAMES}
    band = _band_of(folder, prof)
    if band is not None:
        order = band[0]
    n = min(int(np.searchsorted(ts["t"], prof.t_end[-1] + 1e-9)), ts["t"].size)
    profiles = prof
    if frame == "band":
        if band is None:
            raise InputError(f"{folder.path}: no band-frame profiles on every window (measure.band), so no "
                             "steadiness in the band's frame")
        order, profiles = structure_order(band[0]), band[1]
    else:
        order = {**order, **momentum_order(prof)}
    return {"t": ts["t"][:n], "E": E[:n], "P": wall_power(ts, scene)[:n], "window_end": prof.t_end,
            "window_start": prof.t_start, "order": order, "profiles": profiles}


def _band_of(folder, prof) -> tuple[dict, Profiles] | None:
    """The band-frame order parameters of a run folder on the x-averaged windows and its band-frame profiles,
    or None without them."""
    from shearstudy.dem.measurements.windows import load
    from shearstudy.runfolder import BAND_LINE, BAND_PROFILES

    if not (folder.has(BAND_PROFILES) and folder.has(BAND_LINE)):
        return None
    bp = Profiles.load(folder.file(BAND_PROFILES))
    line = load(folder.file(BAND_LINE))
    if bp.n_windows != prof.n_windows or np.asarray(line["t_end"]).size != prof.n_windows:
        return None
    return band_order(bp, line["mean_window"], line.get("amplitude_window")), bp


def of_run(folder, scene=None, tracker: SteadinessTracker | None = None, frame: str = "channel") -> Steadiness:
    """Steadiness of a run folder (:func:`run_inputs`; ``frame`` "channel", the run's own stop rule, or "band"),
    with the scene's block length unless a tracker is given."""
    scene = scene or folder.scene()
    return (tracker or tracker_for(scene)).update(**run_inputs(folder, scene, frame))
