"""The steady state of a case, measured on the state the theory describes: per seed by its energy balance, and
in both frames — x-averaged and the dense band's own.

* Steadiness per seed: the criterion of :mod:`shearstudy.dem.steadiness` (energy balance, order parameters,
  profiles, block by block), taken from the run's own summary when it stopped at steady (``time.stop =
  "steady"``), else evaluated on its files.  A seed's steady window is [t_steady, t_end]; a seed that never
  met the criterion is reported by name and, so that a case is never empty, stands in with its last two
  blocks, flagged ``steady = False``.
* The ensemble: every seed averaged over its own steady window (ν plain, u and θ ν-weighted), then over seeds
  with the seed-to-seed standard error (or, for one seed, the error of its correlated windows by batch
  means).  The same in the band frame (``band.npz`` of each seed).
* The band: its centreline height, undulation amplitude and wavelength over the steady windows (mean ± error
  over seeds, and the spread over seeds and time), its drift and diffusion in y, the peak ν of both frames.

Units: the paper's (lengths σ, time 2σ/U).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from shearstudy import stats
from shearstudy.dem import band as band_mod
from shearstudy.dem import steadiness as steady_mod
from shearstudy.dem.measurements.windows import load as load_windows
from shearstudy.errors import InputError
from shearstudy.profiles import Profiles
from shearstudy.runfolder import BAND_LINE, BAND_PROFILES, RunFolder
from shearstudy.study import measurements as meas


@dataclass
class SeedSteady:
    """One seed's steady window and the evidence (energy ratio = |dE/dt| / loss over it)."""

    seed: int
    t_steady: float | None
    t_from: float  # start of the window used (t_steady, or the last two blocks if not steady)
    t_end: float
    steady: bool
    energy_ratio: float
    energy_ratio_err: float
    stop_reason: str


@dataclass
class CaseSteady:
    """A case's steady state over its seeds; names match ``results.json`` ``cases[case]["steady"]``."""

    t_steady: float | None  # the ensemble's: the latest onset among the steady seeds
    t_steady_seeds: list
    energy_ratio: float
    energy_ratio_err: float
    criterion: str
    seeds: list = field(default_factory=list)  # SeedSteady per seed
    not_steady: list = field(default_factory=list)  # seeds that never met the criterion before their end

    def as_dict(self) -> dict:
        out = asdict(self)
        return out


def seed_steadiness(run: meas.Run) -> SeedSteady:
    """The seed's steadiness: from its summary when it stopped at steady, else by the criterion on its files."""
    folder = RunFolder(run.path)
    summary = folder.summary() or {}
    scene = run.scene
    verdict = steady_mod.of_run(folder, scene)
    t_steady = verdict.t_steady
    block = scene.time.steady_block
    t_end = run.t_end
    if t_steady is None:
        t_from = max(float(run.profiles.t_start[0]), t_end - 2 * block)
    else:
        t_from = float(t_steady)
    return SeedSteady(seed=run.seed, t_steady=t_steady, t_from=t_from, t_end=t_end, steady=t_steady is not None,
                      energy_ratio=verdict.energy_ratio, energy_ratio_err=verdict.energy_ratio_err,
                      stop_reason=str(summary.get("reason", "")))


def case_steadiness(runs: list[meas.Run]) -> CaseSteady:
    per = [seed_steadiness(r) for r in runs]
    ok = [s for s in per if s.steady]
    ratios = np.array([s.energy_ratio for s in per], float)
    errs = np.array([s.energy_ratio_err for s in per], float)
    good = np.isfinite(ratios)
    ratio = float(np.mean(ratios[good])) if good.any() else math.nan
    ratio_err = (float(math.sqrt(np.nansum(errs[good] ** 2)) / good.sum()) if good.any() else math.nan)
    if good.sum() > 1:
        ratio_err = max(ratio_err, float(np.std(ratios[good], ddof=1) / math.sqrt(good.sum())))
    criterion = steady_mod.tracker_for(runs[0].scene).criterion(list(steady_mod.ORDER_NAMES))
    return CaseSteady(t_steady=max((s.t_steady for s in ok), default=None),
                      t_steady_seeds=[s.t_steady for s in per], energy_ratio=ratio, energy_ratio_err=ratio_err,
                      criterion=criterion, seeds=per, not_steady=[s.seed for s in per if not s.steady])


