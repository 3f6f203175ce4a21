"""``run_study(out, quick)``: DEM ensembles -> measurements -> theory and hydro comparisons -> cached results.

The study folder ``out`` receives (all small; no dumps, no restart files), and this is what the repository
commits of a study:

* ``results.json``: every number (per case: stresses, energy balance, contacts, the steady state and its
  criterion per seed, the band in its own frame, fits, agreement measures, balance tests of the paper's
  stresses, Bagnold spreads; the U sweep; provenance; timings per stage);
* ``table.md``: the results table beside the paper's numbers;
* ``profiles/*.npz``: DEM ensemble profiles (``<case>-t=20.npz`` …, ``<case>-steady.npz`` x-averaged and
  ``<case>-steady-band.npz`` in the band frame), steady theory (``<case>-theory-<kind>.npz``, and
  ``-band`` against the band frame), hydrodynamics (``<case>-hydro-<model>.npz``), U sweep;
* ``series/<case>.npz``: E(t) and the band centreline height of every seed (thinned); ``series/<case>-kymograph.npz``;
  ``snapshots/<case>.npz``; ``dissipation/<case>.npz``;
* ``calibration.json``: the measured contact-law constants the study used (``shearstudy/data``);
* ``figures/*.png``: every figure (:mod:`.figures`).

DEM runs of the two cases go to ``runs`` (default ``out/runs``), one folder per case and seed; finished runs
are reused, interrupted ones resumed.  In the full study every run stops once its steady state (judged by its
energy balance, order parameters and profiles, :mod:`shearstudy.dem.steadiness`) has lasted the averaging
time.  A finished run that predates a measurement the local tests need (the stress in the band's frame) is
continued from its final checkpoint as a measurement branch (``<run>-branch``, :func:`measurement_branch`)
rather than run again.  The DEM runs share a pool sized to the usable cores, and a case is analysed as soon as its runs are
done, while the other case's still run.  ``dem`` says what is run: "all", "usweep" (only the U sweep: analyse
an ensemble someone else is producing) or "none".
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np


from shearstudy import calibration, paper, scene as scene_mod
from shearstudy.runfolder import RunFolder
from shearstudy.errors import RunInterrupted, ShearstudyError
from shearstudy.profiles import Profiles
from shearstudy.dem import native
from shearstudy.dem.run import branch_run, resume_run, run_scene
from shearstudy.study import agreement, compare, measurements as dem
from shearstudy.theory import kinetic
from shearstudy.theory.closure_names import friction_params

#: the two cases of the paper and their shipped scenes (``shearstudy/data``)
CASE_SCENES = {"rotational": "paper-rotational", "nonrotational": "paper-nonrotational"}


def cooling_ratio(case: str, cal: calibration.Calibration | None = None) -> float:
    """Measured homogeneous cooling over Eq. (23) for a case (μ = 0 without rotation), from the calibration."""
    cal = cal or calibration.load()
    mu = 0.0 if case == "nonrotational" else paper.CONTACT["mu"]
    return cal.cooling_ratio(mu).value


@dataclass
class Config:
    """What the study runs; :func:`config` gives the full and the quick one."""

    quick: bool
    scenes: dict  # case -> shipped scene name
    overrides: dict  # dotted keys applied to both cases
    seeds: tuple
    times: tuple  # profile times (Figs. 4-7)
    width: float  # window around each time (2σ/U)
    t_min: float  # (the older profile criterion) steady state sought after this
    block: float  # steadiness blocks (2σ/U)
    u_values: tuple  # U sweep
    u_overrides: dict
    u_window: tuple  # dimensionless interval compared across U
    jobs: int = 2
    hydro_h: float = 0.5  # the hydro model's default mesh (hydro.solve.Settings.h)
    agreement: bool = True  # the closure × wall-law agreement table (study.agreement)
    agreement_h: float = 1.0  # its hydro mesh (σ)
    extra: dict = field(default_factory=dict)
    case_seeds: dict = field(default_factory=dict)  # case -> seeds, where a case differs from ``seeds``
    case_overrides: dict = field(default_factory=dict)  # case -> dotted keys on top of ``overrides``
    warm: str = "none"  # how the seeds start (shearstudy.states.WARM_STARTS)

    def seeds_of(self, case: str) -> tuple:
        return tuple(self.case_seeds.get(case, self.seeds))

    def overrides_of(self, case: str, seed: int | None = None) -> dict:
        """The dotted scene values of ``case``'s runs; with ``seed`` also that seed's own start (``warm``)."""
        from shearstudy.states import study_state

        start = {"initial.state": study_state(case, seed)} if self.warm == "states" and seed is not None else {}
        return {**self.overrides, **self.case_overrides.get(case, {}), **start}


#: the ``--preset fast`` study: steady averaging per case (2σ/U), split over this many seeds per case
FAST_AVERAGE = 2000.0
FAST_SEEDS = {"rotational": 1, "nonrotational": 2}
#: seeds per case of the ``--preset fast --warm states`` study: a warm seed pays no transient, so the same
#: FAST_AVERAGE is spread over this many seeds, each from its own shipped configuration.  One seed samples one
#: phase of the band's slow breathing: the 1 + 2 design's dense-core ratios lay beyond two errors of the
#: full-precision study's in 15 of 64 groups, this design's in 3 where chance gives 2.9 (analysis/benchmarks/
#: full/study/verdicts-fast12-vs-full.md, verdicts.md)
FAST_SEEDS_WARM = 4
#: steady averaging per seed of an ensemble of four or more seeds (``--seeds``), 2σ/U
ENSEMBLE_AVERAGE = 1000.0
#: seeds per case of the ``--preset full`` study (the full-precision design: the paper's δt, the literal study's
#: four seeds per case, each averaging ENSEMBLE_AVERAGE after its own onset)
FULL_SEEDS = 4

#: sampling interval of the full study in time (2σ/U): every 500 steps of the paper's δt (the profile error of
#: every 500 steps equals that of every 100, analysis/benchmarks/full/dem/bench.md)
#: 2σ/U between samples in the literal study and the -full presets (analysis/benchmarks/make_presets.py): with
#: the losses summed inside LAMMPS (measure.compiled) sampling every 0.4 instead of 0.2 adds at most 0.10 of a
#: 10-unit window's own spread to any profile or local field and shifts no average
#: (analysis/benchmarks/full/dem/sample_cadence_<case>.md)
SAMPLE_TIME = 0.4
#: the -fast presets' sampling (2σ/U between samples) and the collisional sums' cadence as a fraction of a contact
#: duration t_c, the contacts' losses keeping the default half contact: on a steady N = 5000 rotational branch,
#: sampling every 2 instead of 0.4 and summing the stress every 0.8 t_c instead of 0.5 adds at most 0.42 of a
#: 10-unit window's own spread to any profile or local field (the band frame's ν in the band; a window's error
#: grows by 8.4 %, by 1.8 % in the median field), nothing to the losses, and shifts no average by more than 0.34
#: of its error, while the worker's Python side runs a fifth as often and the sums inside LAMMPS half as often
#: (analysis/benchmarks/full/dem/sample_cadence_<case>.md, worker_overhead.md); the -full presets keep
#: SAMPLE_TIME and the default cadences (analysis/benchmarks/make_presets.py writes both)
FAST_SAMPLE_TIME = 2.0
FAST_STRESS_CONTACTS = 0.8


def _sampling(scene_name: str) -> int:
    return max(1, round(SAMPLE_TIME / scene_mod.shipped(scene_name).time.dt))


def config(quick: bool, preset: str = "", seeds: int | None = None, warm: str = "none") -> Config:
    """The study's plan.  ``preset``: "" for the paper's literal scenes, or a shipped preset suffix: "fast"
    (``paper-rotational-fast``: the time step chosen by analysis/benchmarks/timestep_steady.py) or "full" (the
    paper's δt, :data:`FULL_SEEDS` seeds per case).  Both stop at the steady state by the settled rule.
    ``seeds``: with a preset, run that many seeds of every case, each averaging ``time.average`` = 1000 after
    its own onset (the paper-ensemble design), instead of the preset's design (:data:`FAST_SEEDS`, :data:`FULL_SEEDS`).
    ``warm``: with a preset, "states" starts seed k of every case from the shipped steady configuration
    :func:`shearstudy.states.study_state` names (fresh velocity fluctuations, no transient); "none" cold."""
    from shearstudy.states import SHIPPED_STATES, WARM_STARTS, study_state
    from shearstudy.checks import integer
    from shearstudy.dem.engine import usable_cores
    from shearstudy.dem.sweep import MAX_POINTS

    if seeds is not None:  # each seed is a run folder of every case: the sweep's bound on one command's runs
        seeds = integer(seeds, "--seeds", 1, MAX_POINTS)
    if warm not in WARM_STARTS:
        raise ShearstudyError(f"--warm {warm!r}: must be one of {', '.join(WARM_STARTS)}")
    if warm != "none" and not preset:
        raise ShearstudyError(f"--warm {warm}: applies to a --preset study (the literal study reproduces the paper's "
                              "cold start)")
    scenes = {case: f"{name}-{preset}" if preset else name for case, name in CASE_SCENES.items()}
    for name in scenes.values():
        if name not in scene_mod.SHIPPED:
            raise ShearstudyError(f"--preset {preset!r}: no shipped scene {name!r} (shipped: {', '.join(scene_mod.SHIPPED)})")
    jobs = usable_cores()
    # the stress sums compiled where the plugin builds (the same numbers, faster: shearstudy.dem.native)
    compiled = native.unavailable() is None
    if quick:
        small = {"particles.n": 300, "box.height": 30.0, "time.t_end": 30.0, "measure.window": 2.0,
                 "measure.sample_every": 50, "time.checkpoint": 10.0, "measure.snapshots": "1, 5, 10, 30",
                 "measure.dissipation": True, "measure.stress": True, "measure.band": True,
                 "time.stop": "steady", "time.average": 10.0, "time.steady_block": 4.0,
                 "measure.compiled": compiled}
        return Config(quick=True, scenes=scenes, overrides=small, seeds=(1, 2), times=(5.0, 10.0, 15.0), width=4.0,
                      t_min=15.0, block=4.0, u_values=(0.5, 1.0, 2.0),
                      u_overrides={k: v for k, v in small.items() if not k.startswith(("time.stop", "time.average",
                                   "time.steady_block", "measure.stress", "measure.band", "measure.compiled"))}
                      | {"time.t_end": 10.0, "measure.snapshots": "", "measure.dissipation": False},
                      u_window=(4.0, 10.0), hydro_h=2.0, jobs=jobs, agreement_h=2.0)
    u_sweep = dict(u_values=(0.5, 1.0, 2.0), u_window=(52.0, 100.0),
                   u_overrides={"particles.n": 500, "box.height": 40.0, "time.t_end": 100.0, "time.checkpoint": 20.0,
                                "measure.window": 4.0})
    if preset:
        # a preset scene is the whole recipe (δt, sampling, measurements, stop at the steady state); the fast
        # study spends its averaging where it is cheapest: FAST_AVERAGE time units of steady state per case, from
        # cold starts in one long seed of the slower case and in two seeds of the faster one, from warm ones in
        # FAST_SEEDS_WARM seeds of each (README, "Presets"); the full study and --seeds N are ensembles of equal
        # seeds averaging ENSEMBLE_AVERAGE each
        ensemble = seeds is not None or preset == "full"
        n = {case: seeds or (FULL_SEEDS if preset == "full" else FAST_SEEDS_WARM if warm == "states"
                             else FAST_SEEDS[case]) for case in scenes}
        seeds = {case: tuple(range(1, n[case] + 1)) for case in scenes}
        # --seeds N: every seed averages ENSEMBLE_AVERAGE after its own onset, as documented (FAST_AVERAGE/N would
        # not be a whole number of windows for N = 3)
        # the study also measures the collisional stress by its second route (stress_methods), which costs
        # nothing measurable beside the presets' own measurements (same steps, pair lists LAMMPS keeps anyway)
        over = {case: {"time.average": ENSEMBLE_AVERAGE if ensemble else FAST_AVERAGE / n[case],
                       "measure.stress_pairs": True, "measure.compiled": compiled} for case in scenes}
        # (its 4-unit windows sample at SAMPLE_TIME: the -fast presets' sparser interval leaves them too few samples)
        u_sweep["u_overrides"] |= {"time.stop": "end", "measure.snapshots": "", "measure.stress": False,
                                   "measure.dissipation": False, "measure.band": False,
                                   "measure.sample_every": _sampling(scenes["rotational"])}
        if warm == "states":
            missing = [study_state(case, k) for case in scenes for k in seeds[case]
                       if study_state(case, k) not in SHIPPED_STATES]
            if missing:
                advice = ("fewer --seeds, or cold (--warm none)" if SHIPPED_STATES else
                          "cold (--warm none): this package ships no steady configuration yet")
                raise ShearstudyError(f"--warm states: no shipped steady configuration {', '.join(missing)} (shipped: "
                                      f"{', '.join(SHIPPED_STATES) or 'none'}); run {advice}")
        return Config(quick=False, scenes=scenes, overrides={}, seeds=(1,), times=(20.0, 60.0, 380.0), width=8.0,
                      t_min=380.0, block=100.0, jobs=jobs, case_seeds=seeds, case_overrides=over, warm=warm,
                      **u_sweep)
    snaps = (20.0, 60.0, 380.0, 1000.0)  # plus the frame at which the steady state is found and the last one
    full = {"time.t_end": 8000.0, "time.stop": "steady", "time.average": 1000.0, "time.steady_block": 100.0,
            "time.checkpoint": 100.0, "measure.window": 10.0,
            "measure.snapshots": ", ".join(f"{t:g}" for t in snaps),
            "measure.dissipation": True, "measure.stress": True, "measure.band": True, "measure.stress_pairs": True,
            "measure.compiled": compiled}
    sampling = {case: {"measure.sample_every": _sampling(name)} for case, name in scenes.items()}
    return Config(quick=False, scenes=scenes, overrides=full, seeds=(1, 2, 3, 4), times=(20.0, 60.0, 380.0), width=8.0,
                  t_min=380.0, block=100.0, jobs=jobs, case_overrides=sampling, **u_sweep)


def theory_e(runs: list) -> float:
    """The theory's e for a case: what its runs record (closed-form ē, Eq. (12) with friction), to three
    digits, the precision to which the measured ē confirms the closed form (``shearstudy/data/calibration.json``)."""
    values = {round(RunFolder(r.path).theory()["e"], 3) for r in runs}
    if len(values) != 1:
        raise ShearstudyError(f"the runs of one case have different theory restitutions: {sorted(values)}")
    return values.pop()


# -- DEM ----------------------------------------------------------------------------------------------------
def _scene_differences(planned, folder: Path) -> list[str]:
    """``section.key: planned vs recorded`` for every value in which a run folder's scene differs from the plan."""
    rec = scene_mod.load(folder / "scene.toml", recorded=True).to_dict()
    plan = planned.to_dict()
    return [f"{sec}.{k}: planned {v!r}, ran {rec.get(sec, {}).get(k)!r}" for sec, d in plan.items()
            if isinstance(d, dict) for k, v in d.items() if rec.get(sec, {}).get(k) != v]


def _needs_more(folder: Path) -> str | None:
    """Why a finished run that stopped at its steady state needs more averaging by today's criterion, or None."""
    from shearstudy.dem import steadiness

    rf = RunFolder(folder)
    s, summ = rf.scene(), rf.summary() or {}
    t_end = float(summ.get("t_end", s.time.t_end))
    if s.time.stop != "steady" or t_end >= s.time.t_end - 1e-9:
        return None
    v = steadiness.of_run(rf, s)
    t_end = max(t_end, v.t_end)  # a reopened run killed outright has sampled past its summary's t_end
    if v.t_steady is None:
        return f"not steady by t = {t_end:g} by the present criterion"
    if v.t_steady + s.time.average > t_end + 1e-9:
        return (f"steady from t = {v.t_steady:g} by the present criterion, sampled to t = {t_end:g}, "
                f"averaged only {max(t_end - v.t_steady, 0.0):g} of {s.time.average:g}")
    return None


#: a run folder's measurement branch sits beside it, named ``<run>`` + this (``case_folders`` never takes it
#: for a seed of its own)
BRANCH_SUFFIX = "-branch"


def branch_folder(folder: Path) -> Path:
    """Where the measurement branch of the run in ``folder`` lives (:func:`measurement_branch`)."""
    return folder.parent / f"{folder.name}{BRANCH_SUFFIX}"


def lacks_band_stress(folder: Path) -> bool:
    """Whether a finished run with the stress and band measurements on predates the band-frame stress: its deck
    did not measure it and no resumption added it (``stress-band.npz`` absent).  A run whose deck measured it
    but never found a band has nothing to add and is not branched."""
    from shearstudy.dem.deck import measures_band_stress
    from shearstudy.runfolder import DECK, STRESS_BAND_PROFILES

    rf = RunFolder(folder)
    s = rf.scene()
    if not (s.measure.stress and s.measure.band and rf.finished) or rf.has(STRESS_BAND_PROFILES):
        return False
    return not (rf.has(DECK) and measures_band_stress(rf.file(DECK).read_text()))


def measurement_branch(folder: Path, log=print) -> Path:
    """Continue a finished steady run from its newest checkpoint, as a branch with every measurement of today's
    code on, for the band-frame local tests the run predates; return the branch folder.

    The branch keeps the run's scene (its physics and seed) and starts its own clock at 0 from the run's final
    state, which its own steadiness criterion judged steady; it stops once it has been steady (by the same
    criterion, :mod:`shearstudy.dem.steadiness`) for ``time.average``, with ``2 · time.average`` as its cap.
    The state is continued, not refreshed, so the branch is the same trajectory an unbroken run would have
    had; its samples are new.  A finished branch is reused, an interrupted one resumed.
    """
    bdir = branch_folder(folder)
    rf, bf = RunFolder(folder), RunFolder(bdir)
    if bf.finished:
        return bdir
    if bf.is_run and bf.restarts():
        resume_run(bdir, progress=False)
        return bdir
    restarts = rf.restarts()
    if not restarts:
        raise ShearstudyError(f"{folder} keeps no checkpoint to branch from: run it afresh for the band-frame "
                              "stress, or analyse it without")
    s = rf.scene()
    scene = s.with_values({"time.t_end": 2.0 * s.time.average})
    log(f"  {folder.name}: no band-frame stress (run before it was measured): branching from its newest "
        f"checkpoint into {bdir.name}")
    branch_run(scene, restarts[max(restarts)], bdir, force=True, progress=False,
               command=[sys.executable, "-m", "shearstudy", "study", f"(branch of {folder.name})"])
    return bdir


def _same_start(scene, folder: Path) -> None:
    """Refuse a run folder that started otherwise than the plan (cold, or from another profile or configuration):
    reusing or resuming it would pass another experiment off as this one."""
    if not (folder / "scene.toml").exists():
        return
    starts = [d for d in _scene_differences(scene, folder) if d.startswith(("initial.state", "initial.profile"))]
    if starts:
        raise ShearstudyError(f"{folder} started otherwise than this study plans ({'; '.join(starts)}): give the "
                              "study another --runs folder, or remove that run")


def _run_one(scene, folder: Path, log) -> Path:
    _same_start(scene, folder)
    summary = folder / "summary.json"
    if summary.exists() and json.loads(summary.read_text()).get("status") == "finished":
        diff = _scene_differences(scene, folder)
        if diff:  # reused as it ran: say so, so that a changed plan never hides behind an old run
            log(f"  {folder.name}: reused, although its scene differs from this study's plan ({'; '.join(diff)})")
        why = _needs_more(folder)
        if why is not None:
            log(f"  {folder.name}: stopped at its steady state, but {why}: continuing from its last checkpoint")
            resume_run(folder, progress=False, reopen=True)
        if lacks_band_stress(folder):
            measurement_branch(folder, log)
        return folder
    if (folder / "scene.toml").exists() and any(folder.glob("restart.*")):
        try:
            resume_run(folder, progress=False)
        except RunInterrupted:
            raise  # interrupted while resuming: its samples stay, and the next study resumes it again
        except ShearstudyError as exc:  # never throw away what a run sampled: say so and stop
            raise ShearstudyError(f"resume of {folder} failed ({exc}); its samples are kept: resume it with "
                                  f"shearstudy run --resume {folder}, or remove the folder to run it afresh") from exc
        return folder
    run_scene(scene, folder, force=True, progress=False,
              command=[sys.executable, "-m", "shearstudy", "study", f"(run {folder.name})"])
    return folder


def dem_plan(cfg: Config, runs: Path, usweep_runs: Path, what: str = "all") -> list[tuple]:
    plan = []
    if what == "all":
        for case, path in cfg.scenes.items():
            base = scene_mod.shipped(path)
            for seed in cfg.seeds_of(case):
                plan.append((base.with_values({**cfg.overrides_of(case, seed), "time.seed": seed}),
                             runs / f"{case}-seed{seed}"))
    if what in ("all", "usweep"):
        base = scene_mod.shipped(cfg.scenes["rotational"])
        for U in cfg.u_values:
            plan.append((base.with_values({**cfg.u_overrides, "walls.U": U, "time.seed": 1}),
                         usweep_runs / f"usweep-U{U:g}"))
    return plan


def run_dem(cfg: Config, runs: Path, usweep_runs: Path, what: str = "all", log=print, on_case_done=None,
            progress: bool = True) -> dict:
    """Run the DEM plan in a pool of ``cfg.jobs`` workers, longest first; call ``on_case_done(case)`` as soon
    as every run of a case is done (so its analysis overlaps the other case's DEM).  Returns wall times (s)."""
    from concurrent.futures import as_completed

    from shearstudy.dem.run import SignalForwarding

    plan = dem_plan(cfg, runs, usweep_runs, what)
    plan.sort(key=lambda p: -p[0].n_steps * p[0].particles.n)  # biggest first
    pending = {}
    for _, folder in plan:
        case = folder.name.rsplit("-seed", 1)[0] if "-seed" in folder.name else "usweep"
        pending[case] = pending.get(case, 0) + 1
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(plan), unit="run", desc="study DEM", file=sys.stderr, dynamic_ncols=True)
    done_at = {}
    with SignalForwarding() as fwd, ThreadPoolExecutor(max_workers=cfg.jobs) as pool:
        futures = {pool.submit(_run_one, scene, folder, log): folder for scene, folder in plan}
        for fut in as_completed(futures):
            folder = futures[fut]
            fut.result()  # a run that stopped raises here: the study stops with its message
            case = folder.name.rsplit("-seed", 1)[0] if "-seed" in folder.name else "usweep"
            log(f"  DEM {folder.name}: done ({time.perf_counter() - t0:.0f} s)")
            if bar is not None:
                bar.update(1)
            pending[case] -= 1
            if pending[case] == 0:
                done_at[case] = time.perf_counter() - t0
                if on_case_done is not None and case != "usweep":
                    on_case_done(case)
            if fwd.received:
                break
    if bar is not None:
        bar.close()
    return done_at


