"""Local tests of the continuum theory against the DEM, slab by slab (issue "Which continuum theory reproduces
this DEM").

Four checks, each on the steady windows [t0, t1] of one or several runs (seeds):

1. :func:`momentum_balance` — the stress measurement's own test (docs/physics.md §8): in a steady state with
   u_y = 0 the momentum equations of docs/physics.md §1 give ∂_y P_xy = ∂_y P_yy = 0, so P_xy(y) and P_yy(y)
   (kinetic + collisional, ``stress.npz``) must be uniform and equal the stresses on both walls (wall forces of
   ``timeseries.csv``, :func:`shearstudy.study.measurements.wall_stresses`).
2. :func:`constitutive_test` — every slab of every seed against a closure of :mod:`shearstudy.theory.kinetic`,
   element by element (:data:`ELEMENTS`, each the measured quantity over the closure's, in the paper's
   normalisation of docs/physics.md §1 with u_y = 0):

   ``pressure``      P_yy/(νθ) against p(ν)/ν, i.e. P_yy/(p(ν)θ) (Eq. 21: P_yy = p(ν)θ when ∂_y u_y = 0);
   ``viscosity``     η_eff/2 := −P_xy/(θ^½ ∂_y u_x) against η(ν)/2 (Eq. 21: P_xy = −(η/2)θ^½∂_y u_x);
   ``conductivity``  κ_eff := −(q_y + λθ^{3/2}∂_yν)/(θ^½∂_yθ) against κ(ν) (Eq. 22), λ the closure's own;
   ``loss``          Γ/(ν²gθ^{3/2}) with Γ = χ measured (``dissipation.npz``) against the closure's χ at
                     ∂_y u_y = 0 over ν²gθ^{3/2}, i.e. (1−e²)/√(2π) × ``chi_factor`` (Eq. 23; for ``ekt``
                     also its correlation-length reduction at the slab's shear rate, docs/closures.md §4).

   The viscosity is tested only where |∂_y u_x| and the conductivity only where |∂_y θ| exceed ``n_sigma``
   times their errors; the other elements in every slab with 0 < ν < ν_c.  Slabs are classed
   (:func:`classify_slabs`) into the ``wall`` layer (slab centre within ``wall_layer`` σ of a wall crest, default
   :data:`WALL_LAYER`), else the ``dense`` band (ν ≥ ``nu_dense``, default :data:`DENSE_FACTOR` × ν̄, the run's
   channel mean), else the ``dilute`` bulk.  Per closure, element and region a :class:`RegionStat` gives the
   mean and median of the ratio measured/closure with errors.
3. :func:`wall_laws` — the Johnson–Jackson constants of Eqs. (29)–(32) (docs/physics.md §5) measured per case,
   seed and wall, and whether one (φ, Φ) describes them all.
4. :func:`heat_flux_check` — q_y integrated from each wall through the steady energy balance
   ∂_y q_y = −P_xy ∂_y u_x − χ (docs/physics.md §1, u_y = 0) against the measured q_y (a consistency check of the
   half-split collisional q^c_y, docs/physics.md §8).

Units (the paper's, Eqs. 19–20): y [σ], t [2σ/U], u [U/2], θ [U²/8], stresses [ρ_pU²/4], heat flux and
power per unit wall length [ρ_pU³/8], loss rate χ [ρ_pU³/(8σ)]; φ, Φ, ratios [1].

Averaging and errors.  :func:`steady_run` averages the profile windows inside [t0, t1]: ν and the stresses,
fluxes and loss plainly, u_x and θ weighted by ν (per-particle means, as
:func:`shearstudy.study.measurements.average_windows`).  Windows are correlated, so the error of each slab's mean
is the batch-means error of the window series (:data:`N_BATCHES` contiguous batches of windows; with fewer windows
every window is a batch, i.e. the window scatter), never less than the within-window block errors combined
(√Σerr²/n).  Wall stresses use :func:`~shearstudy.study.measurements.wall_stresses` (block means of the wall
series), the wall power and dE/dt :func:`~shearstudy.study.measurements.energy_balance`, both restricted to
[t0, t1].  Seeds combine (:func:`combine_runs`) as the seed mean ± the larger of the seed-to-seed standard error
and the combined within-seed error (:func:`shearstudy.study.measurements.combine`).  Derived quantities carry
first-order (linear) error propagation of independent inputs, evaluated by numerical differentiation.

Gradients (:func:`slab_gradient`): the central difference of Eq. (28), ∂_y f_k = (f_{k+1} − f_{k−1})/(y_{k+1} −
y_{k−1}), on the slab centres, one-sided (f_1 − f_0)/(y_1 − y_0) in the first and last slab; errors
√(err_{k+1}² + err_{k−1}²)/(y_{k+1} − y_{k−1}) from independent slab errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from scipy.stats import chi2 as _chi2_dist

from shearstudy.checks import integer, number
from shearstudy.errors import InputError
from shearstudy.theory import kinetic

#: the constitutive elements :func:`constitutive_test` compares
ELEMENTS = ("pressure", "viscosity", "conductivity", "loss")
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
    """Region of every slab (:data:`REGIONS`): ``wall`` if its centre lies within ``wall_layer`` σ of either end
    of the slab range (Δ/2 − |y − c| < wall_layer, Δ = ``height``, c = ``centre``: the wall crests in the
    x-averaged frame, in the band frame the outermost curves that stay inside the channel, which touch the wall
    layer somewhere along x), else ``dense`` if ν ≥ ``nu_dense``, else ``dilute``."""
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


# -- one steady run ----------------------------------------------------------------------------------------
_SLAB_FIELDS = ("nu", "ux", "theta", "Pxy", "Pyy", "qy", "chi")


@dataclass(frozen=True)
class SteadyRun:
    """The steady means over [t0, t1] of one run, or of several seeds (:func:`combine_runs`).

    Per slab (arrays over the slabs, bottom to top; each with ``*_err``): ``nu`` [1], ``ux`` [U/2], ``theta``
    [U²/8] (``profiles.npz``); ``Pxy``, ``Pyy`` [ρ_pU²/4] (kinetic + collisional), ``qy`` [ρ_pU³/8] (kinetic +
    spin + collisional; ``stress.npz``); ``chi`` [ρ_pU³/(8σ)], the measured loss rate of mobile pairs π D/(2Lh)
    (``dissipation.npz``; NaN without that measurement).

    Walls: ``u_top``, ``u_bot`` [U/2] the mean wall velocities; ``tau_top``, ``tau_bot``, ``p_top``, ``p_bot``
    [ρ_pU²/4] the shear and normal stress of the gas on each wall (:func:`~shearstudy.study.measurements.
    wall_stresses`: τ_top = πf_x,top/(LU²), τ_bot = −πf_x,bot/(LU²), p likewise); ``gamma_wall`` [ρ_pU³/8] the
    loss of the mobile–wall contacts per wall and unit wall length, ½·π(D_pw + Dt_pw)/(2L) (``dissipation.csv``;
    the file holds both walls together, so this is their mean); ``wall_power`` [ρ_pU³/8] the power both walls put
    in per unit length (= 2|τ|u_w) and ``dEdt`` the energy drift per unit length.  Each with ``*_err``.

    ``frame``: ``"x-averaged"`` (slabs of y, the channel from wall crest to wall crest) or ``"band"`` (slabs of
    the distance ỹ from the band centreline, only those inside the channel; :func:`steady_run`).
    """

    label: str
    seeds: tuple
    e: float
    tangential: bool
    nubar: float
    L: float
    y_edges: np.ndarray
    t0: float
    t1: float
    n_windows: int
    nu: np.ndarray
    nu_err: np.ndarray
    ux: np.ndarray
    ux_err: np.ndarray
    theta: np.ndarray
    theta_err: np.ndarray
    Pxy: np.ndarray
    Pxy_err: np.ndarray
    Pyy: np.ndarray
    Pyy_err: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    chi: np.ndarray
    chi_err: np.ndarray
    u_top: float = 1.0
    u_bot: float = -1.0
    tau_top: float = math.nan
    tau_top_err: float = math.nan
    tau_bot: float = math.nan
    tau_bot_err: float = math.nan
    p_top: float = math.nan
    p_top_err: float = math.nan
    p_bot: float = math.nan
    p_bot_err: float = math.nan
    gamma_wall: float = math.nan
    gamma_wall_err: float = math.nan
    wall_power: float = math.nan
    wall_power_err: float = math.nan
    dEdt: float = math.nan
    dEdt_err: float = math.nan
    frame: str = "x-averaged"

    def __post_init__(self):
        edges = np.asarray(self.y_edges, float)
        object.__setattr__(self, "y_edges", edges)
        n = edges.size - 1
        for name in _SLAB_FIELDS:
            for key in (name, name + "_err"):
                arr = np.asarray(getattr(self, key), float)
                if arr.shape != (n,):
                    raise InputError(f"{key} must have one value per slab ({n}), got shape {arr.shape}")
                object.__setattr__(self, key, arr)

    @property
    def y(self) -> np.ndarray:
        """Slab centres [σ]."""
        return 0.5 * (self.y_edges[1:] + self.y_edges[:-1])

    @property
    def h(self) -> np.ndarray:
        """Slab widths [σ]."""
        return np.diff(self.y_edges)

    @property
    def height(self) -> float:
        """Channel width Δ between the wall crests [σ]."""
        return float(self.y_edges[-1] - self.y_edges[0])

    @property
    def channel_nu(self) -> float:
        """Channel mean of the steady ν, (1/Δ) Σ ν h (docs/physics.md §4, E16) [1]."""
        ok = np.isfinite(self.nu)
        return float(np.sum(self.nu[ok] * self.h[ok]) / np.sum(self.h[ok]))

    @property
    def bulk_loss(self) -> tuple[float, float]:
        """∫χ dy over the channel [ρ_pU³/8] and its error (slab sum Σ χ h)."""
        return float(np.sum(self.chi * self.h)), float(math.sqrt(np.sum((self.chi_err * self.h) ** 2)))


def _load_folder(path: Path):
    """(measurements.Run, e) of a run folder, or a one-line InputError."""
    from shearstudy.runfolder import RunFolder
    from shearstudy.study import measurements as meas

    folder = RunFolder(path)
    if not folder.is_run or not folder.profiles_file.exists():
        raise InputError(f"run = {str(path)!r} is not a DEM run folder with profiles.npz")
    return meas.load_run(path), float(folder.theory()["e"])


def _match(t_end_a, t_end_b) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the windows two files share (same end time)."""
    a, b = np.round(np.asarray(t_end_a, float), 6), np.round(np.asarray(t_end_b, float), 6)
    common = np.intersect1d(a, b)
    return np.searchsorted(a, common), np.searchsorted(b, common)


