"""The worker's cost against the bare LAMMPS loop in instructions executed, which the machine's speed does not move.

    python analysis/benchmarks/instructions.py --restart RUN/restart.STEP --case rotational \\
        [--steps 5000,10000] [--dt-factor 2]

``worker_overhead.py`` times the same comparison in wall seconds, best of several rounds; on a shared machine
whose speed drifts by a factor of two within minutes, its ratios move by tens of per cent between rounds.  This
script counts instead the instructions each variant's process executes, with valgrind's ``cachegrind`` tool
(``--cache-sim=no``: the instruction count only), for two run lengths: the difference between them is the cost
of the steps in between, the process's start, imports, deck and setup taken off.  ``ratio`` = the bare loop's
instructions per step over the variant's.  Instructions are not seconds: a division or a cache miss costs more
than an addition, so the count is a second, noise-free measure of where the work is, beside the timing, not a
replacement for it.

Variants (each from the same steady restart, as ``worker_overhead.py`` branches it, in a process of its own):
the bare loop (the branch deck with the default measurements, one ``run``), the worker with every measurement at
the literal study's sampling and sums (``worker_overhead.EVERYTHING``, compiled, every 0.4 time units, sums every
half contact) and the same at the ``-fast`` preset's (:func:`worker_overhead.preset_cadences`).  Writes
``analysis/benchmarks/full/dem/instructions_<case>.{json,md}``; needs ``valgrind`` on the PATH.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from shearstudy import results

sys.path.insert(0, str(Path(__file__).resolve().parent))
from worker_overhead import (ALL_ON, EVERYTHING_LITERAL, FRESH_PROCESS, OUT, as_the_worker_runs, bare_here,  # noqa: E402
                             bench_scene, branch_arguments, branch_here, branch_words, cadence_words, preset_cadences,
                             variants)

LITERAL = "worker + everything, every 0.4 time units, sums every half contact"
VARIANTS = ("bare", LITERAL, ALL_ON)
#: each worker variant here is worker_overhead.py's row of that name (the same scene overrides)
OVERHEAD_ROW = {LITERAL: EVERYTHING_LITERAL, ALL_ON: ALL_ON}


def scene_of(variant: str, case: str, steps: int, dt_factor: float):
    """The benchmark scene of ``variant`` for a run of ``steps`` steps (0.4 time units between samples)."""
    base = bench_scene(case, steps, dt_factor, 0.4).with_values({"measure.blocks": 2})  # runs of a few samples
    if variant == "bare":
        return base
    return base.with_values(dict(variants(case, base.time.dt, "preset"))[OVERHEAD_ROW[variant]])


def run_one(variant: str, case: str, steps: int, dt_factor: float, restart: str, work: str) -> None:
    """One variant's run in this process (the process valgrind counts)."""
    sc = scene_of(variant, case, steps, dt_factor)
    if variant == "bare":
        bare_here(sc, Path(restart))
        return
    summary = branch_here(sc, Path(restart), Path(work))
    if summary.get("status") != "finished":
        raise SystemExit(f"{variant}: {summary.get('reason')}")


def child_command(variant: str, case: str, steps: int, dt_factor: float, restart: Path, work: str) -> list[str]:
    """The command of a fresh process that runs ``variant`` for ``steps`` steps and nothing else (:func:`run_one`),
    for a tool to wrap (valgrind here, perf in where_time_goes.py)."""
    return [sys.executable, str(Path(__file__).resolve()), "--one", str(VARIANTS.index(variant)), "--case", case,
            "--steps", str(steps), "--dt-factor", str(dt_factor), "--restart", str(restart), "--work", work]


def counted(variant: str, case: str, steps: int, dt_factor: float, restart: Path) -> int:
    """Instructions executed by a fresh process running ``variant`` for ``steps`` steps (cachegrind's I refs)."""
    with tempfile.TemporaryDirectory(prefix="shearstudy-instructions-") as tmp:
        cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", f"--cachegrind-out-file={tmp}/cg.out",
               *child_command(variant, case, steps, dt_factor, restart, f"{tmp}/run")]
        # Python's own allocator confuses valgrind (its collector then crashes the process): plain malloc instead
        out = subprocess.run(cmd, capture_output=True, text=True, env={**as_the_worker_runs(), "PYTHONMALLOC": "malloc"})
        if out.returncode:
            raise SystemExit(f"{variant} at {steps} steps failed:\n{out.stderr[-2000:]}")
        m = re.search(r"I\s+refs:\s+([\d,]+)", out.stderr)
        if not m:
            raise SystemExit(f"{variant}: no instruction count in valgrind's output:\n{out.stderr[-1000:]}")
        return int(m.group(1).replace(",", ""))


def measure(case: str, restart: Path, lengths: tuple[int, int], dt_factor: float) -> dict:
    jobs = [(v, n) for v in VARIANTS for n in lengths]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:  # each job is its own process
        counts = dict(zip(jobs, pool.map(lambda j: counted(j[0], case, j[1], dt_factor, restart), jobs)))
    short, long = lengths
    per_step = {v: (counts[(v, long)] - counts[(v, short)]) / (long - short) for v in VARIANTS}
    rows = [{"variant": v, "instructions": {str(n): counts[(v, n)] for n in lengths},
             "per_step": per_step[v], "ratio_to_bare": per_step["bare"] / per_step[v]} for v in VARIANTS]
    base = bench_scene(case, long, dt_factor, 0.4)
    return {"case": case, "restart": str(restart), "lengths": list(lengths), "dt": base.time.dt,
            "preset_cadences": preset_cadences(case, base.time.dt), "rows": rows,
            "ratio_all_on": per_step["bare"] / per_step[ALL_ON]}


def markdown(res: dict) -> str:
    short, long = res["lengths"]
    pc = res["preset_cadences"]
    lines = ["# Worker against the bare LAMMPS loop, in instructions (generated by instructions.py)", "",
             f"{branch_words(res)}  Instructions counted by valgrind (cachegrind, no cache simulation) for "
             f"runs of {short} and {long} steps, each {FRESH_PROCESS}; per step = the difference over the "
             f"{long - short} steps between, so the start and setup are taken off.  The fast preset "
             f"{cadence_words(pc)}.", "",
             "| variant | instructions per step | bare / variant |", "|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['variant']} | {r['per_step']:.3g} | {r['ratio_to_bare']:.1%} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/instructions.py")
    branch_arguments(ap)
    ap.add_argument("--steps", default="5000,10000",
                    help="the two run lengths, each at least two of every design's sampling intervals")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)  # the counted process itself
    ap.add_argument("--work", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    lengths = tuple(int(x) for x in a.steps.split(","))
    if a.one is not None:
        run_one(VARIANTS[a.one], a.case, lengths[0], a.dt_factor, str(a.restart), a.work)
        return 0
    if shutil.which("valgrind") is None:
        raise SystemExit("instructions.py needs valgrind on the PATH (Debian: apt install valgrind)")
    if len(lengths) != 2 or not 0 < lengths[0] < lengths[1]:
        raise SystemExit(f"--steps {a.steps}: two run lengths, the shorter first")
    res = measure(a.case, a.restart.resolve(), lengths, a.dt_factor)
    res["made_by"] = results.made_by("analysis/benchmarks/instructions.py", argv)
    print(results.write(a.out / f"instructions_{a.case}", res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