# -- analysis -----------------------------------------------------------------------------------------------
def case_folders(runs: Path, case: str, seeds=None, log=print) -> list[Path]:
    """The finished run folders of ``case`` in ``runs`` to analyse, by seed: those of the study's ``seeds`` (its
    plan), or with None every seed folder there (``--dem none``/``usweep``: an ensemble made elsewhere).  Other
    seeds of a shared runs folder, and runs not finished (still running, interrupted, stopped), are left out and
    named in the log."""
    def seed_of(p: Path):
        tail = p.name.rsplit("seed", 1)[1]
        return int(tail) if tail.isdigit() else None

    folders = sorted((p for p in runs.glob(f"{case}-seed*") if seed_of(p) is not None), key=seed_of)
    if seeds is not None:
        folders = [p for p in folders if seed_of(p) in set(seeds)]
    unfinished = [p for p in folders if not RunFolder(p).finished]
    if unfinished:
        log(f"  {case}: left out, not finished: " + ", ".join(f"{p.name} ({RunFolder(p).status})" for p in unfinished))
    return [p for p in folders if p not in unfinished]


def _case_runs(runs: Path, case: str, seeds=None, log=print) -> list:
    return dem.load_runs(case_folders(runs, case, seeds, log))


def _save_profiles(prof: Profiles | None, path: Path) -> str | None:
    if prof is None:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    prof.save(path)
    return path.name


