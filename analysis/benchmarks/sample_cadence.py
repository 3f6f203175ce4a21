"""How often the worker must sample: the error a sparser sampling adds against what it saves, on a steady restart.

``measure.sample_every`` sets the steps between two samples: at each the worker gathers the disks and bins their
kinetic moments (profiles, kinetic stress and heat flux, in the channel and in the band's frame), refits the band
centreline, reads every contact (loss, elastic energy, the stress by the contacts) and reads the collisional sums
LAMMPS averaged since the last sample.  Its Python side costs per sample, so sampling half as often halves it.
The collisional sums, and with the compiled sums the contacts' losses, are averaged inside LAMMPS at every
``measure.stress_every`` steps whatever the sampling, so they do not change with it; evaluating them less often
is a saving of its own.  A design is ``S`` (sample every S, 2σ/U), ``S/E`` (and evaluate the sums every E
steps instead of the default half contact) or ``S/E/D`` (and the contacts' losses every D steps instead of E).
This script measures both sides on the real steady state of a paper scene (N = 5000), with every measurement
the preset study runs:

* **error**: one branch from ``--restart`` per design of ``--every``, each ``--time`` long.  The
  dynamics do not depend on what is measured, so every branch follows the same trajectory; the script checks this
  on the energy series at the samples the branches share.  Each window (``--window``) gives each design's
  profiles; the difference between a design's window mean and the first (densest) design's is the noise the
  sparser design adds.  It is set against the spread of the densest design's window means, the fluctuation any
  measurement of the state has: ``added`` = std_w(mean_s − mean_s0) / std_w(mean_s0), the median over the slabs
  of the dense band (ν > 0.4) and of its edges (0.15 < ν < 0.4), per field.  A window's error grows by
  √(1 + added²).  A design could also shift the average itself (the band frame is continued along its tangent
  for longer between samples): ``shift`` = |mean_w(mean_s − mean_s0)| / (std_w(mean_s0)/√n_w), the shift of the
  whole branch's average in units of that average's error, median over the same slabs.
* **cost**: the worker with every measurement on (``worker_overhead.EVERYTHING``, compiled sums) at each
  design against the bare LAMMPS loop of the deck with the default measurements (``worker_overhead.py``'s
  ``bare``: what the ratio ``ratio_all_on`` is taken against), ``--cost-steps`` steps, A B A B, best of
  ``--repeats``.  Run it on a quiet machine; the error part is not a timing and may share the machine.

Writes ``analysis/benchmarks/full/dem/sample_cadence_<case>.{json,md}``; ``--only error`` or ``--only cost`` runs one
part and keeps the other part of an existing file.

    python analysis/benchmarks/sample_cadence.py --restart RUN/restart.STEP --case nonrotational \\
        [--time 200] [--window 10] [--every 0.2,0.4,1,1/20] [--dt-factor 2] [--cost-steps 25000] [--repeats 3] \\
        [--only error|cost]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from shearstudy import paper, results

sys.path.insert(0, str(Path(__file__).resolve().parent))
from shearstudy.dem.deck import dissipation_every, stress_every  # noqa: E402
from worker_overhead import (EVERYTHING, OUT, bare, bench_scene, branch_arguments, branch_here,  # noqa: E402
                             worker)  # (the same steady branch)

#: the fields compared per file a branch writes: the x-averaged profiles and local fields, and the band frame's
FIELDS = {"profiles.npz": ("nu", "ux", "theta"), "stress.npz": ("Pxy", "Pyy", "qy"), "dissipation.npz": ("D",),
          "band.npz": ("nu", "ux", "theta"), "stress-band.npz": ("Pxy", "Pyy", "qy")}
REGIONS = {"band (nu > 0.4)": (0.4, np.inf), "edges (0.15 < nu < 0.4)": (0.15, 0.4)}


def design(text: str) -> tuple[float, int, int]:
    """``"S"``, ``"S/E"`` or ``"S/E/D"``: sample every S (2σ/U), evaluate the collisional sums every E steps and
    the contacts' losses every D steps (0, or left out: the default, and D = E)."""
    parts = text.split("/")
    if not 1 <= len(parts) <= 3:
        raise ValueError(f"design {text!r}: expected S, S/E or S/E/D")
    sample, *steps = parts
    steps = [int(x or 0) for x in steps] + [0] * (2 - len(steps))
    return float(sample), steps[0], steps[1]


