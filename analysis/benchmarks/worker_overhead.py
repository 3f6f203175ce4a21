"""The worker against the bare LAMMPS loop of the same deck, at the steady state of a paper scene.

Every variant starts from the same steady restart (``--restart``, N = 5000) as a branch
(``shearstudy.dem.deck.branch_setup``) and runs ``--steps`` steps, ``--repeats`` rounds A B A B, each run in a
fresh process of its own, as ``shearstudy run`` runs it (only a process's first LAMMPS instance restores the
restart's contact history, docs/lammps.md, and the worker stops rather than run without it):

* ``bare``: the deck's setup and one ``run STEPS``: LAMMPS alone, with the deck's own per-step fixes
  (wall forces) and nothing gathered into Python, also in a fresh process;
* ``worker``: :func:`shearstudy.dem.worker.drive` with the scene's default measurements (energy, wall
  forces, contacts, x-profiles), chunked every ``measure.sample_every`` steps;
* one variant per optional measurement (stress, dissipation, band) and all of them on, the stress summed by
  LAMMPS variables and by the compiled plugin (``measure.compiled``, :mod:`shearstudy.dem.native`).

``ratio`` = the bare ``run``'s seconds over the worker's sampling loop's (its summary's ``loop_s``: the chunks of
steps, the samples, the checkpoints), each worker run right after a bare loop of its own, the median over rounds
(the machine's speed drifts too much between rounds for the best of each to compare): the ratio of the steps per
second a long run goes at.  ``ratio_whole_run`` counts each side's setup too (read_restart, the deck, the first
neighbour list; the worker's measurements' preparation and the files it writes at the end; ``setup_s``), a
fixed cost that a run of 50 000 steps weights about 20 times as much as a study's seeds of a million do.  Writes
``analysis/benchmarks/full/dem/worker_overhead.{json,md}``, recording the machine's load before and after.

    python analysis/benchmarks/worker_overhead.py --restart RUN/restart.STEP --case rotational \\
        [--steps 50000] [--repeats 3] [--dt-factor 1] [--sample-time 0.2]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from shearstudy import paper, results, scene as scene_mod
from shearstudy.dem.deck import branch_setup, stress_every
from shearstudy.dem.engine import new_lammps, worker_env
from shearstudy.dem.run import prepare
from shearstudy.dem.worker import drive

HERE = Path(__file__).resolve().parent
OUT = HERE / "full" / "dem"
CASES = {"rotational": "paper-rotational", "nonrotational": "paper-nonrotational"}

#: every measurement the preset study turns on (the -fast presets' and the contacts' stress route)
EVERYTHING = {"measure.stress": True, "measure.dissipation": True, "measure.band": True, "measure.stress_pairs": True}

#: every measurement sampled as the other rows are, the sums at their default cadence: the literal study's design
EVERYTHING_LITERAL = "worker + everything + stress by the contacts, compiled sums"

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
    (EVERYTHING_LITERAL, {**EVERYTHING, "measure.compiled": True}),
]

#: the variant with every measurement the preset study runs: the -fast presets', the contacts' stress route,
#: and the stress summed by the compiled plugin (shearstudy.dem.native), as the study does where it builds,
#: sampled and summed at the -fast preset's own cadences (:func:`preset_cadences`)
ALL_ON = "worker + everything, sampled and summed as the fast preset does (what the preset study measures)"
#: the rows of ``--rows preset``: the loop, the default worker and every measurement at both cadences
PRESET_ROWS = ("worker", EVERYTHING_LITERAL, ALL_ON)
PRESETS = {"rotational": "paper-rotational-fast", "nonrotational": "paper-nonrotational-fast"}


def preset_cadences(case: str, dt: float) -> dict:
    """The -fast preset's sampling interval and its sums' and losses' cadences, in steps of ``dt`` (2σ/U), read
    from the shipped preset (0: the default cadence) and converted at the same times."""
    p = scene_mod.shipped(PRESETS[case])
    per = p.time.dt / dt
    m = p.measure
    return {"measure.sample_every": round(m.sample_every * per), "measure.stress_every": round(m.stress_every * per),
            "measure.dissipation_every": round(m.dissipation_every * per)}


def preset_windows(case: str) -> dict:
    """The -fast preset's profile window and checkpoint interval (2σ/U), read from the shipped preset: how often
    the worker closes a window and writes its files (every checkpoint, :meth:`Measurement.save`)."""
    p = scene_mod.shipped(PRESETS[case])
    return {"measure.window": p.measure.window, "time.checkpoint": p.time.checkpoint}


def variants(case: str, dt: float, rows: str) -> list[tuple[str, dict]]:
    """Every variant (``rows`` "all") or the preset's rows only ("preset"), each with its scene overrides."""
    every = VARIANTS + [(ALL_ON, {**EVERYTHING, "measure.compiled": True, **preset_cadences(case, dt)})]
    return every if rows == "all" else [v for v in every if v[0] in PRESET_ROWS]