def _clean(obj):
    """JSON-safe: numpy scalars to floats, NaN/inf to None, arrays and non-data dropped."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items() if not isinstance(v, (np.ndarray, Profiles))
                and k != "state"}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return compare.finite(obj)
    return obj


def band_on_channel(band: Profiles | None, height: float) -> Profiles | None:
    """The band-frame profile on the theory's channel, −Δ/2 ≤ ỹ ≤ Δ/2 (the band centre at the channel centre,
    where the steady theory puts its cluster), so every steady comparison can run on it unchanged."""
    if band is None:
        return None
    keep = (band.y > -height / 2) & (band.y < height / 2)
    if keep.sum() < 4:
        return None
    edges = band.y_edges[np.concatenate([np.flatnonzero(keep), [np.flatnonzero(keep)[-1] + 1]])]
    kw = {name: getattr(band, name)[:, keep] for name in ("nu", "ux", "uy", "theta", "nu_err", "ux_err", "uy_err",
                                                          "theta_err")}
    return Profiles(y_edges=edges, t_start=band.t_start, t_end=band.t_end, meta={**band.meta, "cropped": [-height / 2,
                    height / 2]}, **kw)


def _theory_entries(comps: dict, pdir: Path, case: str, suffix: str = "") -> dict:
    out = {}
    for kind, v in comps.items():
        out[kind] = _clean({k: v.get(k) for k in ("error", "fit", "summary", "budget", "agreement", "failed")})
        out[kind]["profiles"] = _save_profiles(v.get("profiles"), pdir / f"{case}-theory-{kind}{suffix}.npz")
    return out


#: what results.json keeps of a momentum balance in either frame (the x-averaged one adds each wall's values)
BALANCE_KEYS = ("pxy_rms_over_err", "pyy_rms_over_err", "pxy_storage_rms", "pyy_storage_rms", "pxy_steady_rms_over_err",
                "pyy_steady_rms_over_err", "pxy_residual_rms", "pyy_residual_rms", "tau_wall", "tau_wall_err", "p_wall",
                "p_wall_err", "t0", "t1")


def _local_analysis(case: str, runs: list, steady, e: float, out: Path, walls: dict, log) -> dict:
    """Momentum balance, local constitutive test, wall laws and heat flux of a case's steady seeds (runs that
    measured the stresses); adds the DEM-measured wall law to ``walls``.  ``e`` the case's theory restitution
    (:func:`theory_e`).  Figures go to ``out/figures``."""
    from shearstudy.study import figures_local, local

    steady_runs = []
    for r, s in zip(runs, steady.seeds):
        if (Path(r.path) / "stress.npz").exists():
            try:
                steady_runs.append(local.steady_run(r, s.t_from, s.t_end, label=case))
            except ShearstudyError as exc:
                log(f"  {case}: seed {r.seed} has no local data ({exc})")
    if not steady_runs:
        return {"momentum_balance": None, "constitutive": None, "wall_law": None, "heat_flux": None}
    out_local = {}
    mb = local.momentum_balance(steady_runs)
    out_local["momentum_balance"] = _clean({k: getattr(mb, k) for k in BALANCE_KEYS + (
        "walls_z", "walls_steady_z", "p_walls_z", "tau_top", "tau_top_err", "tau_bot", "tau_bot_err", "p_top",
        "p_top_err", "p_bot", "p_bot_err", "seeds")})
    mu = 0.0 if case == "nonrotational" else paper.CONTACT["mu"]
    ct = local.constitutive_test(steady_runs, closures=kinetic.CLOSURES, closure_params=friction_params(mu))
    out_local["constitutive"] = _region_stats(ct, ("all", "dense", "dilute", "wall"))
    out_local["constitutive_table"] = ct.table()
    out_local["contact_henderson"] = _henderson_stats(ct)
    wl = local.wall_laws(steady_runs)
    phi, phi_e = wl.values("phi", case)
    Phi, Phi_e = wl.values("Phi", case)
    w = {"phi": _wmean(phi, phi_e), "Phi": _wmean(Phi, Phi_e),
         "constant_phi": wl.constancy.get(("phi", case)).constant if ("phi", case) in wl.constancy else None,
         "constant_Phi": wl.constancy.get(("Phi", case)).constant if ("Phi", case) in wl.constancy else None,
         "table": wl.table()}
    out_local["wall_law"] = _clean(w)
    if all(np.isfinite(w[k][0]) for k in ("phi", "Phi")):
        walls["dem"] = (w["phi"][0], w["Phi"][0])
    out_local["stress_methods"] = _stress_methods(case, runs, steady, log)
    try:
        eb = local.energy_balance_local(steady_runs)
        out_local["energy_balance_local"] = _clean({k: getattr(eb, k) for k in (
            "rms_over_err", "steady_rms_over_err", "storage_rms", "route", "seeds")})
    except ShearstudyError as exc:  # runs without the energy flux or the dissipation measurement
        log(f"  {case}: no local energy balance ({exc})")
        out_local["energy_balance_local"] = None
    hf = local.heat_flux_check(steady_runs)
    out_local["heat_flux"] = _clean({k: getattr(hf, k) for k in ("top_rms_over_err", "bot_rms_over_err",
                                                                 "balance_residual", "balance_residual_err")
                                     if hasattr(hf, k)})
    draws = {"momentum_balance": lambda: figures_local.plot_momentum_balance(mb),
             "constitutive": lambda: figures_local.plot_constitutive(ct),
             "wall_laws": lambda: figures_local.plot_wall_laws(wl),
             "heat_flux": lambda: figures_local.plot_heat_flux(hf)}
    band = _local_band(case, runs, steady, mu, log)
    out_local["band_frame"] = band["results"] if band else None
    if band:
        draws["momentum_balance_band"] = lambda: figures_local.plot_momentum_balance(band["mb"])
        draws["constitutive_band"] = lambda: figures_local.plot_constitutive(band["ct"])
    pairs = _contact_pairs(case, runs, steady, e, band["steady"] if band else None, log)
    out_local["contact_pairs"] = pairs["results"] if pairs else None
    if pairs:
        draws["contact_pairs"] = lambda: figures_local.plot_contact_pairs(pairs["cp"], pairs["e"], *pairs["g_eff"],
                                                                          label=case)
    import matplotlib.pyplot as plt

    from shearstudy.study.figures import agg_backend

    with agg_backend():
        for name, draw in draws.items():
            obj = draw()
            fig = obj if hasattr(obj, "savefig") else obj.figure
            fig.savefig(out / "figures" / f"local_{name}_{case}.png", dpi=110)
            plt.close(fig)
    return out_local


def _region_stats(ct, regions) -> dict:
    """``{closure: {element: {region: RegionStat fields}}}`` of a constitutive test, for results.json."""
    return _clean({cl: {el: {reg: vars(ct.stat(cl, el, reg)) for reg in regions} for el in ct.comparisons[cl]}
                   for cl in ct.comparisons})


def _henderson_stats(ct) -> dict:
    """``{region: RegionStat fields}``: the measured contact value over Henderson's g_c alone, for results.json."""
    from shearstudy.study import local

    return _clean({reg: vars(st) for reg, st in local.contact_against_henderson(ct).items()})