FRAMES = ("x-averaged", "band")


def _on_edges(data: dict, source_edges, target_edges) -> dict:
    """The per-slab arrays (windows × slabs) of ``data`` moved from ``source_edges`` onto ``target_edges``, both
    on one lattice of whole slabs (the band frame's), NaN where the source has no slab."""
    src, tgt = np.asarray(source_edges, float), np.asarray(target_edges, float)
    h = float(tgt[1] - tgt[0])
    n_src, n_tgt = src.size - 1, tgt.size - 1
    shift = int(round((src[0] - tgt[0]) / h))
    if abs(src[0] - tgt[0] - shift * h) > 1e-6 * h or not np.allclose(np.diff(src), h):
        raise InputError("the band-frame files do not share one lattice of slabs (measure.bin)")
    lo, hi = max(shift, 0), min(shift + n_src, n_tgt)  # target slabs the source covers
    out = {}
    for k, v in data.items():
        v = np.asarray(v)
        if v.ndim == 2 and v.shape[1] == n_src and v.dtype.kind == "f":
            a = np.full((v.shape[0], n_tgt), np.nan)
            if hi > lo:
                a[:, lo:hi] = v[:, lo - shift:hi - shift]
            out[k] = a
        else:
            out[k] = v
    return out


def _frame_files(r, frame: str):
    """(profiles, stress windows, dissipation windows or None, slab areas of the dissipation [σ²] or None) of a
    loaded run in ``frame``, every per-slab array on the profiles' slabs."""
    from shearstudy.dem.measurements import windows
    from shearstudy.profiles import Profiles
    from shearstudy.profiles import FIELDS
    from shearstudy.runfolder import DISSIPATION_BAND_PROFILES, STRESS_BAND_PROFILES, STRESS_PROFILES

    path = Path(r.path)
    stress_name = STRESS_PROFILES if frame == "x-averaged" else STRESS_BAND_PROFILES
    if not (path / stress_name).exists():
        raise InputError(f"run = {str(path)!r} has no {stress_name}: run it with measure.stress = true"
                         + (" and measure.band = true (or it never formed a band)" if frame == "band" else ""))
    st = windows.load(path / stress_name)
    if frame == "x-averaged":
        d = r.dissipation_profiles
        area = None if d is None else float(r.scene.length) * np.diff(r.profiles.y_edges)
        return r.profiles, st, d, area
    # ν, u and θ from the stress file's own disks: the same frame (the smoothed centreline) as its stresses
    p = Profiles(y_edges=st["y_edges"], t_start=st["t_start"], t_end=st["t_end"], meta=dict(st["meta"]),
                 **{k: st[k] for f in FIELDS for k in (f, f + "_err")})
    d, area = None, None
    if (path / DISSIPATION_BAND_PROFILES).exists():
        d = windows.load(path / DISSIPATION_BAND_PROFILES)
        d = _on_edges(d, d["y_edges"], p.y_edges)
        area = d["area"]
    return p, st, d, area