def bench_scene(case: str, steps: int, dt_factor: float, sample_time: float):
    """The paper scene at δt = dt_factor × 4e-4 for ``steps`` steps, profiles every ``sample_time`` (2σ/U)."""
    dt = dt_factor * paper.DT
    every = round(sample_time / dt)
    t_end = steps * dt
    return scene_mod.shipped(CASES[case]).with_values({
        "time.dt": dt, "time.t_end": t_end, "time.checkpoint": t_end, "measure.sample_every": every,
        "measure.window": t_end, "measure.snapshots": ""})


def branch_arguments(ap: argparse.ArgumentParser, case: str = "rotational", dt_factor: float = 2.0) -> None:
    """The arguments of every benchmark on a steady branch of a paper scene: the restart, the case, δt."""
    ap.add_argument("--restart", required=True, type=Path, help="a steady restart of the paper scene (N = 5000)")
    ap.add_argument("--case", choices=tuple(CASES), default=case)
    ap.add_argument("--dt-factor", type=float, default=dt_factor, help="δt in units of the paper's 4e-4 (the presets': 2)")


def in_fresh_process(fn, *args):
    """``fn(*args)`` in a fresh process of its own: each LAMMPS instance is its process's first, as in
    ``shearstudy run``, and the bare loop and the worker run under the same conditions, in the worker's own
    environment (:func:`as_the_worker_runs`)."""
    as_the_worker_runs()
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()


def as_the_worker_runs() -> dict:
    """The environment ``shearstudy run`` gives its worker (:func:`shearstudy.dem.engine.worker_env`, one
    OpenMP thread), set in this process for the processes it starts, and returned.  Without it numpy's BLAS
    starts a thread per core whose spinning costs CPU time: under valgrind two identical 10 000-step runs then
    differed by up to 190 million instructions (1 % of the worker's), with it by 1 million."""
    env = worker_env(1)
    os.environ.update(env)
    return env


def bare(scene, restart: Path) -> tuple[float, float]:
    """Wall seconds of the branch deck's setup + one ``run`` (no Python in the loop), and of the ``run`` alone,
    in a fresh process."""
    return in_fresh_process(bare_here, scene, restart)


def bare_here(scene, restart: Path) -> tuple[float, float]:
    lmp = new_lammps(["-log", "none", "-screen", "none"])
    try:
        t0 = time.perf_counter()
        lmp.commands_string(branch_setup(scene, str(restart), dump_path=os.devnull))
        t1 = time.perf_counter()
        lmp.command(f"run {scene.n_steps}")
        t2 = time.perf_counter()
        return t2 - t0, t2 - t1
    finally:
        lmp.close()


def branch_here(scene, restart: Path, work: Path) -> dict:
    """The worker's branch from ``restart`` in this process (which must not have made a LAMMPS instance yet)."""
    folder = prepare(scene, work, force=True, command=["worker_overhead.py"])
    return drive(folder, progress=False, branch=str(restart))


def worker(scene, restart: Path, work: Path) -> tuple[float, float]:
    """Wall seconds of the worker's run (its summary's ``wall_s``: setup, chunks, measurements, files) and of
    its sampling loop alone (``loop_s``: the chunks, the samples, the checkpoints), run in a fresh process (the
    process's start-up is not counted)."""
    summary = in_fresh_process(branch_here, scene, restart, work)
    if summary.get("status") != "finished":
        raise SystemExit(f"worker run failed: {summary.get('reason')}")
    return summary["wall_s"], summary["loop_s"]