def band_stress_source(folder: Path, t0: float, t1: float) -> dict | None:
    """Where a seed's band-frame stress over a steady window comes from: ``{"folder", "t0", "t1"}``, the run
    itself over its steady window [t0, t1] when it measured it, else its finished measurement branch
    (:func:`measurement_branch`) over the branch's own steady window, with that window's ``energy_ratio`` and
    ``energy_ratio_err`` (|dE/dt| / loss); None without either.

    A branch is judged in the band's frame (``steadiness.of_run(..., frame="band")``: energy balance, the band's
    peak ν and width, band-frame profiles), which is the frame its stress is measured in: a band whose
    structure holds still while its centre drifts across the channel is steady there, though not in the
    channel (docs/physics.md §9)."""
    from shearstudy.dem import steadiness
    from shearstudy.runfolder import STRESS_BAND_PROFILES

    if RunFolder(folder).has(STRESS_BAND_PROFILES):
        return {"folder": Path(folder), "t0": t0, "t1": t1}
    bf = RunFolder(branch_folder(folder))
    if not (bf.finished and bf.has(STRESS_BAND_PROFILES)):
        return None
    try:
        v = steadiness.of_run(bf, frame="band")
    except ShearstudyError:  # the branch's band measurement misses windows: no band frame to judge it in
        return None
    if v.t_steady is None:
        return None
    return {"folder": bf.path, "t0": float(v.t_steady), "t1": float(v.t_end), "frame": "band",
            "energy_ratio": v.energy_ratio, "energy_ratio_err": v.energy_ratio_err}