def steady_run(run, t0: float, t1: float | None = None, *, label: str | None = None,
               n_batches: int = N_BATCHES, frame: str = "x-averaged") -> SteadyRun:
    """The steady means of run folder ``run`` (a path or a loaded :class:`~shearstudy.study.measurements.Run`)
    over the profile windows inside [``t0``, ``t1``] (``t1`` None: to the end), as a :class:`SteadyRun`.

    ``frame`` (:data:`FRAMES`): ``"x-averaged"`` uses ``profiles.npz``, ``stress.npz`` and ``dissipation.npz``
    (slabs of y); ``"band"`` the same quantities against the distance ỹ from the band centreline
    (``stress-band.npz``, which holds ν, u and θ of its own disks, and ``dissipation-band.npz``, both in the
    time-averaged centreline's frame; docs/physics.md §8–9), on the ỹ slabs whose curves stayed inside the
    channel, so there is no wall layer.  ``dissipation.*`` is optional (``chi``,
    ``gamma_wall`` NaN without it).  ``label`` names the case (default: the scene name).  The wall values are
    frame-free.  Averages and errors: module docstring.
    """
    from shearstudy.study import measurements as meas

    t0 = number(t0, "t0", 0.0, math.inf)
    if t1 is not None:
        t1 = number(t1, "t1", t0, math.inf, lo_open=True)
    n_batches = integer(n_batches, "n_batches", 2)
    if frame not in FRAMES:
        raise InputError(f"frame = {frame!r} must be one of {', '.join(FRAMES)}")
    if isinstance(run, meas.Run):
        r = run
        from shearstudy.runfolder import RunFolder

        e = float(RunFolder(r.path).theory()["e"])
    else:
        r, e = _load_folder(Path(run))
    p, st, d, area = _frame_files(r, frame)
    t_last = float(p.t_end[-1])
    t1 = t_last if t1 is None else t1
    ip, is_ = _match(p.t_end, st["t_end"])
    keep = (p.t_start[ip] >= t0 - 1e-9) & (p.t_end[ip] <= t1 + 1e-9)
    if not keep.any():
        raise InputError(f"t0, t1 = {t0:g}, {t1:g}: no {frame} profile window of {r.path} lies inside; allowed: an "
                         f"interval covering windows of [{float(p.t_start[0]):g}, {t_last:g}]")
    ip, is_ = ip[keep], is_[keep]
    if not np.allclose(st["y_edges"], p.y_edges):
        raise InputError(f"run = {str(r.path)!r}: the stress and profile files use different slabs")
    out = {}
    out["nu"], out["nu_err"] = window_average(p.nu[ip], p.nu_err[ip], n_batches=n_batches)
    w = np.where(np.isfinite(p.nu[ip]), p.nu[ip], 0.0)
    for name in ("ux", "theta"):
        out[name], out[name + "_err"] = window_average(getattr(p, name)[ip], getattr(p, name + "_err")[ip],
                                                       weights=w, n_batches=n_batches)
    for name in ("Pxy", "Pyy", "qy"):
        err = st[name + "_err"][is_] if name + "_err" in st else None
        out[name], out[name + "_err"] = window_average(st[name][is_], err, n_batches=n_batches)
    h = np.diff(p.y_edges)
    L = float(r.scene.length)
    nan_slabs = np.full(h.size, np.nan)
    out["chi"], out["chi_err"] = nan_slabs, nan_slabs.copy()
    if d is not None:
        ia, ib = _match(p.t_end[ip], d["t_end"])
        if ia.size:
            a = np.asarray(area, float)
            a = a[ib] if a.ndim == 2 else a
            with np.errstate(invalid="ignore", divide="ignore"):
                to_chi = math.pi / (2.0 * np.where(a > 0, a, np.nan))  # slab power -> χ = π D/(2 × slab area)
            D_err = d["D_err"][ib] if "D_err" in d else None
            out["chi"], out["chi_err"] = window_average(to_chi * d["D"][ib],
                                                        None if D_err is None else to_chi * D_err,
                                                        n_batches=n_batches)
    edges = p.y_edges
    if frame == "band":  # keep the ỹ slabs that hold every field (curves inside the channel, band present)
        full = np.isfinite(out["nu"]) & np.isfinite(out["Pyy"]) & np.isfinite(out["theta"])
        if not full.any():
            raise InputError(f"run = {str(r.path)!r}: no band-frame slab holds both profiles and stresses "
                             f"in [{t0:g}, {t1:g}]")
        k0, k1 = int(np.flatnonzero(full)[0]), int(np.flatnonzero(full)[-1]) + 1
        out = {k: v[k0:k1] for k, v in out.items()}
        edges = edges[k0:k1 + 1]
    walls = _wall_values(r, t0, t1)
    return SteadyRun(label=label if label is not None else str(r.scene.name), seeds=(int(r.seed),), e=e,
                     tangential=bool(r.scene.contact.tangential), nubar=float(r.scene.box.nubar), L=L,
                     y_edges=edges, t0=t0, t1=t1, n_windows=int(ip.size), frame=frame, **out, **walls)