def measure(case: str, restart: Path, steps: int, repeats: int, dt_factor: float, sample_time: float,
            rows: str = "all") -> dict:
    base = bench_scene(case, steps, dt_factor, sample_time)
    chosen = variants(case, base.time.dt, rows)
    load_before = os.getloadavg()
    names = ["bare"] + [name for name, _ in chosen]
    whole: dict[str, list[float]] = {name: [] for name in names}  # setup + run, as the worker's wall_s
    loop: dict[str, list[float]] = {name: [] for name in names}  # the run alone, as the worker's loop_s
    pairs: dict[str, list[float]] = {name: [] for name, _ in chosen}  # bare / variant of the loops, back to back
    pairs_whole: dict[str, list[float]] = {name: [] for name, _ in chosen}  # the same of the whole runs
    # the all-on row also closes its windows and saves as the preset does (the other rows and the other
    # benchmarks, whose runs are shorter than a window, close one window at the end)
    scenes = {name: base.with_values({**over, **(preset_windows(case) if name == ALL_ON else {})}) if over else base
              for name, over in chosen}
    with tempfile.TemporaryDirectory(prefix="shearstudy-overhead-") as tmp:
        for r in range(repeats):  # A B A B: every variant once per round, each right after a bare loop of its own
            for name, sc in scenes.items():
                for times, t in zip((whole, loop), bare(base, restart)):
                    times["bare"].append(t)
                ran = worker(sc, restart, Path(tmp) / f"{len(whole[name])}-{name.replace(' ', '')}")
                for times, t in zip((whole, loop), ran):
                    times[name].append(t)
                pairs[name].append(loop["bare"][-1] / loop[name][-1])
                pairs_whole[name].append(whole["bare"][-1] / whole[name][-1])
            print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in loop.items()), flush=True)
    pairs["bare"] = pairs_whole["bare"] = [1.0] * repeats
    best = {k: min(v) for k, v in whole.items()}
    best_loop = {k: min(v) for k, v in loop.items()}
    rows = [{"variant": k, "best_loop_s": best_loop[k], "all_loop_s": loop[k], "steps_per_s": steps / best_loop[k],
             "ratio_to_bare": statistics.median(pairs[k]), "ratio_pairs": pairs[k],
             "best_s": best[k], "all_s": whole[k], "steps_per_s_whole_run": steps / best[k],
             "ratio_to_bare_whole_run": statistics.median(pairs_whole[k]), "ratio_pairs_whole_run": pairs_whole[k],
             "ratio_best_of": best_loop["bare"] / best_loop[k]} for k in names]
    return {"case": case, "steps": steps, "dt": base.time.dt, "sample_every": base.measure.sample_every,
            "stress_every": base.measure.stress_every, "stress_steps": stress_every(base),
            "repeats": repeats, "restart": str(restart), "rows": rows,
            "bare_steps_per_s": steps / best_loop["bare"], "worker_steps_per_s": steps / best_loop["worker"],
            # the median over rounds of bare / variant run back to back: the machine's speed drifts by up to a
            # factor of two within minutes, which a ratio of the best of each (``ratio_best_of``) does not cancel.
            # The ratios are of the loops' steps per second, the rate a long run goes at; the whole runs' add
            # each side's setup (read_restart, the measurements' preparation and files), a fixed cost that a
            # benchmark's short run weights far more than a study's runs of a million steps do
            "ratio": statistics.median(pairs["worker"]),
            "ratio_all_on": statistics.median(pairs[ALL_ON]),  # the preset study's measurements (target ≥ 0.90)
            "ratio_whole_run": statistics.median(pairs_whole["worker"]),
            "ratio_all_on_whole_run": statistics.median(pairs_whole[ALL_ON]),
            "setup_s": {k: statistics.median(w - lp for w, lp in zip(whole[k], loop[k])) for k in names},
            "preset_cadences": preset_cadences(case, base.time.dt), "preset_windows": preset_windows(case),
            "load_before": load_before, "load_after": os.getloadavg(),
            "cores": os.cpu_count()}


