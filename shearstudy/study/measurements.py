"""DEM run folders -> the paper's measured quantities, averaged over seeds with error bars.

Units: the paper's (Eqs. 19-20).  Lengths σ, time 2σ/U, velocity U/2, temperature U²/8, energy
m U²/2, stresses ρ_p U²/4 and power per unit wall length ρ_p U³/8, with ρ_p = 4m/(πσ²).

Stress from wall forces.  A run records the force F (LAMMPS units m U₀²/σ, U₀ = 1) exerted by the gas
on each wall, averaged over every step.  In 2D a stress is a force per length, F/L in units m U₀²/σ².
The paper's stress unit is ρ_p U²/4 = m U²/(π σ²), so a stress F/L in LAMMPS units is
π F/(L U²) in the paper's units.  Signs (outward normal of the gas +y at the top wall): the gas
pushes the top wall with (P_xy, P_yy) L and the bottom wall with −(P_xy, P_yy) L, so

    τ_top = π fx_top/(L U²),  τ_bot = −π fx_bot/(L U²),  p_top = π fy_top/(L U²),  p_bot = −π fy_bot/(L U²),

and τ < 0 for the top wall moving at +U/2 (the paper's τ = −0.0017).

Energy balance (docs/physics.md §4).  The walls put in P = −(fx_top v_top + fx_bot v_bot); per unit
length in ρ_pU³/8 this is 2|τ| u_w (u_w = 1, both walls).  A power P_E in (m U²/2)/(2σ/U) (the unit
of dE/dt of the ``E`` column) is π P_E/(2L) per length in ρ_pU³/8, and a power P_slab in one slab of
height h is the loss rate χ = π P_slab/(2 L h) in ρ_pU³/(8σ).

Errors.  Between seeds: the standard error of the seed means (≥ 2 seeds).  Within one run: block
averages of the time series (``N_BLOCKS`` consecutive blocks), whose scatter gives the error of
their mean.  A per-seed quantity is reported as mean ± the larger of the two estimates.

Steadiness criterion (:func:`steady_start`): after ``t_min`` (380), the late part of the run is cut
into consecutive blocks of ``block`` time units; the steady state starts at the first block whose ν and
θ profiles agree with the next block's within their error bars (reduced χ² of the difference ≤ 2 over
the slabs), and the steady profile is the average of every window from there to the end.  If no block
passes, the last two blocks are used and the result says ``steady: False``.  Only seeds that ran at least
``t_min + 2 block`` and to within one block of the longest seed enter the steady analysis (shorter, still
running seeds count for the early times only).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from shearstudy import scene as scene_mod
from shearstudy.profiles import FIELDS, Profiles
from shearstudy.stats import nansem
from shearstudy.dem.sampling import read_dissipation_profiles, read_timeseries

N_BLOCKS = 10
STEADY_CHI2 = 2.0


# -- one run -------------------------------------------------------------------------------------------
@dataclass
class Run:
    """One DEM run folder, loaded."""

    path: Path
    scene: object
    profiles: Profiles
    ts: dict
    dissipation: dict | None = None  # dissipation.csv columns
    dissipation_profiles: dict | None = None  # dissipation.npz
    snapshots: dict | None = None

    @property
    def seed(self) -> int:
        return self.scene.time.seed

    @property
    def t_end(self) -> float:
        return float(self.profiles.t_end[-1])

    @property
    def stress_unit(self) -> float:
        """Factor taking a LAMMPS wall force to a stress in ρ_pU²/4: π/(L U²)."""
        return math.pi / (self.scene.length * self.scene.walls.U ** 2)


def load_run(path) -> Run:
    """Load a run folder (profiles, time series, and the optional dissipation and snapshot files)."""
    path = Path(path)
    sc = scene_mod.load(path / "scene.toml", recorded=True)
    extra = {}
    if (path / "dissipation.csv").exists():
        extra["dissipation"] = read_timeseries(path, "dissipation.csv")
    if (path / "dissipation.npz").exists():
        extra["dissipation_profiles"] = read_dissipation_profiles(path)
    if (path / "snapshots.npz").exists():
        with np.load(path / "snapshots.npz", allow_pickle=False) as f:
            extra["snapshots"] = {k: f[k] for k in f.files if k != "meta"}
            extra["snapshots"]["meta"] = json.loads(str(f["meta"]))
    return Run(path=path, scene=sc, profiles=Profiles.load(path), ts=read_timeseries(path), **extra)


def load_runs(paths) -> list[Run]:
    """Runs of the given folders that hold profiles (unfinished ones included: they keep what they sampled)."""
    return [load_run(p) for p in paths if (Path(p) / "profiles.npz").exists() and (Path(p) / "scene.toml").exists()]


def block_mean(x, n_blocks: int = N_BLOCKS) -> tuple[float, float]:
    """Mean of a time series and its standard error from ``n_blocks`` consecutive block means."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan"), float("nan")
    nb = max(1, min(n_blocks, x.size))
    means = np.array([b.mean() for b in np.array_split(x, nb)])
    err = float(means.std(ddof=1) / math.sqrt(nb)) if nb > 1 else float("nan")
    return float(x.mean()), err


