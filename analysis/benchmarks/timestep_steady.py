"""The time-step Pareto on the real thing: the paper scenes' steady state at δt ∈ {1, 2, 2.5, 4, 5} × 4e-4.

Each case (both paper scenes, N = 5000) is first run at the literal δt into its steady state (a long run,
``--source``); every time step is then branched from the same restart of that run (``shearstudy.dem.run.
branch_run``: same particles, same band, new δt) and run for ``--t-branch`` time units with the stress,
dissipation and band measurements on.  Sampling keeps its interval in time (0.2, 500 steps at 4e-4: the profile error of every 500 steps equals that of every 100, analysis/benchmarks/full/dem).

    python analysis/benchmarks/timestep_steady.py run --source /path/to/literal-runs --restart-step 7500000 \\
        --work /path/to/work [--t-branch 600] [--jobs 2]
    python analysis/benchmarks/timestep_steady.py summarize --work /path/to/work
    python analysis/benchmarks/timestep_steady.py rejudge   # the committed JSON again, e.g. after a rule change

``run`` writes one run folder per case and factor under ``--work`` (not committed: they are regenerable);
``summarize`` compares every δt with the literal one (steady energy balance, wall stresses on both walls,
contact fractions, x-averaged and band-frame profiles, ē and β of binary collisions), each with its error
bar and the difference in units of the combined error, and the run time per unit of simulated time, then
writes ``analysis/benchmarks/full/dem/timestep_steady.{json,md}`` and the Pareto plot.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import shearstudy
from shearstudy import paper, scene as scene_mod
from shearstudy.dem.run import SignalForwarding, branch_run
from shearstudy.runfolder import RunFolder

HERE = Path(__file__).resolve().parent
OUT = HERE / "full" / "dem"
CASES = {"rotational": "paper-rotational", "nonrotational": "paper-nonrotational"}
FACTORS = (1.0, 2.0, 2.5, 4.0, 5.0)
# The null: a branch at δt × 1 with fresh velocity fluctuations (shearstudy.dem.refresh; same positions,
# same slab flow and temperature) differs from δt × 1 only by which collisions happen.  Comparing the two
# measures how far two branches of the same physics from the same restart differ: the yardstick of every
# profile z below (the band wanders slowly, so window-to-window errors alone underestimate the difference).
NULL_SEED = 1
SAMPLE_TIME = 500 * paper.DT  # the sampling interval in time (2σ/U): 500 steps of the literal δt (0.2)


def branch_scene(case: str, factor: float, t_branch: float):
    """The paper scene at δt = factor × 4e-4 with everything measured, for a branch of ``t_branch``."""
    dt = factor * paper.DT
    every = round(SAMPLE_TIME / dt)
    return scene_mod.shipped(CASES[case]).with_values({
        "time.dt": dt, "time.t_end": t_branch, "time.checkpoint": 100.0, "measure.sample_every": every,
        "measure.window": 10.0, "measure.stress": True, "measure.dissipation": True, "measure.band": True,
        "measure.snapshots": ", ".join(f"{t:g}" for t in range(20, int(t_branch) + 1, 20))})


def run(args) -> int:
    work = Path(args.work)
    jobs = []
    for case in CASES:
        restart = Path(args.source) / case / f"restart.{args.restart_step}"
        if not restart.exists():
            raise SystemExit(f"no restart {restart}")
        for f in FACTORS:
            jobs.append((case, f, restart, None))
        jobs.append((case, 1.0, restart, NULL_SEED))
    jobs.sort(key=lambda j: -1 / j[1])  # the longest (smallest δt) first

    def one(job):
        case, f, restart, fresh = job
        folder = work / (f"{case}-x{f:g}" + ("-fresh" if fresh is not None else ""))
        if RunFolder(folder).finished:
            return folder, "already finished"
        t0 = time.perf_counter()
        cmd = [sys.executable, __file__, "run", f"--source={args.source}", f"--restart-step={args.restart_step}",
               f"--t-branch={args.t_branch}", f"(case {case}, factor {f:g}, fresh {fresh})"]
        branch_run(branch_scene(case, f, args.t_branch), restart, folder, force=True, progress=False, command=cmd,
                   fresh=fresh)
        return folder, f"{time.perf_counter() - t0:.0f} s, load {os.getloadavg()[0]:.1f}"

    with SignalForwarding(), ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for folder, msg in pool.map(one, jobs):
            print(f"{folder.name}: {msg}", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/timestep_steady.py")
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="branch every time step from the literal steady restart")
    r.add_argument("--source", required=True, help="folder with <case>/restart.<step> of the literal long runs")
    r.add_argument("--restart-step", type=int, required=True, help="step of the restart to branch from")
    r.add_argument("--work", required=True, help="where the branch run folders go")
    r.add_argument("--t-branch", type=float, default=600.0, help="length of each branch (2σ/U)")
    r.add_argument("--jobs", type=int, default=2)
    s = sub.add_parser("summarize", help="compare the branches and write the tables")
    s.add_argument("--work", required=True)
    sub.add_parser("rejudge", help="judge the committed timestep_steady.json again (no run folders needed)")
    a = ap.parse_args(argv)
    if a.what == "run":
        return run(a)
    from timestep_summary import judge, summarize, write  # noqa: E402  (analysis/benchmarks/timestep_summary.py)

    if a.what == "rejudge":
        result = json.loads((OUT / "timestep_steady.json").read_text())
        result.setdefault("made_by", {})["rejudged_by"] = {
            "command": "python analysis/benchmarks/timestep_steady.py rejudge", "version": shearstudy.__version__}
        write(judge(result), OUT)
        return 0
    summarize(Path(a.work), OUT, version=shearstudy.__version__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