def _wall_values(r, t0: float, t1: float) -> dict:
    """The frame-free wall values of :class:`SteadyRun` over (t0, t1] of a loaded run."""
    from shearstudy.study import measurements as meas

    L = float(r.scene.length)
    ts = r.ts
    k = (ts["t"] > t0) & (ts["t"] <= t1 + 1e-9)
    sliced = replace(r, ts={c: v[k] for c, v in ts.items()},
                     dissipation=None if r.dissipation is None else
                     {c: v[(r.dissipation["t"] > t0) & (r.dissipation["t"] <= t1 + 1e-9)]
                      for c, v in r.dissipation.items()})
    ws = meas.wall_stresses(sliced, t0)
    walls = {key: ws[key] for key in ("tau_top", "tau_top_err", "tau_bot", "tau_bot_err", "p_top", "p_top_err",
                                      "p_bot", "p_bot_err")}
    U = float(r.scene.walls.U)
    for c, name in (("vwall_top", "u_top"), ("vwall_bot", "u_bot")):
        v = ts[c][k] if c in ts else np.zeros(0)
        if np.isfinite(v).any():  # Eq. (8) walls move with the gas; prescribed walls (empty column) move at ±U/2
            walls[name] = float(np.nanmean(2.0 * v / U))
    eb = meas.energy_balance(sliced, t0)
    walls.update(wall_power=eb["wall_power"], wall_power_err=eb["wall_power_err"], dEdt=eb["dEdt"],
                 dEdt_err=eb["dEdt_err"])
    dis = sliced.dissipation
    if dis is not None and dis["t"].size >= 2:
        per_wall = 0.5 * math.pi / (2.0 * L)  # (mU²/2)/(2σ/U) of both walls -> ρ_pU³/8 per wall per length
        tang = dis["Dt_pw"] if "Dt_pw" in dis else np.zeros_like(dis["D_pw"])
        loss = per_wall * (dis["D_pw"] + np.where(np.isfinite(tang), tang, 0.0))
        walls["gamma_wall"], walls["gamma_wall_err"] = meas.block_mean(loss)
    return walls


_WALL_SCALARS = ("u_top", "u_bot", "tau_top", "tau_bot", "p_top", "p_bot", "gamma_wall", "wall_power", "dEdt")


