"""The worker against the bare LAMMPS loop of the same deck, at the steady state of a paper scene.

Every variant starts from the same steady restart (``--restart``, N = 5000) as a branch
(``shearstudy.dem.deck.branch_setup``) and runs ``--steps`` steps, A B A B, best of ``--repeats``, each run in a
fresh process of its own, as ``shearstudy run`` runs it (only a process's first LAMMPS instance restores the
restart's contact history, docs/lammps.md, and the worker stops rather than run without it):

* ``bare``: the deck's setup and one ``run STEPS``: LAMMPS alone, with the deck's own per-step fixes
  (wall forces) and nothing gathered into Python, also in a fresh process;
* ``worker``: :func:`shearstudy.dem.worker.drive` with the scene's default measurements (energy, wall
  forces, contacts, x-profiles), chunked every ``measure.sample_every`` steps;
* one variant per optional measurement (stress, dissipation, band) and all of them on, the stress summed by
  LAMMPS variables and by the compiled plugin (``measure.compiled``, :mod:`shearstudy.dem.native`).

Both sides count the setup (read_restart, first neighbour list) and the run; the worker also writes its
files.  ``ratio`` = worker steps/s over bare steps/s.  Writes ``analysis/benchmarks/full/dem/
worker_overhead.{json,md}``, recording the machine's load before and after.

    python analysis/benchmarks/worker_overhead.py --restart RUN/restart.STEP --case rotational \\
        [--steps 50000] [--repeats 3] [--dt-factor 1] [--sample-time 0.2]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from shearstudy import paper, results, scene as scene_mod
from shearstudy.dem.deck import branch_setup, stress_every
from shearstudy.dem.engine import new_lammps
from shearstudy.dem.run import prepare
from shearstudy.dem.worker import drive

HERE = Path(__file__).resolve().parent
OUT = HERE / "full" / "dem"
CASES = {"rotational": "paper-rotational", "nonrotational": "paper-nonrotational"}

#: every measurement the preset study turns on (the -fast presets' and the contacts' stress route)
EVERYTHING = {"measure.stress": True, "measure.dissipation": True, "measure.band": True, "measure.stress_pairs": True}

VARIANTS = [  # (name, scene overrides on top of the default measurements)
    ("worker", {}),
    ("worker, no wall forces", {"measure.wall_forces": False}),
    ("worker, no contacts", {"measure.contacts": False}),
    ("worker, profiles every 100 steps", {"measure.sample_every": 100}),
    ("worker + stress", {"measure.stress": True}),
    ("worker + dissipation", {"measure.dissipation": True}),
    ("worker + band", {"measure.band": True}),
    ("worker + stress + band (stress also in the band frame)", {"measure.stress": True, "measure.band": True}),
    ("worker + everything", {"measure.stress": True, "measure.dissipation": True, "measure.band": True}),
    ("worker + everything + stress by the contacts", EVERYTHING),
    ("worker + stress, compiled sums", {"measure.stress": True, "measure.compiled": True}),
    ("worker + stress + band, compiled sums", {"measure.stress": True, "measure.band": True, "measure.compiled": True}),
    ("worker + everything + stress by the contacts, compiled sums (what the preset study measures)",
     {**EVERYTHING, "measure.compiled": True}),
]


#: the variant with every measurement the preset study runs: the -fast presets', the contacts' stress route,
#: and the stress summed by the compiled plugin (shearstudy.dem.native), as the study does where it builds
ALL_ON = "worker + everything + stress by the contacts, compiled sums (what the preset study measures)"


def bench_scene(case: str, steps: int, dt_factor: float, sample_time: float):
    """The paper scene at δt = dt_factor × 4e-4 for ``steps`` steps, profiles every ``sample_time`` (2σ/U)."""
    dt = dt_factor * paper.DT
    every = round(sample_time / dt)
    t_end = steps * dt
    return scene_mod.shipped(CASES[case]).with_values({
        "time.dt": dt, "time.t_end": t_end, "time.checkpoint": t_end, "measure.sample_every": every,
        "measure.window": t_end, "measure.snapshots": ""})


def in_fresh_process(fn, *args):
    """``fn(*args)`` in a fresh process of its own: each LAMMPS instance is its process's first, as in
    ``shearstudy run``, and the bare loop and the worker run under the same conditions."""
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()


def bare(scene, restart: Path) -> float:
    """Wall seconds of setup + one ``run`` of the branch deck (no Python in the loop), in a fresh process."""
    return in_fresh_process(bare_here, scene, restart)


def bare_here(scene, restart: Path) -> float:
    lmp = new_lammps(["-log", "none", "-screen", "none"])
    try:
        t0 = time.perf_counter()
        lmp.commands_string(branch_setup(scene, str(restart), dump_path=os.devnull))
        lmp.command(f"run {scene.n_steps}")
        return time.perf_counter() - t0
    finally:
        lmp.close()


def branch_here(scene, restart: Path, work: Path) -> dict:
    """The worker's branch from ``restart`` in this process (which must not have made a LAMMPS instance yet)."""
    folder = prepare(scene, work, force=True, command=["worker_overhead.py"])
    return drive(folder, progress=False, branch=str(restart))


