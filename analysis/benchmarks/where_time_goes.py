"""Where the worker's time goes, function by function, against the bare LAMMPS loop, corrected for the machine's drift.

    python analysis/benchmarks/where_time_goes.py --restart RUN/restart.STEP --case rotational \\
        [--steps 20000,100000] [--dt-factor 2] [--frequency 999] [--repeats 3]

``worker_overhead.py`` times whole runs in wall seconds; this machine's speed drifts by up to a factor of two
within minutes, and its rounds scatter by tens of per cent.  ``instructions.py`` counts instructions, which the
drift does not move but which are not seconds.  This script samples where each process spends its CPU time
(Linux ``perf record``, the ``cpu-clock`` event, ``--frequency`` samples a second) and measures that time in a
unit the drift cancels from: the yardstick, the per-step fixes both variants run identically (``YARDSTICK``:
the integrator, the walls' motion, the 2D constraint; no measurement touches them).

Each variant (the bare loop and the worker with every measurement at the ``-fast`` preset's cadences, as
``instructions.py`` runs them, each from the same steady restart in a fresh process) runs twice, for the two
lengths of ``--steps``.  A run's samples are divided by its own yardstick samples per step, so the run's speed
drops out (assumed constant within the run, 5-20 s), and the difference between the two lengths takes off the
process's start, imports and setup.  ``--repeats`` rounds of it give the ratio's spread.  What is left is each function's time per step in yardsticks; the
yardstick functions sum to exactly 1 in both variants.  ``ratio_all_on`` = the bare loop's total per step over
the worker's; ``ratio_raw`` the same from uncorrected samples.  Writes
``analysis/benchmarks/full/dem/where_time_goes_<case>.{json,md}``; needs ``perf`` on the PATH and permission to
sample one's own processes (``kernel.perf_event_paranoid`` ≤ 2).
"""

from __future__ import annotations

import argparse
import math
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from shearstudy import results

sys.path.insert(0, str(Path(__file__).resolve().parent))
from instructions import child_command  # noqa: E402
from worker_overhead import (ALL_ON, FRESH_PROCESS, OUT, as_the_worker_runs, bench_scene, branch_arguments,  # noqa: E402
                             branch_words, cadence_words, preset_cadences)

VARIANTS = ("bare", ALL_ON)
#: per-step fixes that do the same work in both variants (functions of liblammps.so): the time unit
YARDSTICK = ("LAMMPS_NS::FixNVESphere::initial_integrate", "LAMMPS_NS::FixNVESphere::final_integrate",
             "LAMMPS_NS::FixMove::initial_integrate", "LAMMPS_NS::FixMove::final_integrate",
             "LAMMPS_NS::FixEnforce2D::post_force")
#: the rows of the table: the functions costing at least this fraction of the bare loop's step in either variant
SHOWN = 0.005


def sampled(variant: str, case: str, steps: int, dt_factor: float, restart: Path, frequency: int) -> dict:
    """Samples per function (``"library: symbol"``) of a fresh process running ``variant`` for ``steps`` steps."""
    with tempfile.TemporaryDirectory(prefix="shearstudy-perf-") as tmp:
        data = f"{tmp}/perf.data"
        cmd = ["perf", "record", "-e", "cpu-clock", "-F", str(frequency), "-o", data, "--",
               *child_command(variant, case, steps, dt_factor, restart, f"{tmp}/run")]
        out = subprocess.run(cmd, capture_output=True, text=True, env=as_the_worker_runs())
        if out.returncode:
            raise SystemExit(f"{variant} at {steps} steps failed under perf:\n{out.stderr[-2000:]}")
        rep = subprocess.run(["perf", "report", "-i", data, "--stdio", "-n", "--sort", "dso,symbol"],
                             capture_output=True, text=True, check=True).stdout
    counts: dict[str, int] = {}
    for line in rep.splitlines():
        m = re.match(r"\s*[\d.]+%\s+(\d+)\s+(\S+)\s+\[[.k]\]\s+(.+?)(\s+-)*\s*$", line)
        if m:
            key = f"{m.group(2)}: {m.group(3)}"  # (perf may end a line with empty source columns, "-  -")
            counts[key] = counts.get(key, 0) + int(m.group(1))
    if not counts:
        raise SystemExit(f"{variant}: perf report gave no samples:\n{rep[-1000:]}")
    return counts


def yardstick(counts: dict) -> int:
    return sum(n for k, n in counts.items() if k.split(": ", 1)[-1] in YARDSTICK)


def per_step(short: dict, long: dict, lengths: tuple[int, int], corrected: bool) -> dict:
    """Each function's samples per step between the two runs, in yardsticks (``corrected``) or raw samples."""
    (n0, n1), keys = lengths, set(short) | set(long)
    k0 = yardstick(short) / n0 if corrected else 1.0
    k1 = yardstick(long) / n1 if corrected else 1.0
    return {k: (long.get(k, 0) / k1 - short.get(k, 0) / k0) / (n1 - n0) for k in keys}


def _mean(dicts: list[dict]) -> dict:
    keys = set().union(*dicts)
    return {k: sum(d.get(k, 0.0) for d in dicts) / len(dicts) for k in keys}