def combine_runs(runs: Sequence[SteadyRun], label: str | None = None) -> SteadyRun:
    """The seed mean of steady runs on the same slabs: every slab field and wall value as the mean over seeds ±
    the larger of the seed-to-seed standard error and the combined within-seed error
    (:func:`shearstudy.study.measurements.combine`).  One run is returned unchanged."""
    from shearstudy.study.measurements import combine

    runs = _steady_list(runs)
    if len(runs) == 1:
        return runs[0] if label is None else replace(runs[0], label=label)
    if len({r.frame for r in runs}) > 1:
        raise InputError("runs must share one frame to be combined (x-averaged or band), got "
                         + ", ".join(sorted({r.frame for r in runs})))
    if runs[0].frame == "band":  # each seed keeps the ỹ slabs inside its channel: combine on their union
        runs = _on_union(runs)
    ref = runs[0]
    for r in runs[1:]:
        if r.y_edges.shape != ref.y_edges.shape or not np.allclose(r.y_edges, ref.y_edges):
            raise InputError("runs must share one set of slabs (same box.height and measure.bin) to be combined")
        if abs(r.e - ref.e) > 1e-9:
            raise InputError(f"runs must share one restitution e to be combined (got {ref.e:g} and {r.e:g})")
    kw = {}
    for name in _SLAB_FIELDS:
        v = np.array([getattr(r, name) for r in runs])
        e = np.array([getattr(r, name + "_err") for r in runs])
        pairs = [combine(v[:, k], e[:, k]) for k in range(v.shape[1])]
        kw[name] = np.array([a for a, _ in pairs])
        kw[name + "_err"] = np.array([b for _, b in pairs])
    for name in _WALL_SCALARS:
        vals = [getattr(r, name) for r in runs]
        errs = [getattr(r, name + "_err", 0.0) for r in runs]
        kw[name], err = combine(vals, errs)
        if hasattr(ref, name + "_err"):
            kw[name + "_err"] = err
    return replace(ref, label=label if label is not None else ref.label,
                   seeds=tuple(s for r in runs for s in r.seeds), n_windows=sum(r.n_windows for r in runs),
                   t0=min(r.t0 for r in runs), t1=max(r.t1 for r in runs), **kw)


def _on_union(runs: list[SteadyRun]) -> list[SteadyRun]:
    """Band-frame steady runs on the union of their ỹ slabs (one lattice; NaN where a seed has no slab)."""
    h = float(runs[0].h[0])
    lo, hi = min(r.y_edges[0] for r in runs), max(r.y_edges[-1] for r in runs)
    edges = lo + h * np.arange(int(round((hi - lo) / h)) + 1)
    out = []
    for r in runs:
        names = [n for f in _SLAB_FIELDS for n in (f, f + "_err")]
        moved = _on_edges({n: getattr(r, n)[None, :] for n in names}, r.y_edges, edges)
        out.append(replace(r, y_edges=edges, **{n: moved[n][0] for n in names}))
    return out


def _steady_list(runs, t0=None, t1=None, n_batches: int = N_BATCHES) -> list[SteadyRun]:
    """``runs`` (one or a sequence of SteadyRun, run folders or loaded runs) as a list of SteadyRun."""
    if isinstance(runs, Mapping):
        raise InputError("runs must be one run or a sequence of runs here (a mapping case -> runs only for wall_laws)")
    if isinstance(runs, (SteadyRun, str, Path)) or not isinstance(runs, Sequence):
        runs = [runs]
    out = []
    for r in runs:
        if isinstance(r, SteadyRun):
            out.append(r)
            continue
        if t0 is None:
            raise InputError("t0 is required when runs are given as run folders (the start of the steady windows)")
        out.append(steady_run(r, t0, t1, n_batches=n_batches))
    if not out:
        raise InputError("runs must name at least one run")
    return out


# -- 1. momentum balance -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class MomentumBalance:
    """The steady momentum balance (docs/physics.md §1 with u_y = 0, §8): uniform P_xy, P_yy equal to the walls'.

    ``y`` slab centres [σ]; ``Pxy``, ``Pyy`` (± ``*_err``) the seed-mean slab stresses [ρ_pU²/4];
    ``tau_top``, ``tau_bot``, ``p_top``, ``p_bot`` (± err) each wall's stress and ``tau_wall``, ``p_wall`` their
    mean (½(top + bottom), error ½√(err_top² + err_bot²)); ``pxy_z``, ``pyy_z`` the pulls
    (P(y) − P_wall)/√(err(y)² + err_wall²) and ``pxy_rms_over_err``, ``pyy_rms_over_err`` their RMS over the
    slabs (≈ 1 for a correct, uniform stress with correct errors).  ``seeds``, ``t0``, ``t1``, ``label``:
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
    zx, rx = _rms_pull(r.Pxy, r.Pxy_err, tau, tau_err)
    zy, ry = _rms_pull(r.Pyy, r.Pyy_err, p, p_err)
    return MomentumBalance(label=r.label, seeds=r.seeds, t0=r.t0, t1=r.t1, y=r.y, Pxy=r.Pxy, Pxy_err=r.Pxy_err,
                           Pyy=r.Pyy, Pyy_err=r.Pyy_err, tau_top=r.tau_top, tau_top_err=r.tau_top_err,
                           tau_bot=r.tau_bot, tau_bot_err=r.tau_bot_err, p_top=r.p_top, p_top_err=r.p_top_err,
                           p_bot=r.p_bot, p_bot_err=r.p_bot_err, tau_wall=tau, tau_wall_err=tau_err, p_wall=p,
                           p_wall_err=p_err, pxy_z=zx, pyy_z=zy, pxy_rms_over_err=rx, pyy_rms_over_err=ry,
                           frame=r.frame)


# -- 2. local constitutive test ----------------------------------------------------------------------------
def _coefficients(model: kinetic.Closure, nu, e: float) -> kinetic.Coefficients:
    """The closure's coefficients at ν, NaN where ν is outside (0, ν_c) (g is meaningless there, §3)."""
    nu = np.asarray(nu, float)
    ok = (nu > 0.0) & (nu < kinetic.NU_C)
    c = model.coefficients(np.where(ok, nu, 0.3), e)
    masked = {k: np.where(ok, getattr(c, k), np.nan)
              for k in ("g", "nu2g", "dnu2g", "p", "dp", "xi", "eta", "kappa", "lam", "loss_base")}
    return replace(c, nu=nu, **masked)