def worker(scene, restart: Path, work: Path) -> float:
    """Wall seconds of the worker's own loop (its summary's ``wall_s``: setup, chunks, measurements, files), run
    in a fresh process (the process's start-up is not counted)."""
    summary = in_fresh_process(branch_here, scene, restart, work)
    if summary.get("status") != "finished":
        raise SystemExit(f"worker run failed: {summary.get('reason')}")
    return summary["wall_s"]


def measure(case: str, restart: Path, steps: int, repeats: int, dt_factor: float, sample_time: float) -> dict:
    base = bench_scene(case, steps, dt_factor, sample_time)
    load_before = os.getloadavg()
    times: dict[str, list[float]] = {"bare": []}
    times.update({name: [] for name, _ in VARIANTS})
    with tempfile.TemporaryDirectory(prefix="shearstudy-overhead-") as tmp:
        for r in range(repeats):  # A B A B: every variant once per round
            times["bare"].append(bare(base, restart))
            for name, over in VARIANTS:
                sc = base.with_values(over) if over else base
                times[name].append(worker(sc, restart, Path(tmp) / f"{len(times[name])}-{name.replace(' ', '')}"))
            print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()), flush=True)
    best = {k: min(v) for k, v in times.items()}
    rows = [{"variant": k, "best_s": best[k], "all_s": times[k], "steps_per_s": steps / best[k],
             "ratio_to_bare": best["bare"] / best[k]} for k in times]
    return {"case": case, "steps": steps, "dt": base.time.dt, "sample_every": base.measure.sample_every,
            "stress_every": base.measure.stress_every, "stress_steps": stress_every(base),
            "repeats": repeats, "restart": str(restart), "rows": rows,
            "bare_steps_per_s": steps / best["bare"], "worker_steps_per_s": steps / best["worker"],
            "ratio": best["bare"] / best["worker"],
            "ratio_all_on": best["bare"] / best[ALL_ON],  # the preset study's measurements (issue target ≥ 0.90)
            "load_before": load_before, "load_after": os.getloadavg(),
            "cores": os.cpu_count()}


def markdown(res: dict) -> str:
    lines = ["# Worker against the bare LAMMPS loop (generated by worker_overhead.py)", "",
             f"Case {res['case']}, N = 5000, stress evaluated every {res.get('stress_steps', '?')} steps, from the steady restart {Path(res['restart']).name}; {res['steps']} steps "
             f"at δt = {res['dt']:g} (2σ/U), profiles every {res['sample_every']} steps; best of {res['repeats']}, "
             f"A B A B, each run in a fresh process.  Load before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}.",
             "", "| variant | best s | steps/s | bare / variant |", "|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['variant']} | {r['best_s']:.2f} | {r['steps_per_s']:.0f} | {r['ratio_to_bare']:.1%} |")
    lines += ["", f"ratio (worker with the default measurements / bare) = {res['ratio']:.1%} (target ≥ 95 %).",
              f"ratio_all_on (worker with every measurement of the preset study / bare) = {res['ratio_all_on']:.1%} "
              "(target ≥ 90 %)."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/worker_overhead.py")
    ap.add_argument("--restart", required=True, type=Path, help="a steady restart of the paper scene (N = 5000)")
    ap.add_argument("--case", choices=CASES, default="rotational")
    ap.add_argument("--steps", type=int, default=50000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dt-factor", type=float, default=1.0, help="δt in units of the paper's 4e-4")
    ap.add_argument("--sample-time", type=float, default=0.2, help="profile sampling interval (2σ/U)")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    res = measure(a.case, a.restart.resolve(), a.steps, a.repeats, a.dt_factor, a.sample_time)
    res["made_by"] = results.made_by("analysis/benchmarks/worker_overhead.py", argv)
    print(results.write(a.out / "worker_overhead", res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
