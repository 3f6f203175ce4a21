"""Error per core-second of the study's designs: cold seeds, warm seeds, and branches of one steady run.

    python analysis/warm/error_per_core.py --case rotational --cold RUN [RUN ...] [--warm RUN ...]
        [--branches RUN ...] [--average 1000] [--edge 20] [--study analysis/study] [--out analysis/warm]

Every run is a seed of the N = 5000 preset scene of ``--case``.  Per run:

* **transient**: cold and warm seeds, the onset t_steady of the study's criterion (``shearstudy.dem.steadiness``,
  the run's own frame); a branch of a steady run starts steady (0).  A run with no onset is reported and left
  out of its design's numbers;
* **error**: the x-averaged ν, θ and u_x over the ``--average`` time units after the onset (as
  ``shearstudy.study.local.steady_run`` takes them: batch-means errors over the windows, correlated in time), RMS over the
  bulk slabs (more than ``--edge`` σ from either wall); a run with less averaging left has its errors scaled to
  ``--average`` by √(time averaged / average);
* **cost**: (transient + average) in core-seconds at the steps per second of the worker with every measurement
  of the preset study (``analysis/benchmarks/full/dem/worker_overhead.json``, its ``ratio_all_on`` row).

Per design: the mean transient and error, and the seed-to-seed spread of the same profiles (RMS over the bulk
slabs of their standard deviation across the design's seeds) over the mean error: about 1 for independent seeds
whose errors are right, well below 1 for seeds that share a state, above 1 where seeds differ by more than one
run's errors say (x-averaged: each seed's band sits at its own height).  One seed's error is the larger of its
batch error and that spread.  Then the independent seeds n that bring the ensemble's error down to the committed
study's (``profiles/<case>-steady.npz``, or ``-steady-band.npz`` with ``--frame band``: seed-to-seed errors),
n = ⌈(one seed's error / target)²⌉, and what they cost: n × (transient + average) core-seconds, and on two cores (seeds two at
a time).  Branches are not independent (``branch_independence.py``): they are given their spread, not a count.
Writes ``error_per_core_<case>.{json,md}`` with the command and the package version.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.dem import steadiness
from shearstudy.profiles import Profiles
from shearstudy.runfolder import BAND_PROFILES, RunFolder
from shearstudy.study import local

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
FIELDS = ("nu", "theta", "ux")
DESIGNS = ("cold", "warm", "branches")


def loop_rate() -> float:
    """Steps per second of the worker with every measurement of the preset study: the best round of
    worker_overhead.json's all-on row (its sampling loop's rate, from the version that times the loop alone)."""
    sys.path.insert(0, str(REPO / "analysis" / "benchmarks"))
    from worker_overhead import ALL_ON

    res = json.loads((REPO / "analysis" / "benchmarks" / "full" / "dem" / "worker_overhead.json").read_text())
    return float(next(r for r in res["rows"] if r["variant"] == ALL_ON)["steps_per_s"])


def bulk(y: np.ndarray, height: float, edge: float) -> np.ndarray:
    return np.abs(y) <= height / 2 - edge


def seed_numbers(path: Path, design: str, average: float, edge: float, frame: str = "xavg",
                 core: float = 30.0) -> dict:
    """One run's transient, its profiles over ``average`` after it, their errors and its cost in time units;
    ``frame`` "xavg" (profiles.npz, slabs more than ``edge`` σ from a wall) or "band" (band.npz, |ỹ| ≤ ``core``)."""
    rf = RunFolder(path)
    scene = rf.scene()
    onset = 0.0 if design == "branches" else steadiness.of_run(rf, scene).t_steady
    out = {"run": str(path), "seed": scene.time.seed, "design": design, "transient": onset,
           "dt": scene.time.dt, "height": scene.box.height}
    if onset is None:
        return {**out, "steady": False}
    p = rf.profiles() if frame == "xavg" else Profiles.load(rf.file(BAND_PROFILES))
    t1 = min(onset + average, float(p.t_end[-1]))
    sel = (p.t_start >= onset - 1e-9) & (p.t_end <= t1 + 1e-9)
    # the steady means as shearstudy.study.local.steady_run takes them (ν plain, θ and u_x ν-weighted), from the
    # profiles alone: a branch may not have measured the stress
    mean, err = {}, {}
    mean["nu"], err["nu"] = local.window_average(p.nu[sel], p.nu_err[sel])
    w = np.where(np.isfinite(p.nu[sel]), p.nu[sel], 0.0)
    for f in ("theta", "ux"):
        mean[f], err[f] = local.window_average(getattr(p, f)[sel], getattr(p, f + "_err")[sel], weights=w)
    b = bulk(p.y, scene.box.height, edge) if frame == "xavg" else np.abs(p.y) <= core
    scale = math.sqrt((t1 - onset) / average)  # errors of a shorter average, scaled to ``average``
    out.update({"steady": True, "averaged": [onset, t1], "y": p.y[b].tolist(),
                "profiles": {f: mean[f][b].tolist() for f in FIELDS},
                "error": {f: float(np.sqrt(np.nanmean((err[f][b] * scale) ** 2))) for f in FIELDS},
                "time_units": onset + average})
    return out


def design_numbers(seeds: list[dict], target: dict, rate: float, independent: bool) -> dict:
    ok = [s for s in seeds if s["steady"]]
    if not ok:
        return {"seeds": len(seeds), "steady": 0}
    err = {f: float(np.mean([s["error"][f] for s in ok])) for f in FIELDS}
    res = {"seeds": len(seeds), "steady": len(ok), "transient": float(np.mean([s["transient"] for s in ok])),
           "error": err}
    if len(ok) >= 2:  # on the slabs every seed has (band-frame lattices differ from run to run)
        common = sorted(set.intersection(*(set(np.round(s["y"], 6)) for s in ok)))
        pick = [np.searchsorted(np.round(s["y"], 6), common) for s in ok]
        prof = {f: np.array([np.asarray(s["profiles"][f])[k] for s, k in zip(ok, pick)]) for f in FIELDS}
        spread = {f: float(np.sqrt(np.nanmean(np.std(prof[f], axis=0, ddof=1) ** 2))) for f in FIELDS}
        res["spread_over_error"] = {f: spread[f] / err[f] for f in FIELDS}
    res["core_s_per_seed"] = float(np.mean([s["time_units"] / s["dt"] for s in ok])) / rate
    if independent:
        # one seed's real error: its batch error, or the seeds' spread where that is larger (the band's height
        # differs from seed to seed, and the x-averaged profiles with it)
        one = {f: max(err[f], err[f] * res.get("spread_over_error", {}).get(f, 0.0)) for f in FIELDS}
        res["error_per_seed"] = one
        n = max(int(math.ceil((one[f] / target[f]) ** 2)) for f in FIELDS)
        res["seeds_for_target"] = n
        res["core_s_for_target"] = n * res["core_s_per_seed"]
        res["wall_s_two_cores"] = math.ceil(n / 2) * res["core_s_per_seed"]
    return res


def committed_target(study: Path, case: str, height: float, edge: float, frame: str = "xavg",
                     core: float = 30.0) -> dict:
    """The committed ensemble's errors (seed-to-seed), RMS over the same slabs."""
    p = Profiles.load(study / "profiles" / f"{case}-steady{'' if frame == 'xavg' else '-band'}.npz")
    b = bulk(p.y, height, edge) if frame == "xavg" else np.abs(p.y) <= core
    return {f: float(np.sqrt(np.nanmean(getattr(p, f + "_err")[0][b] ** 2))) for f in FIELDS}