def _element_functions(model: kinetic.Closure, e: float) -> dict:
    """Per element: (measured(**inputs), closure(**inputs)), the quantities of the module docstring."""

    def co(nu):
        return _coefficients(model, nu, e)

    def loss_closure(nu, theta, dux, **_):
        c = co(nu)
        with np.errstate(invalid="ignore", divide="ignore"):
            # Eq. (23) at ∂_y u_y = 0 (steady, u_y = 0) over ν²gθ^{3/2}: (1−e²)/√(2π) × chi_factor (× ekt reduction)
            return model.chi(c, theta, 0.0, dux) / (c.nu2g * theta**1.5)

    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            # Eq. (21) with ∂_y u_y = 0: P_yy = p(ν) θ, compared as P_yy/(νθ) against p(ν)/ν
            "pressure": (lambda Pyy, nu, theta, **_: Pyy / (nu * theta),
                         lambda nu, **_: co(nu).p / nu),
            # Eq. (21): P_xy = −(η/2) θ^½ ∂_y u_x
            "viscosity": (lambda Pxy, dux, theta, **_: -Pxy / (dux * np.sqrt(theta)),
                          lambda nu, **_: 0.5 * co(nu).eta),
            # Eq. (22): q_y = −κ θ^½ ∂_yθ − λ θ^{3/2} ∂_yν, solved for κ with the closure's λ
            "conductivity": (lambda qy, nu, theta, dtheta, dnu, **_:
                             -(qy + co(nu).lam * theta**1.5 * dnu) / (np.sqrt(theta) * dtheta),
                             lambda nu, **_: co(nu).kappa),
            # Eq. (23): Γ = χ measured over ν²g θ^{3/2}
            "loss": (lambda chi, nu, theta, **_: chi / (co(nu).nu2g * theta**1.5), loss_closure),
        }


_INPUTS = {"pressure": ("Pyy", "nu", "theta"), "viscosity": ("Pxy", "dux", "theta", "nu"),
           "conductivity": ("qy", "nu", "theta", "dtheta", "dnu"), "loss": ("chi", "nu", "theta", "dux")}


@dataclass(frozen=True)
class ElementComparison:
    """One constitutive element against one closure, per slab (arrays over every slab of every seed).

    ``measured`` ± ``measured_err`` the DEM quantity and ``closure_value`` the closure's (module docstring;
    numbers in the paper's normalisation, whose units follow from Eqs. 19–20: pressure P_yy/(νθ) vs p/ν
    [2ρ_p], viscosity −P_xy/(θ^½∂_yu_x) vs η/2 [√2 ρ_pσ], conductivity κ_eff vs κ [2√2 ρ_pσ], loss
    Γ/(ν²gθ^{3/2}) vs (1−e²)/√(2π)·chi_factor [2√2 ρ_p/σ]); ``ratio`` = measured/closure [1] ±
    ``ratio_err`` (ν's error included through the closure); ``used`` the slabs that enter the statistics
    (finite, 0 < ν < ν_c, the gradient resolved where one is needed); ``regions`` the :class:`RegionStat` per
    region of :data:`REGIONS` plus ``"all"``.
    """

    element: str
    closure: str
    measured: np.ndarray
    measured_err: np.ndarray
    closure_value: np.ndarray
    ratio: np.ndarray
    ratio_err: np.ndarray
    used: np.ndarray
    regions: dict