def _local_band(case: str, runs: list, steady, mu: float, log) -> dict | None:
    """The momentum balance and constitutive test in the band frame, from the seeds whose runs measured the
    stresses there (``stress-band.npz``) over their steady windows, or whose measurement branches did over
    theirs (:func:`band_stress_source`); None without any."""
    from shearstudy.study import local

    band_runs, sources = [], {}
    for r, s in zip(runs, steady.seeds):
        src = band_stress_source(Path(r.path), s.t_from, s.t_end)
        if src is None:
            continue
        try:
            band_runs.append(local.steady_run(src["folder"], src["t0"], src["t1"], label=case, frame="band"))
        except ShearstudyError as exc:
            log(f"  {case}: seed {r.seed} has no band-frame local data ({exc})")
            continue
        sources[str(r.seed)] = {**src, "folder": Path(src["folder"]).name}
    if not band_runs:
        return None
    mb = local.momentum_balance(band_runs)
    ct = local.constitutive_test(band_runs, closures=kinetic.CLOSURES,
                                 closure_params=friction_params(mu))
    res = {"seeds": [s for r in band_runs for s in r.seeds], "sources": sources,
           "momentum_balance": _clean({k: getattr(mb, k) for k in BALANCE_KEYS}),
           "constitutive": _region_stats(ct, ("all", "dense", "dilute")),
           "constitutive_table": ct.table(), "contact_henderson": _henderson_stats(ct)}
    return {"results": res, "mb": mb, "ct": ct, "steady": local.combine_runs(band_runs)}