def combine(values, errors) -> tuple[float, float]:
    """Mean over seeds ± max(standard error of the seed means, combined within-run error)."""
    v = np.asarray(values, float)
    e = np.asarray(errors, float)
    ok = np.isfinite(v)
    v, e = v[ok], e[ok]
    if v.size == 0:
        return float("nan"), float("nan")
    within = float(math.sqrt(np.nansum(e ** 2)) / v.size) if np.any(np.isfinite(e)) else float("nan")
    between = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan")
    return float(v.mean()), float(np.nanmax([within, between])) if np.isfinite([within, between]).any() else float("nan")


def wall_stresses(run: Run, t_from: float) -> dict:
    """p and τ on each wall and their mean (paper units) over t ≥ ``t_from``, block-averaged."""
    ts, k = run.ts, run.ts["t"] > t_from
    c = run.stress_unit
    series = {"tau_top": c * ts["fx_top"][k], "tau_bot": -c * ts["fx_bot"][k],
              "p_top": c * ts["fy_top"][k], "p_bot": -c * ts["fy_bot"][k]}
    series["tau"] = 0.5 * (series["tau_top"] + series["tau_bot"])
    series["p"] = 0.5 * (series["p_top"] + series["p_bot"])
    # momentum balance of the gas: the net force of both walls on it, as a stress
    series["fx_net"] = c * (ts["fx_top"][k] + ts["fx_bot"][k])
    series["fy_net"] = c * (ts["fy_top"][k] + ts["fy_bot"][k])
    out = {}
    for name, x in series.items():
        out[name], out[name + "_err"] = block_mean(x)
    out["n_samples"] = int(k.sum())
    return out


def energy_balance(run: Run, t_from: float) -> dict:
    """Steady energy balance per unit wall length (ρ_pU³/8) over t ≥ ``t_from`` (docs/physics.md §4).

    ``wall_power`` = −(fx_top v_top + fx_bot v_bot) (= 2|τ|u_w); ``dEdt`` from the kinetic (+ elastic)
    energy; ``dissipation`` = wall_power − dEdt, the total loss; with a dissipation measurement,
    ``D_bulk`` (mobile pairs) and ``D_wall`` (mobile-wall pairs) are the direct losses (normal dashpot, plus
    the tangential loss ``Dt_bulk``, ``Dt_wall`` where the run measured it) and ``residual`` = wall_power −
    dEdt − D_bulk − D_wall (zero within errors when every loss is measured; in runs that measured only the
    normal dashpot, the tangential/friction loss).
    """
    s, ts = run.scene, run.ts
    U, L = s.walls.U, s.length
    k = ts["t"] > t_from
    to_E = s.time_unit / (0.5 * U * U)  # LAMMPS power -> (m U²/2)/(2σ/U)
    per_length = math.pi / (2.0 * L)  # (m U²/2)/(2σ/U) -> ρ_pU³/8 per unit length
    P = -(ts["fx_top"] * U / 2 - ts["fx_bot"] * U / 2) * to_E * per_length
    E = ts["E"].copy()
    out = {}
    dis = run.dissipation
    if dis is not None and dis["t"].size == ts["t"].size:
        E = E + dis["E_el"]
    t = ts["t"][k]
    out["wall_power"], out["wall_power_err"] = block_mean(P[k])
    out["dEdt"], out["dEdt_err"] = (v * per_length for v in _slope(t, E[k])) if t.size > 2 else (float("nan"),) * 2
    out["dissipation"] = out["wall_power"] - out["dEdt"]
    out["dissipation_err"] = float(np.hypot(out["wall_power_err"], out["dEdt_err"]))
    if dis is not None:
        kd = dis["t"] > t_from
        bulk, wall = dis["D_pp"][kd], dis["D_pw"][kd]
        if "Dt_pp" in dis and np.all(np.isfinite(dis["Dt_pp"][kd])):  # the tangential loss, measured directly
            out["Dt_bulk"], out["Dt_bulk_err"] = (v * per_length for v in block_mean(dis["Dt_pp"][kd]))
            out["Dt_wall"], out["Dt_wall_err"] = (v * per_length for v in block_mean(dis["Dt_pw"][kd]))
            bulk, wall = bulk + dis["Dt_pp"][kd], wall + dis["Dt_pw"][kd]
        out["D_bulk"], out["D_bulk_err"] = (v * per_length for v in block_mean(bulk))
        out["D_wall"], out["D_wall_err"] = (v * per_length for v in block_mean(wall))
        out["residual"] = out["dissipation"] - out["D_bulk"] - out["D_wall"]
        out["residual_err"] = math.sqrt(out["wall_power_err"] ** 2 + out["D_bulk_err"] ** 2 + out["D_wall_err"] ** 2)
    return out