def scene_at(case: str, steps: int, dt_factor: float, every: str, window: float):
    """The steady branch of ``case`` with every preset measurement on, at the design ``every`` (:func:`design`)."""
    sample, stress, losses = design(every)
    sc = bench_scene(case, steps, dt_factor, sample).with_values({**EVERYTHING, "measure.compiled": True,
                                                                  "measure.stress_every": stress,
                                                                  "measure.dissipation_every": losses})
    return sc.with_values({"measure.window": window})


def _windows(folder: Path, name: str) -> dict:
    d = np.load(folder / name, allow_pickle=False)
    return {k: d[k] for k in d.files if k != "meta"}


def _on_common_slabs(a: dict, b: dict) -> tuple[dict, dict]:
    """Both branches' window arrays on the slabs they share (the band frame's ỹ range can differ)."""
    ea, eb = np.round(a["y_edges"], 6), np.round(b["y_edges"], 6)
    common = np.intersect1d(ea, eb)
    ia, ib = np.searchsorted(ea, common[:-1]), np.searchsorted(eb, common[:-1])
    n = min(a["t_end"].size, b["t_end"].size)
    pick = lambda d, i: {k: v[:n, i] for k, v in d.items() if v.ndim == 2 and v.shape[1] == d["y_edges"].size - 1}  # noqa: E731
    return pick(a, ia), pick(b, ib)