def measure(case: str, restart: Path, lengths: tuple[int, int], dt_factor: float, frequency: int,
            repeats: int = 3) -> dict:
    """Every variant at both lengths, ``repeats`` rounds A B A B; each round's per-step costs (module docstring),
    their mean over rounds in the table and the ratio's spread over rounds beside it."""
    rounds = []
    for _ in range(repeats):
        raw = {v: [sampled(v, case, n, dt_factor, restart, frequency) for n in lengths] for v in VARIANTS}
        rounds.append({"raw": raw, "cost": {v: per_step(*raw[v], lengths, True) for v in VARIANTS},
                       "plain": {v: per_step(*raw[v], lengths, False) for v in VARIANTS}})
    ratios = [sum(r["cost"]["bare"].values()) / sum(r["cost"][ALL_ON].values()) for r in rounds]
    raw_ratios = [sum(r["plain"]["bare"].values()) / sum(r["plain"][ALL_ON].values()) for r in rounds]
    cost = {v: _mean([r["cost"][v] for r in rounds]) for v in VARIANTS}
    bare_total = sum(cost["bare"].values())
    keys = sorted(set(cost["bare"]) | set(cost[ALL_ON]), key=lambda k: -max(cost["bare"].get(k, 0.0), cost[ALL_ON].get(k, 0.0)))
    rows = [{"function": k, "bare": cost["bare"].get(k, 0.0) / bare_total, "all_on": cost[ALL_ON].get(k, 0.0) / bare_total}
            for k in keys if max(cost["bare"].get(k, 0.0), cost[ALL_ON].get(k, 0.0)) >= SHOWN * bare_total]
    libraries = {}
    for v in VARIANTS:
        for k, c in cost[v].items():
            lib = libraries.setdefault(k.split(": ", 1)[0], {w: 0.0 for w in VARIANTS})
            lib[v] += c / bare_total
    base = bench_scene(case, lengths[1], dt_factor, 0.4)
    return {"case": case, "restart": str(restart), "lengths": list(lengths), "dt": base.time.dt, "frequency": frequency,
            "preset_cadences": preset_cadences(case, base.time.dt), "yardstick": list(YARDSTICK),
            "repeats": repeats, "samples": [{v: [sum(c.values()) for c in r["raw"][v]] for v in VARIANTS} for r in rounds],
            "yardstick_share_of_bare": 1.0 / bare_total, "rows": rows,
            "libraries": dict(sorted(libraries.items(), key=lambda kv: -max(kv[1].values()))),
            "ratio_all_on": bare_total / sum(cost[ALL_ON].values()), "ratio_rounds": ratios,
            "ratio_all_on_err": statistics.stdev(ratios) / math.sqrt(repeats) if repeats > 1 else None,
            "ratio_raw_rounds": raw_ratios}


def markdown(res: dict) -> str:
    short, long = res["lengths"]
    pc = res["preset_cadences"]
    lines = ["# Where the worker's time goes (generated by where_time_goes.py)", "",
             f"{branch_words(res)}  CPU time sampled by `perf record` (cpu-clock, {res['frequency']} Hz) in runs of "
             f"{short} and {long} steps, each {FRESH_PROCESS}; each run's samples divided by its own samples per "
             f"step in the yardstick functions (the integrator, the walls' motion and the 2D constraint, the same work "
             f"in both variants), so the machine's speed drops out; per step = the difference between the two "
             f"lengths.  The worker {cadence_words(pc)}, as the fast preset does.  The yardstick is {res['yardstick_share_of_bare']:.0%} of the bare loop's step.", "",
             "Each function's time per step as a share of the bare loop's whole step (functions of at least "
             f"{SHOWN:.1%} in either variant):", "",
             "| function | bare loop | worker, every measurement | difference |", "|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| `{r['function']}` | {r['bare']:.1%} | {r['all_on']:.1%} | {r['all_on'] - r['bare']:+.1%} |")
    lines += ["", "| library | bare loop | worker, every measurement |", "|---|---|---|"]
    for lib, v in res["libraries"].items():
        if max(v.values()) >= SHOWN:
            lines.append(f"| {lib} | {v['bare']:.1%} | {v[ALL_ON]:.1%} |")
    err = res.get("ratio_all_on_err")
    lines += ["", f"ratio_all_on (the bare loop's time per step over the worker's, drift taken out, from the mean "
              f"costs of {res['repeats']} rounds) = {res['ratio_all_on']:.1%}"
              + (f" ± {err:.1%} (the rounds' standard error)" if err is not None else "")
              + "; per round " + ", ".join(f"{x:.1%}" for x in res["ratio_rounds"])
              + "; from the uncorrected samples " + ", ".join(f"{x:.1%}" for x in res["ratio_raw_rounds"]) + "."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/where_time_goes.py")
    branch_arguments(ap)
    ap.add_argument("--steps", default="20000,100000", help="the two run lengths, the shorter first")
    ap.add_argument("--frequency", type=int, default=999, help="perf samples per second of CPU time")
    ap.add_argument("--repeats", type=int, default=3, help="rounds of every variant at both lengths")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    lengths = tuple(int(x) for x in a.steps.split(","))
    if len(lengths) != 2 or not 0 < lengths[0] < lengths[1]:
        raise SystemExit(f"--steps {a.steps}: two run lengths, the shorter first")
    if shutil.which("perf") is None:
        raise SystemExit("where_time_goes.py needs perf on the PATH (Debian: apt install linux-perf)")
    res = measure(a.case, a.restart.resolve(), lengths, a.dt_factor, a.frequency, a.repeats)
    res["made_by"] = results.made_by("analysis/benchmarks/where_time_goes.py", argv)
    print(results.write(a.out / f"where_time_goes_{a.case}", res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