def band_profiles(run: meas.Run) -> Profiles | None:
    f = RunFolder(run.path).file(BAND_PROFILES)
    return Profiles.load(f) if f.exists() else None


def steady_band_ensemble(runs: list[meas.Run], steady: CaseSteady, n_blocks: int = 5) -> Profiles | None:
    """Band-frame profiles over each seed's steady window, averaged over seeds (None without band data)."""
    windows = {s.seed: (s.t_from, s.t_end) for s in steady.seeds}
    per = []
    for r in runs:
        p = band_profiles(r)
        if p is None:
            continue
        t0, t1 = windows[r.seed]
        keep = (p.t_start >= t0 - 1e-9) & (p.t_end <= t1 + 1e-9)
        if keep.any():
            per.append(p.select(keep))
    if not per:
        return None
    try:
        prof = band_mod.average_band_frame(per, n_blocks=n_blocks)
    except InputError:
        return None
    prof.meta.update(label="steady, band frame", n_seeds=len(per), windows={str(k): list(v) for k, v in windows.items()})
    return prof


@dataclass
class BandStats:
    """The band over the steady windows; names match ``results.json`` ``cases[case]["band"]`` (σ, 2σ/U)."""

    amplitude: float
    amplitude_err: float
    wavelength: float
    wavelength_err: float
    centre_mean: float
    centre_std: float  # spread of the centreline height over seeds and time
    centre_err: float  # standard error of the mean height over seeds
    peak_nu_xavg: float
    peak_nu_xavg_err: float
    peak_nu_band: float
    peak_nu_band_err: float
    width_xavg: float
    width_band: float
    drift: float
    drift_err: float
    diffusion: float
    diffusion_err: float
    band_fraction: float  # fraction of steady samples in which a band was detected
    n_seeds: int
    #: the undulation amplitude's relaxation time (2σ/U, mean over seeds, :func:`shearstudy.stats.relaxation_time`
    #: of each seed's per-sample amplitude): how long an undulation lasts before the band forgets it
    amplitude_relaxation: float = math.nan
    amplitude_relaxation_err: float = math.nan

    def as_dict(self) -> dict:
        return asdict(self)


def _line(run: meas.Run) -> dict | None:
    f = RunFolder(run.path).file(BAND_LINE)
    return load_windows(f) if f.exists() else None


def _peak(prof: Profiles | None) -> tuple[float, float]:
    if prof is None or not np.any(np.isfinite(prof.nu[0])):
        return math.nan, math.nan
    i = int(np.nanargmax(prof.nu[0]))
    return float(prof.nu[0][i]), float(prof.nu_err[0][i])