@dataclass(frozen=True)
class ConstitutiveTest:
    """Every slab of every steady seed against the closures (module docstring, item 2).

    Per slab (arrays over all slabs of all seeds, seed after seed): ``seed``, ``y`` [σ], ``region`` (str of
    :data:`REGIONS`), ``nu``, ``theta``, ``Pxy``, ``Pyy``, ``qy``, ``chi`` with errors, and the gradients
    ``dux`` [U/(2σ)], ``dtheta`` [U²/(8σ)], ``dnu`` [1/σ] with errors (:func:`slab_gradient`).  ``e`` the
    restitution the closures use; ``wall_layer`` [σ], ``nu_dense`` [1] (per seed, the threshold used),
    ``n_sigma`` the classification and resolution settings; ``closures`` the closure keys
    (:meth:`~shearstudy.theory.kinetic.Closure.describe`: the name, with its parameters for ``ekt`` and
    ``measured-cooling``);
    ``comparisons[closure][element]`` an :class:`ElementComparison`.
    """

    label: str
    seeds: tuple
    e: float
    wall_layer: float
    nu_dense: tuple
    n_sigma: float
    closures: tuple
    seed: np.ndarray
    y: np.ndarray
    region: np.ndarray
    nu: np.ndarray
    nu_err: np.ndarray
    theta: np.ndarray
    theta_err: np.ndarray
    Pxy: np.ndarray
    Pxy_err: np.ndarray
    Pyy: np.ndarray
    Pyy_err: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    chi: np.ndarray
    chi_err: np.ndarray
    dux: np.ndarray
    dux_err: np.ndarray
    dtheta: np.ndarray
    dtheta_err: np.ndarray
    dnu: np.ndarray
    dnu_err: np.ndarray
    comparisons: dict = field(repr=False)
    models: dict = field(repr=False, default_factory=dict)
    frame: str = "x-averaged"  # the steady runs' (SteadyRun.frame)

    def stat(self, closure: str, element: str, region: str = "all") -> RegionStat:
        """The :class:`RegionStat` of ``element`` against ``closure`` in ``region`` (or ``"all"``)."""
        if closure not in self.comparisons:
            raise InputError(f"closure = {closure!r} was not compared; allowed: {', '.join(self.closures)}")
        if element not in ELEMENTS:
            raise InputError(f"element = {element!r} is not known; allowed: {', '.join(ELEMENTS)}")
        if region not in (*REGIONS, "all"):
            raise InputError(f"region = {region!r} is not known; allowed: {', '.join((*REGIONS, 'all'))}")
        return self.comparisons[closure][element].regions[region]

    def table(self) -> str:
        """A Markdown table: per element and region the mean ratio measured/closure ± error (n slabs) per closure,
        with "✗" where it differs from 1 by more than :data:`PULL_LIMIT` errors."""
        head = "| element | region | " + " | ".join(self.closures) + " |"
        rows = [head, "|" + "---|" * (2 + len(self.closures))]
        for el in ELEMENTS:
            for reg in (*REGIONS, "all"):
                cells = []
                for c in self.closures:
                    s = self.stat(c, el, reg)
                    if s.n == 0:
                        cells.append("no slabs")
                    else:
                        mark = " ✗" if s.verdict == "fails" else ""
                        cells.append(f"{s.mean:.3g} ± {s.mean_err:.2g} (n = {s.n}){mark}")
                rows.append(f"| {el} | {reg} | " + " | ".join(cells) + " |")
        return "\n".join(rows)


def _closure_models(closures, closure_params) -> dict:
    if isinstance(closures, (str, kinetic.Closure)):
        closures = (closures,)
    if not closures:
        raise InputError(f"closures must name at least one closure; allowed: {', '.join(kinetic.CLOSURES)}")
    params = dict(closure_params or {})
    out = {}
    for c in closures:
        model = c if isinstance(c, kinetic.Closure) else kinetic.get_closure(c, params.get(c))
        out[model.describe()] = model
    return out