def _stress_methods(case: str, runs: list, steady, log) -> dict | None:
    """The collisional stress by its two routes (check 6 of :mod:`shearstudy.study.local`) over each seed's
    steady window, for the seeds that measured the contacts (``measure.stress_pairs``); None without any."""
    from shearstudy.runfolder import STRESS_PAIRS_PROFILES
    from shearstudy.study import local

    with_pairs = [(r, s) for r, s in zip(runs, steady.seeds) if (Path(r.path) / STRESS_PAIRS_PROFILES).exists()]
    if not with_pairs:
        return None
    sm = local.stress_methods([r.path for r, _ in with_pairs], label=case,
                              windows=[(s.t_from, s.t_end) for _, s in with_pairs])
    log(f"  {case}: stress by two routes, RMS pull {sm.rms_over_err:.2g} (same steps), "
        f"{sm.lammps_rms_over_err:.2g} (against stress.npz)")
    return _clean({k: getattr(sm, k) for k in ("rms_over_err", "lammps_rms_over_err", "same_step_max_rel",
                                                "couple_rms", "seeds", "t0", "t1")})


def _contact_pairs(case: str, runs: list, steady, e: float, band_steady, log) -> dict | None:
    """The pairs at contact in the steady snapshots of every seed (band frame), with the stress's g_eff on the
    same slabs where the seeds measured the band-frame stress; None without steady snapshots."""
    from shearstudy.study import local
    from shearstudy.study.local import pairs

    try:
        cp = local.contact_pairs(runs, [(s.t_from, s.t_end) for s in steady.seeds])
    except ShearstudyError as exc:
        log(f"  {case}: no pairs at contact ({exc})")
        return None
    g_eff, g_eff_err = pairs.stress_contact_value(cp, band_steady)
    has = np.isfinite(g_eff).any()
    regions = {"dense": local.DENSE_FACTOR * float(runs[0].scene.box.nubar), "core": kinetic.NU_0}
    summ = {name: {k: (vars(v) if isinstance(v, local.RegionStat) else v)
                   for k, v in pairs.region_summary(cp, e, nu_min, g_eff if has else None, g_eff_err).items()}
            for name, nu_min in regions.items()}
    res = {"frame": "band", "seeds": list(cp.seeds), "times": list(cp.times), "slab": cp.slab,
           "shell": pairs.SHELL, "y": cp.y.tolist(), "g_eff_seeds": list(band_steady.seeds) if band_steady else [],
           **{k: getattr(cp, k).tolist() for k in ("nu", "nu_err", "g_contact", "g_contact_err", "R2", "R2_err",
                                                   "R3", "R3_err", "n_pairs")},
           "g_eff": g_eff.tolist(), "g_eff_err": g_eff_err.tolist(), "regions": summ}
    return {"results": _clean(res), "cp": cp, "e": e, "g_eff": (g_eff if has else None, g_eff_err)}


def _wmean(v, e) -> tuple[float, float]:
    """Inverse-variance mean of values with errors (plain mean where errors are missing)."""
    v, e = np.asarray(v, float), np.asarray(e, float)
    ok = np.isfinite(v)
    if not ok.any():
        return float("nan"), float("nan")
    good = ok & np.isfinite(e) & (e > 0)
    if good.sum() == ok.sum():
        w = 1 / e[good] ** 2
        return float(np.sum(w * v[good]) / w.sum()), float(1 / np.sqrt(w.sum()))
    return float(np.mean(v[ok])), float("nan")