def added_noise(folders: dict[str, Path]) -> dict:
    """Per interval, file and field: the median over the band's and its edges' slabs of the added noise."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # band-frame slabs no window reached are NaN, left out
        return _added_noise(folders)


def _added_noise(folders: dict[str, Path]) -> dict:
    ref_every = next(iter(folders))  # the densest design comes first
    out, shifts = {}, {}
    for every, folder in folders.items():
        row, shift = {}, {}
        for name, fields in FIELDS.items():
            if not (folder / name).exists():
                continue
            ref, got = _on_common_slabs(_windows(folders[ref_every], name), _windows(folder, name))
            nu = np.nanmean(ref["nu"], axis=0) if "nu" in ref else \
                np.nanmean(_on_common_slabs(_windows(folders[ref_every], "profiles.npz"),
                                            _windows(folder, "profiles.npz"))[0]["nu"], axis=0)
            for f in fields:
                diff = got[f] - ref[f]
                n_w = np.sum(np.isfinite(diff), axis=0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    spread = np.nanstd(ref[f], axis=0, ddof=1)
                    r = np.nanstd(diff, axis=0, ddof=1) / spread
                    z = np.abs(np.nanmean(diff, axis=0)) / (spread / np.sqrt(n_w))
                for region, (lo, hi) in REGIONS.items():
                    m = (nu > lo) & (nu < hi) & np.isfinite(r)
                    key = f"{name[:-4]} {f} {region}"
                    row[key] = float(np.median(r[m])) if m.any() else float("nan")
                    shift[key] = float(np.median(z[m & np.isfinite(z)])) if (m & np.isfinite(z)).any() else float("nan")
        out[every], shifts[every] = row, shift
    return {"added": out, "shift": shifts}


def same_trajectory(folders: dict[str, Path]) -> float:
    """The largest relative difference of E between branches at the sample times they share."""
    series = {}
    for every, folder in folders.items():
        t, E = np.loadtxt(folder / "timeseries.csv", delimiter=",", skiprows=1, usecols=(1, 2), unpack=True)
        series[every] = dict(zip(np.round(t, 6), E))
    ref = series[next(iter(series))]
    worst = 0.0
    for every, s in series.items():
        shared = [k for k in s if k in ref]
        worst = max(worst, max(abs(s[k] - ref[k]) / abs(ref[k]) for k in shared))
    return worst


def _branch(case: str, steps: int, dt_factor: float, every: str, window: float, restart: Path, folder: Path) -> str:
    """One error branch, in a process of its own (see :func:`error_part`)."""
    summary = branch_here(scene_at(case, steps, dt_factor, every, window), restart, folder)
    if summary.get("status") != "finished":
        raise SystemExit(f"branch {every} failed: {summary.get('reason')}")
    return every


def error_part(case: str, restart: Path, everies: list[str], t: float, window: float, dt_factor: float,
               keep: Path | None) -> dict:
    """Every design's branch, two at a time, each in a fresh process: the granular pair style names its contact
    history fix with a counter of the pair styles made in the process, so only the first LAMMPS instance of a
    process restores the restart's contact history (docs/lammps.md); in one process the first branch alone would
    start with its tangential springs stretched and the others from relaxed ones."""
    with tempfile.TemporaryDirectory(prefix="shearstudy-sampling-") as tmp:
        root = keep or Path(tmp)
        folders = {every: root / f"every-{every.replace('/', '-')}" for every in everies}
        steps = round(t / (dt_factor * paper.DT))
        with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"),
                                 max_tasks_per_child=1) as pool:  # one branch per process
            jobs = [pool.submit(_branch, case, steps, dt_factor, e, window, restart, folders[e]) for e in everies]
            for job in as_completed(jobs):
                print(f"branch {job.result()} done", flush=True)
        noise = added_noise(folders)
        probes = {k: scene_at(case, round(window / (dt_factor * paper.DT)), dt_factor, k, window) for k in everies}
        return {"time": t, "window": window, "windows": int(round(t / window)),
                "max_rel_dE_between_branches": same_trajectory(folders), **noise,
                "stress_steps": {k: stress_every(sc) for k, sc in probes.items()},
                "loss_steps": {k: dissipation_every(sc) for k, sc in probes.items()}}


def cost_part(case: str, restart: Path, everies: list[str], steps: int, dt_factor: float, repeats: int) -> dict:
    load_before = os.getloadavg()
    scenes = {e: scene_at(case, steps, dt_factor, e, steps * dt_factor * paper.DT) for e in everies}
    # the bare loop of worker_overhead.py: the deck with the default measurements only, nothing gathered
    base = bench_scene(case, steps, dt_factor, design(everies[0])[0])
    times = {"bare": [], **{k: [] for k in scenes}}
    with tempfile.TemporaryDirectory(prefix="shearstudy-sampling-cost-") as tmp:
        for r in range(repeats):  # A B A B
            times["bare"].append(bare(base, restart)[0])  # whole runs: setup + run
            for k, sc in scenes.items():
                times[k].append(worker(sc, restart, Path(tmp) / f"{r}-{k.replace('/', '-')}")[0])
            print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()), flush=True)
    best = {k: min(v) for k, v in times.items()}
    return {"steps": steps, "repeats": repeats, "best_s": best, "all_s": times,
            "ratio_to_bare": {k: best["bare"] / best[k] for k in scenes},
            "load_before": load_before, "load_after": os.getloadavg()}


def markdown(res: dict) -> str:
    lines = ["# Worker sampling interval: added error against cost (generated by sample_cadence.py)", "",
             f"Case {res['case']}, N = 5000, branched from the steady restart {Path(res['restart']).name}; "
             f"δt = {res['dt']:g} (2σ/U); every measurement the preset study runs (compiled sums).", ""]
    err = res.get("error")
    if err:
        lines += [f"Error: one branch per interval, {err['time']:g} time units each, {err['windows']} windows of "
                  f"{err['window']:g}; largest relative difference of E between branches at shared samples "
                  f"{err['max_rel_dE_between_branches']:.1e} (the same trajectory).  `added` = std_w(window mean − "
                  "densest design's) / std_w(densest design's window means), median over slabs; a window's "
                  "error grows by √(1 + added²).  `shift` = |mean_w(window mean − densest design's)| / "
                  "(std_w(densest design's window means)/√n_w): the shift of the branch's whole average in units "
                  "of its error, median over slabs.  A design `S/E` samples every S (2σ/U) and evaluates the "
                  "collisional sums and the contacts' losses every E steps, `S/E/D` the losses every D steps "
                  "instead; `S` alone evaluates both every "
                  f"{next(iter(err.get('stress_steps', {}).values()), '?')} steps (half a contact).", ""]
        designs = list(err["added"])
        keys = list(err["added"][designs[0]].keys())
        lines += ["| field | " + " | ".join(f"added, {e}" for e in designs[1:])
                  + (" | " + " | ".join(f"shift, {e}" for e in designs[1:]) if "shift" in err else "") + " |",
                  "|---|" + "---|" * (len(designs[1:]) * (2 if "shift" in err else 1))]
        for k in keys:
            cells = [f"{err['added'][e][k]:.3f}" for e in designs[1:]]
            if "shift" in err:
                cells += [f"{err['shift'][e][k]:.2f}" for e in designs[1:]]
            lines.append(f"| {k} | " + " | ".join(cells) + " |")
        lines.append("")
    cost = res.get("cost")
    if cost:
        made = cost.get("made_by", {}).get("command", "")
        lines += [f"Cost: {cost['steps']} steps, best of {cost['repeats']}, A B A B; load before "
                  f"{cost['load_before'][0]:.2f}, after {cost['load_after'][0]:.2f}"
                  + (f"; made by `{made}`" if made else "") + ".", "",
                  "| design (sample every, 2σ/U [/ sums every, steps]) | best s | bare / worker |", "|---|---|---|",
                  f"| bare loop | {cost['best_s']['bare']:.2f} | 100.0% |"]
        for k, r in cost["ratio_to_bare"].items():
            lines.append(f"| {k} | {cost['best_s'][k]:.2f} | {r:.1%} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/sample_cadence.py")
    branch_arguments(ap, case="nonrotational")
    ap.add_argument("--time", type=float, default=200.0, help="length of each error branch (2σ/U)")
    ap.add_argument("--window", type=float, default=10.0, help="profile window (2σ/U)")
    ap.add_argument("--every", default="0.2,0.4,1,1/20",
                    help="designs S, S/E or S/E/D (sample every S, 2σ/U; sums every E steps; losses every D), densest first")
    ap.add_argument("--cost-steps", type=int, default=25000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", choices=("error", "cost"), default=None)
    ap.add_argument("--keep", type=Path, default=None, help="keep the error branches' run folders here")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    everies = [x.strip() for x in a.every.split(",")]
    dt = a.dt_factor * paper.DT
    bad = [e for e in everies if round(a.window / dt) % round(design(e)[0] / dt)]
    if bad:
        raise SystemExit(f"--every {a.every}: each interval's steps ({', '.join(bad)}) must "
                         f"divide the window's {round(a.window / dt)} (--window {a.window:g} at δt = {dt:g})")
    path = a.out / f"sample_cadence_{a.case}"
    res = json.loads(path.with_suffix(".json").read_text()) if a.only and path.with_suffix(".json").exists() else {}
    res.update({"case": a.case, "restart": str(a.restart.resolve()), "dt": a.dt_factor * paper.DT})
    if a.only in (None, "error"):
        res["error"] = error_part(a.case, a.restart.resolve(), everies, a.time, a.window, a.dt_factor, a.keep)
    if a.only in (None, "cost"):
        res["cost"] = cost_part(a.case, a.restart.resolve(), everies, a.cost_steps, a.dt_factor, a.repeats)
    made_by = results.made_by("analysis/benchmarks/sample_cadence.py", argv)
    for part in ("error", "cost"):  # each part records the command that made it
        if a.only in (None, part):
            res[part]["made_by"] = made_by
    print(results.write(path, res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