def markdown(res: dict) -> str:
    lines = [f"# Error per core-second: {res['case']} (made by error_per_core.py)", "",
             f"Averaging {res['average']:g} time units (2σ/U) after each seed's onset; errors RMS over "
             + (f"the bulk slabs (more than {res['edge']:g}σ from a wall), x-averaged" if res["frame"] == "xavg" else
                f"the band frame's slabs |ỹ| ≤ {res['core']:g}σ") + f"; cost at {res['rate']:.0f} steps/s "
             "(the worker with every measurement of the preset study, `worker_overhead.json`).  Target: the "
             f"committed study's ensemble errors ν {res['target']['nu']:.3g}, θ {res['target']['theta']:.3g}, "
             f"u_x {res['target']['ux']:.3g}.", "",
             "| run | design | transient | averaged | error ν | error θ | error u_x |", "|---|---|---|---|---|---|---|"]
    for s in res["runs"]:
        if not s["steady"]:
            lines.append(f"| {Path(s['run']).name} | {s['design']} | not steady | | | | |")
            continue
        e = s["error"]
        lines.append(f"| {Path(s['run']).name} | {s['design']} | {s['transient']:g} | "
                     f"{s['averaged'][0]:g}–{s['averaged'][1]:g} | {e['nu']:.3g} | {e['theta']:.3g} | {e['ux']:.3g} |")
    lines += ["", "| design | seeds (steady) | mean transient | core-s per seed | spread / error (ν, θ, u_x) | "
                  "one seed's error (ν, θ, u_x) | independent seeds for the target | core-s | wall s on 2 cores |",
              "|---|---|---|---|---|---|---|---|---|"]
    for name, d in res["designs"].items():
        if not d.get("steady"):
            lines.append(f"| {name} | {d.get('seeds', 0)} (0) | | | | | | | |")
            continue
        so = d.get("spread_over_error")
        so_txt = ", ".join(f"{so[f]:.2f}" for f in FIELDS) if so else "—"
        n = d.get("seeds_for_target")
        one = d.get("error_per_seed")
        one_txt = ", ".join(f"{one[f]:.3g}" for f in FIELDS) if one else "—"
        lines.append(f"| {name} | {d['seeds']} ({d['steady']}) | {d['transient']:.0f} | {d['core_s_per_seed']:.0f} | "
                     f"{so_txt} | {one_txt} | {n if n is not None else 'not independent'} | "
                     f"{d.get('core_s_for_target', float('nan')):.0f} | {d.get('wall_s_two_cores', float('nan')):.0f} |")
    lines += ["", f"Command: `{res['made_by']['command']}` (shearstudy {res['made_by']['version']})."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/error_per_core.py")
    ap.add_argument("--case", required=True, choices=("rotational", "nonrotational"))
    ap.add_argument("--cold", nargs="+", type=Path, required=True)
    ap.add_argument("--warm", nargs="*", type=Path, default=[])
    ap.add_argument("--branches", nargs="*", type=Path, default=[])
    ap.add_argument("--average", type=float, default=1000.0)
    ap.add_argument("--edge", type=float, default=20.0, help="x-averaged: slabs this far from a wall left out (σ)")
    ap.add_argument("--frame", choices=("xavg", "band"), default="xavg")
    ap.add_argument("--core", type=float, default=30.0, help="band frame: slabs with |ỹ| up to this (σ)")
    ap.add_argument("--study", type=Path, default=REPO / "analysis" / "study")
    ap.add_argument("--out", type=Path, default=HERE)
    a = ap.parse_args(argv)
    rate = loop_rate()
    runs = [seed_numbers(p, d, a.average, a.edge, a.frame, a.core) for d, paths in zip(DESIGNS, (a.cold, a.warm, a.branches))
            for p in paths]
    height = runs[0]["height"]
    target = committed_target(a.study, a.case, height, a.edge, a.frame, a.core)
    designs = {d: design_numbers([s for s in runs if s["design"] == d], target, rate, d != "branches")
               for d in DESIGNS if any(s["design"] == d for s in runs)}
    res = {"case": a.case, "frame": a.frame, "core": a.core, "average": a.average, "edge": a.edge, "rate": rate, "target": target, "runs": runs,
           "designs": designs,
           "made_by": {"command": " ".join(["python", "analysis/warm/error_per_core.py",
                                            *(argv if argv is not None else sys.argv[1:])]),
                       "version": shearstudy.__version__}}
    for s in res["runs"]:
        s.pop("profiles", None), s.pop("y", None)
    a.out.mkdir(parents=True, exist_ok=True)
    name = f"error_per_core_{a.case}" + ("" if a.frame == "xavg" else "_band")
    (a.out / f"{name}.json").write_text(json.dumps(res, indent=1) + "\n")
    (a.out / f"{name}.md").write_text(markdown(res) + "\n")
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