def analyse_case(cfg: Config, case: str, runs: list, out: Path, log=print) -> dict:
    from shearstudy.study import steadystate

    e = theory_e(runs)
    cool = cooling_ratio(case)
    steady = steadystate.case_steadiness(runs)
    if steady.not_steady:
        log(f"  {case}: seeds {steady.not_steady} did not meet the steadiness criterion before their end "
            "(their last two blocks stand in)")
    c = dem.analyse_case(case, runs, cfg.times, cfg.width, steady=steady)
    starts = {s.seed: s.t_from for s in steady.seeds}
    res = {"e_theory": e, "e_paper": paper.CASES[case]["e"], "seeds": [r.seed for r in runs],
           "t_end": [r.t_end for r in runs], **c.numbers,
           "steady": _clean({"steady": not steady.not_steady, **steady.as_dict()})}
    res["stop_reasons"] = {str(s.seed): s.stop_reason for s in steady.seeds}
    pdir = out / "profiles"
    res["profiles"] = {label: _save_profiles(p, pdir / f"{case}-{label}.npz") for label, p in c.profiles.items()}
    steady_prof = c.profiles["steady"]
    band = steadystate.steady_band_ensemble(runs, steady)
    res["profiles"]["steady-band"] = _save_profiles(band, pdir / f"{case}-steady-band.npz")
    res["band"] = _clean(steadystate.band_statistics(runs, steady, steady_prof, band).as_dict())
    st = c.numbers["stress"]
    t0 = time.perf_counter()
    comps = compare.steady_comparisons(steady_prof, e, {"tau": st["tau"], "p": st["p"]}, paper.CASES[case],
                                       paper.PHI, paper.PHI_HARD, measured_cooling=cool)
    res["theory"] = _theory_entries(comps, pdir, case)
    band_ch = band_on_channel(band, steady_prof.y_edges[-1] - steady_prof.y_edges[0])
    res["theory_band"] = {}
    if band_ch is not None:
        comps_band = compare.steady_comparisons(band_ch, e, {"tau": st["tau"], "p": st["p"]}, paper.CASES[case],
                                                paper.PHI, paper.PHI_HARD, measured_cooling=cool)
        res["theory_band"] = _theory_entries(comps_band, pdir, case, "-band")
        _save_profiles(band_ch, pdir / f"{case}-steady-band-channel.npz")
    res["theory_s"] = time.perf_counter() - t0
    # local measurements: momentum balance, constitutive elements, wall laws, heat flux (shearstudy.study.local)
    walls = {"paper": (paper.PHI, paper.PHI_HARD)}
    res.update(_local_analysis(case, runs, steady, e, out, walls, log))
    if cfg.agreement:
        t0 = time.perf_counter()
        frames = {"xavg": steady_prof, "band": band_ch}
        early = {t: c.profiles[f"t={t:g}"] for t in cfg.times}
        mu = 0.0 if case == "nonrotational" else paper.CONTACT["mu"]
        rows = agreement.agreement_rows(case, e, frames, early, {"tau": st["tau"], "p": st["p"]}, walls,
                                        mu=mu, hydro_h=cfg.agreement_h, log=log, jobs=1 if cfg.quick else cfg.jobs)
        res["agreement"] = _clean(rows)
        res["best_fit_free"] = _clean({f: agreement.best(rows, "bvp", f) for f in frames if frames[f] is not None})
        res["agreement_s"] = time.perf_counter() - t0
    # energy balance: measured, and the stresses of the paper / fit / JJ tested against it
    en = c.numbers["energy"]
    tests = {"measured": compare.balance_test(st["tau"], en["dissipation"], en["dissipation_err"]),
             "paper": compare.balance_test(paper.CASES[case]["tau"], en["dissipation"], en["dissipation_err"])}
    for kind in ("fit", "fit_cooled", "jj"):
        if "state" in comps.get(kind, {}):
            tests[kind] = compare.balance_test(comps[kind]["state"].tau, en["dissipation"], en["dissipation_err"])
    res["balance_tests"] = tests
    b = dem.bagnold(steady_prof, st["tau"])
    res["bagnold"] = {k: b[k] for k in ("B_spread", "B_spread_90_10", "theta_spread", "gdot_range", "bulk")}
    np.savez(out / "series" / f"{case}-bagnold.npz", y=b["y"], gdot=b["gdot"], B=b["B"],
             theta=steady_prof.theta[0], theta_over_gdot2=b["theta_over_gdot2"])
    # dissipation profile, measured (runs with the measurement) and Eq. (23) on the DEM profile
    chis = [d for d in (dem.dissipation_profile(r, starts[r.seed]) for r in runs) if d is not None]
    chi_th = compare.theory_chi(steady_prof, e)
    chi_cool = compare.theory_chi(steady_prof, e, cool)
    arrays = {"y": steady_prof.y, "chi_theory": chi_th, "chi_theory_cooling": chi_cool}
    if chis:
        a = np.array([d["chi"] for d in chis])
        arrays["chi"] = a.mean(axis=0)
        arrays["chi_err"] = (a.std(axis=0, ddof=1) / np.sqrt(len(chis)) if len(chis) > 1 else chis[0]["chi_err"])
    h = float(steady_prof.h[0])  # totals over the whole channel, per unit wall length (ρ_pU³/8), like D_bulk
    res["dissipation_profile"] = {"n_runs_measured": len(chis), "theory_total": float(np.sum(chi_th) * h),
                                  "theory_cooling_total": float(np.sum(chi_cool) * h),
                                  "measured_total": float(np.sum(arrays["chi"]) * h) if chis else None,
                                  "cooling": cool}
    np.savez(out / "dissipation" / f"{case}.npz", **arrays)
    # E(t) of every seed and the snapshots of the first seed that has them
    stride = {r.seed: max(1, r.ts["t"].size // 3000) for r in runs}  # E(t) thinned to ≤ ~3000 points per seed
    series = {**{f"t_{r.seed}": r.ts["t"][::stride[r.seed]] for r in runs},
              **{f"E_{r.seed}": r.ts["E"][::stride[r.seed]] for r in runs}}
    for r in runs:
        ky = steadystate.kymograph(r)
        if "yc" in ky:
            s = max(1, ky["t_line"].size // 3000)
            series[f"tc_{r.seed}"], series[f"yc_{r.seed}"] = ky["t_line"][::s], ky["yc"][::s]
    np.savez(out / "series" / f"{case}.npz", **series)
    first = runs[0]
    ky = steadystate.kymograph(first, stride=max(1, first.profiles.n_windows // 400))
    np.savez(out / "series" / f"{case}-kymograph.npz", **{k: np.asarray(v) for k, v in ky.items()})
    snap = next((r for r in runs if r.snapshots is not None), None)
    res["snapshots"] = None
    if snap is not None:
        s = snap.snapshots
        labels = s.get("label", np.array(["t"] * len(s["t"])))
        sk = steadystate.structure_factor_series(snap)
        np.savez(out / "snapshots" / f"{case}.npz", t=s["t"], x=s["x"], y=s["y"], label=labels,
                 k=sk["k"], S=sk["S"], meta=np.array(json.dumps({**s["meta"], "seed": snap.seed})))
        res["snapshots"] = {"seed": snap.seed, "t": [float(x) for x in s["t"]], "label": [str(x) for x in labels]}
    # hydrodynamics from the DEM at the first time (Fig. 5), full and reduced models (Figs. 6-8)
    res["hydro"] = {}
    first = c.profiles[f"t={cfg.times[0]:g}"]
    for model in ("full", "reduced"):
        t0 = time.perf_counter()
        try:
            hy = compare.hydro_from_dem(first, e, model, cfg.times, t0=cfg.times[0], h=cfg.hydro_h)
        except ShearstudyError as exc:
            hy = {"error": str(exc), "profiles": None, "fit": None}
        entry = {"error": hy.get("error"), "wall_s": time.perf_counter() - t0, "fit": hy.get("fit"),
                 "profiles": _save_profiles(hy.get("profiles"), pdir / f"{case}-hydro-{model}.npz"), "agreement": {}}
        hp = hy.get("profiles")
        if hp is not None:
            for t in cfg.times:
                i = hp.window_index(t)
                if abs(hp.t_end[i] - t) < 1e-6:
                    entry["agreement"][f"t={t:g}"] = compare.agreement(c.profiles[f"t={t:g}"], hp, i)
        res["hydro"][model] = _clean(entry)
        log(f"  {case}: hydro {model} {entry['wall_s']:.0f} s{' (' + entry['error'][:80] + ')' if entry['error'] else ''}")
    return _clean(res)


def analyse_usweep(cfg: Config, runs: Path, out: Path) -> dict:
    """Dimensionless profiles over the same dimensionless interval for every U, against U = 1."""
    found = {}
    for U in cfg.u_values:
        folder = runs / f"usweep-U{U:g}"
        if (folder / "profiles.npz").exists():
            r = dem.load_run(folder)
            try:
                found[U] = dem.ensemble([r], *cfg.u_window, label=f"U = {U:g}")
            except ValueError:
                continue
            _save_profiles(found[U], out / "profiles" / f"usweep-U{U:g}.npz")
    res = {"U": sorted(found), "window": list(cfg.u_window), "agreement_vs_U1": {}}
    if 1.0 in found:
        for U, p in found.items():
            if U != 1.0:
                res["agreement_vs_U1"][f"{U:g}"] = compare.agreement(found[1.0], p, names=("nu", "theta", "ux"))
    return _clean(res)


def _provenance(cfg: Config, runs: Path, analysed: dict | None = None) -> dict:
    """What made this study: the command, versions, machine, start time, and the own record of each run it
    analysed (``analysed``: case -> seeds; None: every seed folder in ``runs``)."""
    from shearstudy.dem.run import provenance

    info = provenance(None)
    info["cores"] = cfg.jobs
    info["runs_folder"] = str(Path(runs).resolve())
    info["runs"] = {}
    folders = (sorted(Path(runs).glob("*-seed*")) if analysed is None else
               [Path(runs) / f"{case}-seed{seed}" for case, seeds in analysed.items() for seed in seeds])
    if analysed is not None:  # the glob above holds the measurement branches already
        folders += [b for b in map(branch_folder, folders) if b.is_dir()]
    for folder in folders:
        rf = RunFolder(folder)
        if rf.is_run:
            ri = rf.run_info()
            info["runs"][folder.name] = {k: ri.get(k) for k in ("command_line", "shearstudy_version", "lammps_version",
                                                                "git_commit", "git_dirty", "started", "branched_from")}
    return info


STARTED = "study-started.json"  # written first, so a study killed before its results can be re-run into its folder


def _prepare_out(out: Path) -> bool:
    """Refuse to mix a study into a folder of another kind; return whether the folder was created here."""
    if out.exists() and not out.is_dir():
        raise ShearstudyError(f"--out {out} is a file; give a folder for the study")
    if out.exists():
        if RunFolder(out).is_run:
            raise ShearstudyError(f"--out {out} is a run folder; give a new or a study folder")
        if any(out.iterdir()) and not any((out / name).exists() for name in ("results.json", "runs", STARTED)):
            raise ShearstudyError(f"--out {out} is not empty and holds no study; give a new or a study folder")
        return False
    return True


def run_study(out, quick: bool = False, runs=None, dem_runs: str = "all", sensitivity=None, log=print,
              preset: str = "", progress: bool = True, seeds: int | None = None, warm: str = "none") -> dict:
    """Run (or reuse) the DEM ensembles, analyse them, compare with theory and hydro, write ``out``.

    The DEM runs share a pool sized to the usable cores; each case is analysed in a second thread as soon as
    its runs are done, while the other case's DEM still runs.  ``timings`` records every stage.
    """
    from concurrent.futures import ThreadPoolExecutor as Pool

    from shearstudy.study import figures

    t_start = time.perf_counter()
    if dem_runs not in ("all", "usweep", "none"):
        raise ShearstudyError(f"dem must be 'all', 'usweep' or 'none', got {dem_runs!r}")
    if sensitivity is not None and not (Path(sensitivity) / "results.json").exists():
        raise ShearstudyError(f"--sensitivity {sensitivity}: no results.json there "
                              "(analysis/sensitivity in the repository holds the committed study)")
    if seeds is not None and not preset:
        raise ShearstudyError("--seeds applies to a --preset study (the literal study runs 4 seeds per case)")
    cfg = config(quick, preset, seeds, warm)
    if dem_runs != "all" and runs is not None:
        # without the main DEM the study analyses what --runs holds: refuse an empty or missing one up front
        if not Path(runs).is_dir():
            raise ShearstudyError(f"--runs {runs}: no such folder (it should hold the run folders of a study, "
                                  "e.g. STUDY/runs)")
        if not any(Path(runs).glob(f"{case}-seed*/summary.json") for case in cfg.scenes):
            raise ShearstudyError(f"--runs {runs}: no finished run folders of {', '.join(cfg.scenes)} there")
    out = Path(out)
    created = _prepare_out(out)
    try:
        return _run_study(cfg, out, runs, dem_runs, sensitivity, log, progress, t_start, figures, Pool)
    except BaseException:
        if created and not any((out / "runs").glob("*/summary.json")):
            shutil.rmtree(out, ignore_errors=True)  # a study that fails before any run finished leaves nothing
        raise


def _run_study(cfg, out, runs, dem_runs, sensitivity, log, progress, t_start, figures, Pool) -> dict:
    runs = Path(runs) if runs is not None else out / "runs"
    for sub in ("profiles", "series", "snapshots", "dissipation", "figures"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    (out / STARTED).write_text(json.dumps({"command_line": " ".join(sys.argv), "runs": str(runs),
                                           "started": time.strftime("%Y-%m-%dT%H:%M:%S")}) + "\n")
    timings = {"cores": cfg.jobs}
    results = {"quick": cfg.quick, "runs": str(runs), "config": _clean(asdict(cfg)), "paper": paper.as_dict(),
               "cases": {}}
    analysis_times = {}

    def analyse(case):
        t0 = time.perf_counter()
        found = _case_runs(runs, case, cfg.seeds_of(case) if dem_runs == "all" else None, log)
        if not found:
            log(f"  {case}: no runs in {runs}")
            return
        log(f"  {case}: analysing {len(found)} seed(s)")
        results["cases"][case] = analyse_case(cfg, case, found, out, log)
        analysis_times[case] = time.perf_counter() - t0

    with Pool(max_workers=1) as analysis:
        futures = []
        if dem_runs != "none":
            n = len(dem_plan(cfg, runs, out / "runs", dem_runs))
            log(f"DEM: {n} runs ({cfg.jobs} at a time)")
            why = native.unavailable()
            log("  stress summed by the compiled plugin (measure.compiled)" if why is None else
                f"  stress summed by LAMMPS variables ({why})")
            t0 = time.perf_counter()
            on_done = (lambda case: futures.append(analysis.submit(analyse, case))) if dem_runs == "all" else None
            timings["dem_case_done_s"] = run_dem(cfg, runs, out / "runs", dem_runs, log, on_case_done=on_done,
                                                 progress=progress)
            timings["dem_s"] = time.perf_counter() - t0
        done = set()
        for f in futures:
            f.result()
        done = set(results["cases"])
        for case in cfg.scenes:
            if case not in done:
                analyse(case)
    timings["analysis_s"] = analysis_times
    t0 = time.perf_counter()
    results["cases"] = {c: results["cases"][c] for c in cfg.scenes if c in results["cases"]}
    results["usweep"] = analyse_usweep(cfg, out / "runs", out)
    timings["usweep_analysis_s"] = time.perf_counter() - t0
    results["provenance"] = _clean(_provenance(cfg, runs, {c: v["seeds"] for c, v in results["cases"].items()}))
    shutil.copy(calibration.path(), out / "calibration.json")  # the measured constants this study used
    if sensitivity is not None:  # committed reference results, copied only when asked for (--sensitivity)
        sensitivity = Path(sensitivity)
        (out / "sensitivity").mkdir(exist_ok=True)
        for f in ["results.json", "table.md", *(p.name for p in sensitivity.glob("*.png"))]:
            shutil.copy(sensitivity / f, out / "sensitivity" / f)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    t0 = time.perf_counter()
    res = figures.Results.load(out)
    figures.render_all(res, out / "figures")
    from shearstudy.study import figures_band

    figures_band.render_all(res, out / "figures")
    timings["figures_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    results["timings"] = timings
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "table.md").write_text(figures.results_table(figures.Results.load(out)) + "\n")
    (out / STARTED).unlink(missing_ok=True)  # results.json now marks the folder as a study
    return results