def band_statistics(runs: list[meas.Run], steady: CaseSteady, xavg: Profiles, band: Profiles | None) -> BandStats:
    windows = {s.seed: (s.t_from, s.t_end) for s in steady.seeds}
    amp, lam, mean, series, found, drifts, diffs, relax = [], [], [], [], [], [], [], []
    for r in runs:
        line = _line(r)
        if line is None:
            continue
        t0, t1 = windows[r.seed]
        t = np.asarray(line["t"], float).ravel()
        keep = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
        has = np.asarray(line["has_band"], float).ravel()[keep] > 0
        found.append(has.mean() if has.size else 0.0)
        if not has.any():
            continue
        tt = t[keep][has]
        yc = np.asarray(line["mean"], float).ravel()[keep][has]
        a_t = np.asarray(line["amplitude"], float).ravel()[keep][has]
        amp.append(np.nanmean(a_t))
        if a_t.size > 20 and np.all(np.isfinite(a_t)):
            relax.append(stats.relaxation_time(a_t, dt=float(np.median(np.diff(tt)))))
        lam.append(np.nanmedian(np.asarray(line["wavelength"], float).ravel()[keep][has]))
        mean.append(np.mean(yc))
        series.append(yc)
        if yc.size > 20:
            d = band_mod.drift(tt, yc)
            drifts.append((d.speed, d.error))
            try:
                D = band_mod.diffusion(tt, yc - np.mean(yc))
                diffs.append((D.coefficient, D.error))
            except InputError:
                pass

    def mean_err(v):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return math.nan, math.nan
        return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan)

    def combine(pairs):
        if not pairs:
            return math.nan, math.nan
        v = np.array([p[0] for p in pairs]); e = np.array([p[1] for p in pairs])
        return float(v.mean()), float(math.sqrt(np.nansum(e**2)) / len(v))

    a, a_e = mean_err(amp)
    w, w_e = mean_err(lam)
    c, c_e = mean_err(mean)
    allc = np.concatenate(series) if series else np.array([math.nan])
    px, px_e = _peak(xavg)
    pb, pb_e = _peak(band)
    dr, dr_e = combine(drifts)
    df, df_e = combine(diffs)
    rl, rl_e = mean_err(relax)
    return BandStats(amplitude=a, amplitude_err=a_e, wavelength=w, wavelength_err=w_e, centre_mean=c,
                     centre_std=float(np.nanstd(allc)), centre_err=c_e, peak_nu_xavg=px, peak_nu_xavg_err=px_e,
                     peak_nu_band=pb, peak_nu_band_err=pb_e,
                     width_xavg=band_mod.profile_width(xavg.y, xavg.nu[0]),
                     width_band=band_mod.profile_width(band.y, band.nu[0]) if band is not None else math.nan,
                     drift=dr, drift_err=dr_e, diffusion=df, diffusion_err=df_e,
                     band_fraction=float(np.mean(found)) if found else math.nan, n_seeds=len(series),
                     amplitude_relaxation=rl, amplitude_relaxation_err=rl_e)


def kymograph(run: meas.Run, stride: int = 1) -> dict:
    """ν(y, t) of one seed's x-averaged windows (thinned by ``stride``) with its band centreline height y_c(t)."""
    t, y, nu = band_mod.kymograph(run.profiles.select(np.arange(0, run.profiles.n_windows, stride)))
    out = {"t": t, "y": y, "nu": nu, "seed": run.seed}
    line = _line(run)
    if line is not None:
        tt = np.asarray(line["t"], float).ravel()
        has = np.asarray(line["has_band"], float).ravel() > 0
        yc = np.where(has, np.asarray(line["mean"], float).ravel(), np.nan)
        out.update(t_line=tt[::max(1, stride)], yc=yc[::max(1, stride)])
    return out


def structure_factor_series(run: meas.Run, modes: int = 8) -> dict | None:
    """S(k_x, t) of the snapshots of a run (k = 2πm/L, m = 1..modes), to tell a standing from a transient undulation."""
    s = run.snapshots
    if s is None:
        return None
    L = s["meta"]["L"]
    rows = [band_mod.structure_factor(np.asarray(x), L, modes)[1] for x in s["x"]]
    k = band_mod.structure_factor(np.asarray(s["x"][0]), L, modes)[0]
    return {"t": np.asarray(s["t"], float), "k": k, "S": np.array(rows)}


def energy_balance_steady(run: meas.Run, t_from: float) -> dict:
    """The steady energy balance of one seed over t ≥ t_from with correlated errors (batch means)."""
    out = meas.energy_balance(run, t_from)
    k = run.ts["t"] > t_from
    if k.sum() > 40:
        P = steady_mod.wall_power(run.ts, run.scene)[k]
        m, e = stats.batch_means(P)
        per_length = math.pi / (2.0 * run.scene.length)
        out["wall_power_batch"], out["wall_power_batch_err"] = m * per_length, e * per_length
    return out