def _slope(t, E, n_blocks: int = 5) -> tuple[float, float]:
    """Least-squares slope dE/dt, and its error from the scatter of the slopes of ``n_blocks`` blocks."""
    slope = float(np.polyfit(t, E, 1)[0])
    parts = [np.polyfit(a, b, 1)[0] for a, b in zip(np.array_split(t, n_blocks), np.array_split(E, n_blocks))
             if a.size > 2]
    err = float(np.std(parts, ddof=1) / np.sqrt(len(parts))) if len(parts) > 1 else float("nan")
    return slope, err


def contact_stats(run: Run, t_from: float) -> dict:
    """Fraction of disks in contact and fraction of those in multibody contact (≥ 2 partners), t ≥ t_from.

    The multibody fraction is the aggregate Σ(multibody)/Σ(in contact) over the samples.
    """
    ts, k = run.ts, run.ts["t"] > t_from
    cf = ts["contact_frac"][k]
    mb = ts["multibody_frac"][k] * cf
    out = {}
    out["contact_frac"], out["contact_frac_err"] = block_mean(cf)
    m, me = block_mean(mb)
    c = out["contact_frac"]
    out["multibody_frac"] = m / c if c > 0 else float("nan")
    out["multibody_frac_err"] = me / c if c > 0 else float("nan")
    return out


def dissipation_profile(run: Run, t_from: float) -> dict | None:
    """The measured bulk loss rate χ(y) (ρ_pU³/(8σ)) averaged over windows ending after ``t_from``."""
    d = run.dissipation_profiles
    if d is None:
        return None
    k = d["t_start"] >= t_from - 1e-9
    if not k.any():
        return None
    h = np.diff(d["y_edges"])
    c = math.pi / (2.0 * run.scene.length * h)
    D = d["D"][k]
    err = D.std(axis=0, ddof=1) / math.sqrt(D.shape[0]) if D.shape[0] > 1 else np.full(D.shape[1], np.nan)
    return {"y": 0.5 * (d["y_edges"][1:] + d["y_edges"][:-1]), "chi": c * D.mean(axis=0), "chi_err": c * err}