def constitutive_test(runs, t0: float | None = None, t1: float | None = None, *,
                      closures=DEFAULT_CLOSURES, closure_params: Mapping[str, dict] | None = None,
                      wall_layer: float = WALL_LAYER, nu_dense: float | None = None, n_sigma: float = N_SIGMA,
                      n_batches: int = N_BATCHES) -> ConstitutiveTest:
    """Every slab of every seed of ``runs`` (one case, one e) against each closure, element by element.

    ``runs``: :class:`SteadyRun` (s) or run folders (``t0``, ``t1`` as :func:`steady_run`).  ``closures``:
    names of :data:`shearstudy.theory.kinetic.CLOSURES` or :class:`~shearstudy.theory.kinetic.Closure` objects;
    ``closure_params`` maps a name to its parameters (``{"measured-cooling": {"mu": 0.0}}``).  ``wall_layer``
    [σ] in [0, Δ/2], ``nu_dense`` in (0, 1] (None: :data:`DENSE_FACTOR` × each seed's channel-mean ν̄),
    ``n_sigma`` > 0: module docstring.  Returns a :class:`ConstitutiveTest`.
    """
    steady = _steady_list(runs, t0, t1, n_batches)
    e = steady[0].e
    if len({r.frame for r in steady}) > 1:
        raise InputError("runs must share one frame (x-averaged or band) for one constitutive test")
    if any(abs(r.e - e) > 1e-9 for r in steady):
        raise InputError("runs must share one restitution e (one case at a time); got "
                         + ", ".join(f"{r.e:g}" for r in steady))
    n_sigma = number(n_sigma, "n_sigma", 0.0, math.inf, lo_open=True)
    half = min(r.height for r in steady) / 2
    wall_layer = number(wall_layer, "wall_layer", 0.0, half)
    if nu_dense is not None:
        nu_dense = number(nu_dense, "nu_dense", 0.0, 1.0, lo_open=True)
    models = _closure_models(closures, closure_params)
    cols: dict[str, list] = {}
    thresholds = []
    for r in steady:
        # the dense threshold: DENSE_FACTOR × the channel mean (the band frame covers part of the channel only:
        # there the scene's ν̄)
        mean_nu = r.channel_nu if r.frame == "x-averaged" else r.nubar
        thr = DENSE_FACTOR * mean_nu if nu_dense is None else nu_dense
        thresholds.append(float(thr))
        dux, dux_err = slab_gradient(r.ux, r.ux_err, r.y)
        dth, dth_err = slab_gradient(r.theta, r.theta_err, r.y)
        dnu, dnu_err = slab_gradient(r.nu, r.nu_err, r.y)
        per = {"seed": np.full(r.y.size, r.seeds[0] if len(r.seeds) == 1 else -1), "y": r.y,
               "region": classify_slabs(r.y, r.nu, r.height, wall_layer, thr,
                                        centre=0.5 * (r.y_edges[0] + r.y_edges[-1])),
               "dux": dux, "dux_err": dux_err, "dtheta": dth, "dtheta_err": dth_err, "dnu": dnu, "dnu_err": dnu_err}
        for name in ("nu", "theta", "Pxy", "Pyy", "qy", "chi"):
            per[name], per[name + "_err"] = getattr(r, name), getattr(r, name + "_err")
        for k, v in per.items():
            cols.setdefault(k, []).append(np.asarray(v))
    data = {k: np.concatenate(v) for k, v in cols.items()}
    region = data.pop("region")
    seed, y = data.pop("seed"), data.pop("y")
    valid_nu = (data["nu"] > 0) & (data["nu"] < kinetic.NU_C)
    resolved = {"viscosity": np.abs(data["dux"]) > n_sigma * data["dux_err"],
                "conductivity": np.abs(data["dtheta"]) > n_sigma * data["dtheta_err"]}
    comparisons = {}
    for key, model in models.items():
        fns = _element_functions(model, e)
        comparisons[key] = {}
        for el in ELEMENTS:
            meas_fn, th_fn = fns[el]
            names = _INPUTS[el]
            values = {n: data[n] for n in names}
            errors = {n: data[n + "_err"] for n in names}
            with np.errstate(invalid="ignore", divide="ignore"):
                measured, measured_err = propagate(meas_fn, values, errors)
                closure_value = np.asarray(th_fn(**values), float)

                def ratio_fn(_m=meas_fn, _t=th_fn, **kw):
                    return _m(**kw) / _t(**kw)

                ratio, ratio_err = propagate(ratio_fn, values, errors)
            used = valid_nu & np.isfinite(ratio) & np.isfinite(ratio_err) & resolved.get(el, True)
            regs = {reg: region_stat(ratio[used & (region == reg)], ratio_err[used & (region == reg)])
                    for reg in REGIONS}
            regs["all"] = region_stat(ratio[used], ratio_err[used])
            comparisons[key][el] = ElementComparison(el, key, measured, measured_err, closure_value, ratio,
                                                     ratio_err, used, regs)
    return ConstitutiveTest(label=steady[0].label, seeds=tuple(s for r in steady for s in r.seeds), e=e,
                            wall_layer=wall_layer, nu_dense=tuple(thresholds), n_sigma=n_sigma,
                            closures=tuple(models), seed=seed, y=y, region=region, comparisons=comparisons,
                            models=models, frame=steady[0].frame, **data)


def closure_curves(test: ConstitutiveTest, nu=None) -> dict:
    """The closures' side of every element on a ν grid, for plotting: ``{closure: {element: array}}`` plus
    ``"nu"``.  The loss of ``ekt`` is drawn at zero shear rate (its reduction needs the local ∂_y u_x)."""
    grid = np.linspace(0.01, 0.8, 200) if nu is None else np.asarray(nu, float)
    out = {"nu": grid}
    for key in test.closures:
        model = test.models[key]
        fns = _element_functions(model, test.e)
        values = {"nu": grid, "theta": np.ones_like(grid), "dux": None}
        out[key] = {el: np.asarray(fns[el][1](**values), float) * np.ones_like(grid) for el in ELEMENTS}
    return out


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


def heat_flux_check(runs, t0: float | None = None, t1: float | None = None, *,
                    n_batches: int = N_BATCHES) -> HeatFluxCheck:
    """q_y from the energy balance integrated from each wall, against the measured q_y (seeds combined).

    Needs the dissipation measurement (χ and Γ); raises :class:`InputError` without it.
    """
    r = combine_runs(_steady_list(runs, t0, t1, n_batches))
    if not (np.all(np.isfinite(r.chi)) and np.isfinite(r.gamma_wall)):
        raise InputError("runs have no dissipation measurement (measure.dissipation = true is needed for χ and Γ)")
    h = r.h
    piece = r.chi * h
    piece_var = (r.chi_err * h) ** 2
    above = np.concatenate([np.cumsum(piece[::-1])[::-1][1:], [0.0]]) + 0.5 * piece  # ∫_y^{Δ/2} χ
    below = np.concatenate([[0.0], np.cumsum(piece)[:-1]]) + 0.5 * piece  # ∫_{−Δ/2}^y χ
    above_var = np.concatenate([np.cumsum(piece_var[::-1])[::-1][1:], [0.0]]) + 0.25 * piece_var
    below_var = np.concatenate([[0.0], np.cumsum(piece_var)[:-1]]) + 0.25 * piece_var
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