#: how each benchmark runs a variant, in its table's header
FRESH_PROCESS = "in a fresh process with the worker's environment (one OpenMP thread)"


def branch_words(res: dict) -> str:
    """The case, the restart and δt of a benchmark branched from a steady restart, for its table's header."""
    return (f"Case {res['case']}, N = 5000, branched from the steady restart {Path(res['restart']).name}; "
            f"δt = {res['dt']:g} (2σ/U).")


def cadence_words(pc: dict) -> str:
    """The ``-fast`` preset's cadences (:func:`preset_cadences`) in words, for a benchmark's table header."""
    return (f"samples every {pc['measure.sample_every']} steps, sums the stress every {pc['measure.stress_every']} "
            f"and the losses every {pc['measure.dissipation_every']} steps")


def _cadence_note(res: dict) -> str:
    pc = res.get("preset_cadences")
    if not pc:
        return ""
    return (f"  The last row samples every {pc['measure.sample_every']} steps and sums the collisional stress every "
            f"{pc['measure.stress_every']} and the contacts' losses every {pc['measure.dissipation_every']} steps, "
            "as the fast preset does (0: the default, half a contact)"
            + (f", and closes a profile window every {res['preset_windows']['measure.window']:g} time units and "
               f"writes its files at every checkpoint ({res['preset_windows']['time.checkpoint']:g}) and at the end"
               if res.get("preset_windows") else "") + ".")


def markdown(res: dict) -> str:
    lines = ["# Worker against the bare LAMMPS loop (generated by worker_overhead.py)", "",
             f"Case {res['case']}, N = 5000, stress evaluated every {res.get('stress_steps', '?')} steps, from the steady restart {Path(res['restart']).name}; {res['steps']} steps "
             f"at δt = {res['dt']:g} (2σ/U), profiles every {res['sample_every']} steps; {res['repeats']} rounds, "
             f"A B A B, each run {FRESH_PROCESS}.  Load before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}."
             + _cadence_note(res),
             "", "`bare / variant`: the median over rounds of the bare loop's time over the variant's, each variant run "
             "right after a bare loop of its own (the range over rounds beside it), of the loops alone: the bare "
             "`run` and the worker's sampling loop (its chunks of steps, samples and checkpoints; the summary's "
             "`loop_s`), the steps per second a long run goes at.  `whole run` adds each side's setup (read_restart, "
             "the deck, the measurements' preparation and files at the end; `setup s`, the median), a fixed cost "
             "that this benchmark's short runs weight far more than a study's runs of a million steps.  `best s` and "
             "`steps/s` are the best of the variant's rounds, of the loop.", "",
             "| variant | best s | steps/s (best) | bare / variant | range over rounds | setup s | bare / variant, whole run |",
             "|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        pairs = r["ratio_pairs"]
        lines.append(f"| {r['variant']} | {r['best_loop_s']:.2f} | {r['steps_per_s']:.0f} | {r['ratio_to_bare']:.1%} | "
                     f"{min(pairs):.1%}–{max(pairs):.1%} | {res['setup_s'][r['variant']]:.2f} | "
                     f"{r['ratio_to_bare_whole_run']:.1%} |")
    lines += ["", f"ratio (worker with the default measurements / bare) = {res['ratio']:.1%} (target ≥ 95 %); "
              f"whole runs {res['ratio_whole_run']:.1%}.",
              f"ratio_all_on (worker with every measurement of the preset study / bare) = {res['ratio_all_on']:.1%} "
              f"(target ≥ 90 %); whole runs {res['ratio_all_on_whole_run']:.1%} (ratio_all_on_whole_run)."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/worker_overhead.py")
    branch_arguments(ap, dt_factor=1.0)
    ap.add_argument("--steps", type=int, default=50000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sample-time", type=float, default=0.2, help="profile sampling interval (2σ/U)")
    ap.add_argument("--rows", choices=("all", "preset"), default="all",
                    help="every variant, or the loop, the default worker and every measurement at both cadences")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    res = measure(a.case, a.restart.resolve(), a.steps, a.repeats, a.dt_factor, a.sample_time, a.rows)
    res["made_by"] = results.made_by("analysis/benchmarks/worker_overhead.py", argv)
    print(results.write(a.out / "worker_overhead", res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