# -- profiles: windows, ensembles, steadiness -------------------------------------------------------------
def average_windows(prof: Profiles, keep) -> dict:
    """Average of the windows ``keep``: ν plain, u_x, u_y, θ weighted by ν (per-particle averages)."""
    nu = prof.nu[keep]
    w = np.where(np.isfinite(nu), nu, 0.0)
    out = {"nu": np.nanmean(nu, axis=0)}
    for name in ("ux", "uy", "theta"):
        v = getattr(prof, name)[keep]
        ok = np.isfinite(v) & (w > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[name] = np.where(ok, v, 0.0).__mul__(w).sum(axis=0) / np.where(ok, w, 0.0).sum(axis=0)
    return out


def _block_profiles(prof: Profiles, keep, n_blocks: int) -> dict:
    """Average of the windows ``keep`` and the standard error from ``n_blocks`` blocks of them."""
    idx = np.flatnonzero(keep)
    mean = average_windows(prof, idx)
    nb = min(n_blocks, idx.size)
    errs = {}
    if nb >= 2:
        parts = [average_windows(prof, b) for b in np.array_split(idx, nb)]
        for k in FIELDS:
            errs[k] = nansem([p[k] for p in parts])  # over the blocks in which the slab holds disks
    else:
        errs = {k: np.asarray(getattr(prof, k + "_err")[idx[0]]) for k in FIELDS}
    return {"mean": mean, "err": errs}


def _inside(p: Profiles, t0: float, t1: float) -> np.ndarray:
    """Mask of the profile windows lying wholly inside [t0, t1] (to 1e-9 of a time unit)."""
    return (p.t_start >= t0 - 1e-9) & (p.t_end <= t1 + 1e-9)


def _overlapping(p: Profiles, t0: float, t1: float) -> np.ndarray:
    """Mask of the profile windows that overlap (t0, t1) by more than 1e-9 of a time unit."""
    return (p.t_end > t0 + 1e-9) & (p.t_start < t1 - 1e-9)


def ensemble(runs: list[Run], t0: float, t1: float, n_blocks: int = 5, label: str = "") -> Profiles:
    """Seed-averaged profiles over the windows inside [t0, t1] of every run, as a one-window Profiles.

    Error: the standard error of the seed means when ≥ 2 seeds cover the interval, else the
    block error within the one run.  ``meta`` names the seeds and the interval.
    """
    per, spans = [], []
    for r in runs:
        p = r.profiles
        keep = _inside(p, t0, t1)
        if keep.any():
            per.append((r, _block_profiles(p, keep, n_blocks)))
            spans.append((float(p.t_start[keep].min()), float(p.t_end[keep].max())))
    if not per:
        raise ValueError(f"no run has a profile window inside t = [{t0}, {t1}]")
    out, err = {}, {}
    for k in FIELDS:
        a = np.array([b["mean"][k] for _, b in per])
        out[k] = np.nanmean(a, axis=0)
        if len(per) >= 2:
            err[k] = np.nanstd(a, axis=0, ddof=1) / math.sqrt(len(per))
        else:
            err[k] = per[0][1]["err"][k]
    ref = per[0][0].profiles
    meta = {"source": "dem-ensemble", "label": label, "seeds": [r.seed for r, _ in per], "n_seeds": len(per),
            "t0": t0 if math.isfinite(t0) else None, "t1": t1 if math.isfinite(t1) else None, "scene": per[0][0].scene.name, "nubar": per[0][0].scene.box.nubar,
            "tangential": per[0][0].scene.contact.tangential, "error": "seed-to-seed" if len(per) >= 2 else "blocks"}
    # the window the average really covers (t0, t1 may be ±inf: every seed's own window)
    lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
    return Profiles(y_edges=ref.y_edges, t_start=[lo], t_end=[hi], meta=meta,
                    **out, **{k + "_err": err[k] for k in FIELDS})


def _trim(run: Run, t_from: float, t_end: float) -> Run:
    """The run with only the profile windows inside [t_from, t_end]."""
    p = run.profiles
    return replace(run, profiles=p.select(_inside(p, t_from, t_end)))


def steady_ensemble(runs: list[Run], steady, n_blocks: int = 5) -> Profiles:
    """x-averaged profiles, every seed over its own steady window (``steady``: a
    :class:`shearstudy.study.steadystate.CaseSteady`), then over seeds."""
    windows = {s.seed: (s.t_from, s.t_end) for s in steady.seeds}
    trimmed = [_trim(r, *windows[r.seed]) for r in runs]
    prof = ensemble(trimmed, -math.inf, math.inf, n_blocks=n_blocks, label="steady")
    prof.meta.update(frame="x-averaged", windows={str(k): list(v) for k, v in windows.items()},
                     t_steady_seeds=steady.t_steady_seeds)
    return prof


def snapshot_profiles(runs: list[Run], t: float, width: float) -> Profiles:
    """Ensemble profiles at time ``t``: the windows in [t − width/2, t + width/2] of every run.

    A run whose profile windows are longer than ``width`` (the ``-fast`` presets average 10 time units)
    has no window inside that interval; it then contributes the windows that overlap it, so the profile
    at t = 20 of 10-unit windows is the average over [10, 30].  The profile's own t_start/t_end say which
    interval it covers.
    """
    t0, t1 = t - width / 2, t + width / 2
    if not any(_inside(r.profiles, t0, t1).any() for r in runs):
        over = [(r.profiles, _overlapping(r.profiles, t0, t1)) for r in runs]
        over = [(p, m) for p, m in over if m.any()]
        if not over:
            raise ValueError(f"no run has a profile window at t = {t:g}")
        t0 = min(float(p.t_start[m].min()) for p, m in over)
        t1 = max(float(p.t_end[m].max()) for p, m in over)
    return ensemble(runs, t0, t1, label=f"t = {t:g}")


def _chi2(a: Profiles, b: Profiles, names=("nu", "theta")) -> float:
    """Reduced χ² of the difference of two one-window profiles over the slabs with finite errors."""
    tot, n = 0.0, 0
    for k in names:
        d = getattr(a, k)[0] - getattr(b, k)[0]
        s2 = getattr(a, k + "_err")[0] ** 2 + getattr(b, k + "_err")[0] ** 2
        ok = np.isfinite(d) & np.isfinite(s2) & (s2 > 0)
        tot += float(np.sum(d[ok] ** 2 / s2[ok]))
        n += int(ok.sum())
    return tot / max(n, 1)


def steady_start(runs: list[Run], t_min: float = 380.0, block: float = 100.0) -> dict:
    """Where the steady state starts (criterion in the module docstring), with the χ² of every comparison."""
    t_end = min(r.t_end for r in runs)
    if t_end < t_min + block:
        t_min = max(0.0, t_end - 2 * block)  # too short to start at t_min: test the last two blocks
    edges = np.arange(t_min, t_end + 1e-9, block)
    checks = []
    for a, b in zip(edges[:-2], edges[1:-1]):
        chi = _chi2(ensemble(runs, a, b), ensemble(runs, b, b + block))
        checks.append({"t0": float(a), "t1": float(b), "t2": float(b + block), "chi2": chi})
        if chi <= STEADY_CHI2:
            return {"steady": True, "t_steady": float(a), "t_end": float(t_end), "checks": checks,
                    "criterion": f"successive {block:g}-blocks after t = {t_min:g}: reduced chi2 of nu, theta <= {STEADY_CHI2}"}
    # not met: the last two blocks stand in for the steady state (flagged "steady": False everywhere)
    return {"steady": False, "t_steady": float(max(t_min, t_end - 2 * block)), "t_end": float(t_end),
            "checks": checks, "criterion": f"successive {block:g}-blocks after t = {t_min:g}: reduced chi2 of nu, theta <= {STEADY_CHI2}"}


# -- Bagnold (Sec. VI) --------------------------------------------------------------------------------------
def bagnold(prof: Profiles, tau: float, bulk: float | None = None, smooth: int = 5) -> dict:
    """Local shear rate γ̇ = du_x/dy against the uniform stress τ (Sec. VI).

    γ̇ is the central difference of u_x after a running mean over ``smooth`` slabs (the slab noise
    of u_x would otherwise dominate the derivative).  Bagnold's scaling τ ∝ γ̇² with a uniform τ
    requires a uniform γ̇; locally (τ = −(η/2)θ^½γ̇) it means θ ∝ γ̇².  Returns γ̇(y), B(y) = |τ|/γ̇²
    (constant under Bagnold), θ/γ̇², and the spread max/min of B over the slabs with |y| ≤ ``bulk``
    (default: all but 5σ next to each wall), also as the 90th/10th percentile ratio ``B_spread_90_10``.
    """
    y, ux, th = prof.y, prof.ux[0], prof.theta[0]
    if smooth > 1:
        ux = np.convolve(np.nan_to_num(ux), np.ones(smooth) / smooth, mode="same")
    gdot = np.gradient(ux, y)
    half = 0.5 * (prof.y_edges[-1] - prof.y_edges[0])
    bulk = half - 5.0 if bulk is None else bulk
    with np.errstate(divide="ignore", invalid="ignore"):
        B = abs(tau) / gdot ** 2
        T = th / gdot ** 2
    ok = (np.abs(y) <= bulk) & np.isfinite(B) & (np.abs(gdot) > 0)
    spread = float(np.nanmax(B[ok]) / np.nanmin(B[ok])) if ok.sum() > 1 else float("nan")
    spread_T = float(np.nanmax(T[ok]) / np.nanmin(T[ok])) if ok.sum() > 1 else float("nan")
    gd = np.abs(gdot[ok])
    q = np.percentile(B[ok], [10, 90]) if ok.sum() > 1 else [np.nan, np.nan]
    return {"y": y, "gdot": gdot, "B": B, "theta_over_gdot2": T, "B_spread": spread, "theta_spread": spread_T,
            "B_spread_90_10": float(q[1] / q[0]),
            "gdot_range": (float(gd.min()), float(gd.max())) if gd.size else (float("nan"), float("nan")),
            "bulk": float(bulk)}


# -- per-case summary ------------------------------------------------------------------------------------
@dataclass
class Case:
    """Everything the study measures for one case (rotational or not) from its seeds."""

    name: str
    runs: list
    steady: dict = field(default_factory=dict)
    profiles: dict = field(default_factory=dict)  # label -> Profiles (one window)
    numbers: dict = field(default_factory=dict)


def seed_numbers(runs: list[Run], fn, t_from) -> dict:
    """Apply a per-run measurement (dict of x and x_err) to every seed and combine (:func:`combine`).

    ``t_from`` is one time for all seeds or a dict seed -> the start of that seed's steady window.  A
    quantity only some seeds measure (e.g. the direct dissipation, switched on for later seeds) is combined
    over the seeds that have it; ``n_<key>`` says how many."""
    start = t_from if isinstance(t_from, dict) else {r.seed: t_from for r in runs}
    per = [fn(r, start[r.seed]) for r in runs]
    keys = list(dict.fromkeys(k for p in per for k in p if not k.endswith("_err") and isinstance(p[k], float)))
    out = {}
    nan = float("nan")
    for k in keys:
        out[k], out[k + "_err"] = combine([p.get(k, nan) for p in per], [p.get(k + "_err", nan) for p in per])
        if any(k not in p for p in per):
            out["n_" + k] = sum(1 for p in per if k in p)
    out["per_seed"] = [{k: p.get(k, nan) for k in keys} for p in per]
    return out


def analyse_case(name: str, runs: list[Run], times=(20.0, 60.0, 380.0), width: float = 8.0,
                 t_min: float = 380.0, block: float = 100.0, steady=None) -> Case:
    """Profiles at ``times`` (windows within ±width/2) and steady; stresses, balance, contacts from t_steady.

    ``steady`` (a :class:`shearstudy.study.steadystate.CaseSteady`): every seed's own steady window, judged by
    the physics (energy balance, order parameters, profiles); without it, the older profile-χ² criterion of
    :func:`steady_start` over ``t_min`` and ``block``.
    """
    case = Case(name=name, runs=runs)
    for t in times:
        case.profiles[f"t={t:g}"] = snapshot_profiles(runs, t, width)
    if steady is not None:
        starts = {s.seed: s.t_from for s in steady.seeds}
        case.steady = {"steady": not steady.not_steady, **steady.as_dict()}
        case.profiles["steady"] = steady_ensemble(runs, steady)
        long = runs
        t_s = starts
        case.numbers["t_steady"] = steady.t_steady
    else:
        # the steady state from the seeds that ran long enough to test it (unfinished seeds still count above)
        longest = max(r.t_end for r in runs)
        need = max(t_min + 2 * block, longest - block) - 1e-9  # within one block of the longest run
        long = [r for r in runs if r.t_end >= need] or [max(runs, key=lambda r: r.t_end)]
        case.steady = steady_start(long, t_min, block)
        t_s = case.steady["t_steady"]
        case.profiles["steady"] = ensemble(long, t_s, case.steady["t_end"], label="steady")
        case.numbers["t_steady"] = t_s
    case.numbers["stress"] = seed_numbers(long, wall_stresses, t_s)
    case.numbers["energy"] = seed_numbers(long, energy_balance, t_s)
    case.numbers["contacts"] = seed_numbers(long, contact_stats, t_s)
    case.numbers["n_seeds"] = len(long)
    case.numbers["steady_seeds"] = [r.seed for r in long]
    return case
