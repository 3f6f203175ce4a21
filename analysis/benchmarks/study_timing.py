"""The full study from scratch, timed: wall time per stage against the error of its steady profiles.

    python analysis/benchmarks/study_timing.py run --shearstudy /path/to/venv/bin/shearstudy --out STUDY [--preset fast]
        [--warm states] [--reference analysis/study]
    python analysis/benchmarks/study_timing.py table [--literal-runs OLD_RUNS]
    python analysis/benchmarks/study_timing.py compare --study STUDY --reference REF --tag TAG

``run`` runs ``shearstudy study [--preset P] --out STUDY`` and ``shearstudy report`` with the given (installed)
command, from an empty folder, and writes ``analysis/benchmarks/full/study/timing.json`` (``timing-full.json``
for ``--preset full``, :func:`outputs`): the stages' wall
times (the study's own ``timings``), the cores, δt, seeds, t_steady and the RMS error of the steady profiles
per case, and the machine's load before and after; with ``--reference`` also ``verdicts_match`` and ``verdicts_consistent``
(:func:`shearstudy.study.verdicts.match` against that study) and ``verdicts.{json,md}``.  ``table`` adds the literal settings for comparison (from
the run folders of a literal study, ``--literal-runs``: their own wall times and steady-profile errors) and
writes ``timing.md`` and ``timing.png``.  ``compare`` judges two finished studies against each other the same way
and writes ``verdicts-TAG.{json,md}``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "full" / "study"


def outputs(preset: str) -> str:
    """The stem suffix of a design's files under ``OUT``: "" for the fast preset (``timing.json``), "-full" for
    ``--preset full`` (``timing-full.json``, ``verdicts-full.md``)."""
    return "" if preset == "fast" else f"-{preset or 'literal'}"


def is_warm(timing: dict) -> bool:
    """Whether a timing's study started its seeds warm (``--warm`` other than none)."""
    return timing.get("warm") not in (None, "none")


def profile_error(path: Path) -> dict:
    """RMS over the slabs of the standard errors of ν, θ and u_x in a one-window steady profile file."""
    from shearstudy.profiles import Profiles

    p = Profiles.load(path)
    return {k: float(np.sqrt(np.nanmean(np.square(getattr(p, k + "_err")[0])))) for k in ("nu", "theta", "ux")}


def run(args) -> int:
    out = Path(args.out).resolve()
    if out.exists() and any(out.iterdir()) and not args.earlier_s:
        raise SystemExit(f"{out} is not empty: the benchmark times a study from scratch (or give --earlier-s, "
                         "the wall time of an interrupted first session of the same study, to resume it)")
    cmd = [args.shearstudy, "study", "--out", str(out), "--no-progress"] + (["--preset", args.preset] if args.preset else []) \
        + (["--warm", args.warm] if args.warm != "none" else [])
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    study_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    subprocess.run([args.shearstudy, "report", "--from", str(out), "--out", str(out / "report.html")], check=True)
    report_s = time.perf_counter() - t1
    load_after = os.getloadavg()
    res = json.loads((out / "results.json").read_text())
    tm = res.get("timings", {})
    cases = res.get("cases", {})
    from shearstudy import scene as scene_mod

    scenes = res["config"]["scenes"]
    earlier = float(args.earlier_s or 0.0)
    t_steady = {c: (cases.get(c, {}).get("steady") or {}).get("t_steady_seeds") for c in scenes}
    timing = {
        "total_s": earlier + study_s + report_s, "dem_s": earlier + (tm.get("dem_s") or 0.0),
        "analysis_s": tm.get("analysis_s"), "sessions": ([{"wall_s": earlier, "note": args.earlier_note}]
                                                          if earlier else []) + [{"wall_s": study_s + report_s}],
        "report_s": report_s, "study_s": study_s, "figures_s": tm.get("figures_s"), "stages": tm,
        "cores": tm.get("cores"), "preset": args.preset,
        "dt": {c: scene_mod.shipped(n).time.dt for c, n in scenes.items()},
        "seeds": {c: len(cases.get(c, {}).get("seeds", [])) or None for c in scenes},
        "t_steady": t_steady,
        "steady_profile_err": {c: profile_error(out / "profiles" / f"{c}-steady.npz")
                               for c in scenes if (out / "profiles" / f"{c}-steady.npz").exists()},
        "load_before": load_before, "load_after": load_after, "command": cmd,
        "study_folder": str(out), "version": res.get("provenance", {}).get("shearstudy_version"), "warm": args.warm,
        "t_steady_cold" if args.warm == "none" else "t_steady_warm": t_steady}
    OUT.mkdir(parents=True, exist_ok=True)
    suffix = f"-{args.tag}" if args.tag else outputs(args.preset)  # the names of this timing's files
    if args.reference:  # does it say what the reference study says (every steady verdict, every ratio)?
        ref = json.loads((Path(args.reference) / "results.json").read_text())
        m = write_verdicts(res, ref, suffix, "study_timing.py run")
        timing.update(verdicts_match=m["verdicts_match"], verdicts_consistent=m.get("verdicts_consistent"),
                      state_match=m.get("state_match"), verdicts_ratio_groups=m.get("ratio_groups"))
        if args.warm != "none":  # the onsets the warm seeds spared: the reference's cold seeds'
            timing["t_steady_cold"] = {c: (ref["cases"].get(c, {}).get("steady") or {}).get("t_steady_seeds")
                                       for c in scenes}
        timing["verdicts_reference"] = str(args.reference)
    overhead = OUT.parent / "dem" / "worker_overhead.json"  # the worker with every preset measurement on
    if overhead.exists():
        timing["worker_all_on_ratio"] = json.loads(overhead.read_text()).get("ratio_all_on")
        timing["worker_all_on_ratio_from"] = str(overhead.relative_to(HERE.parents[1]))
    path = OUT / f"timing{suffix}.json"
    if path.exists():  # a cold reference recorded beside an earlier timing of this design is kept (``table``)
        earlier_cold = json.loads(path.read_text()).get("cold_reference")
        if earlier_cold:
            timing["cold_reference"] = earlier_cold
    path.write_text(json.dumps(timing, indent=1) + "\n")
    print(json.dumps(timing, indent=1))
    return 0


def write_verdicts(res: dict, ref: dict, tag: str, made_by: str) -> dict:
    """``verdicts{tag}.{json,md}`` under ``OUT``: the study ``res`` against ``ref`` (both ``results.json`` as
    dicts, :func:`shearstudy.study.verdicts.match`); returns the comparison."""
    from shearstudy.study import verdicts

    m = verdicts.match(res, ref)
    (OUT / f"verdicts{tag}.json").write_text(json.dumps(m, indent=1) + "\n")
    (OUT / f"verdicts{tag}.md").write_text(f"# This study against the reference (made by {made_by})\n\n"
                                         + verdicts.markdown(m, "this study", "reference"))
    return m


def compare(args) -> int:
    """Two finished studies' verdicts (``--study`` against ``--reference``), without running anything."""
    res, ref = (json.loads((Path(p) / "results.json").read_text()) for p in (args.study, args.reference))
    made_by = f"study_timing.py compare --study {args.study} --reference {args.reference} --tag {shlex.quote(args.tag)}"
    suffix = f"-{args.tag}" if args.tag else ""  # "" re-judges the fast study's own verdicts.{json,md}
    m = write_verdicts(res, ref, suffix, made_by)
    print(f"verdicts_match = {str(m['verdicts_match']).lower()}, verdicts_consistent = "
          f"{str(m['verdicts_consistent']).lower()}: {OUT / f'verdicts{suffix}.md'}")
    return 0


def literal_reference(runs: Path) -> dict:
    """Wall time and steady-profile error of a literal study, from its run folders (2 cores: the pool)."""
    from shearstudy.runfolder import RunFolder

    walls = {}
    for f in sorted(runs.glob("*-seed*")):
        s = RunFolder(f).summary() or {}
        case = f.name.rsplit("-seed", 1)[0]
        walls.setdefault(case, []).append(s.get("wall_s", math.nan))
    return {"dem_cpu_s": {c: float(np.nansum(v)) for c, v in walls.items()},
            "seeds": {c: len(v) for c, v in walls.items()}}


def _flags(timing: dict) -> str:
    """A timing's verdict flags against its reference, those it recorded."""
    return ", ".join(f"{k} = {str(timing[k]).lower()}" for k in ("verdicts_match", "verdicts_consistent") if k in timing)


#: the chosen design's study timed at other times, the same computation (``run --tag``): its file, what it was and
#: whether the code differed from the latest timing's, which ``timing.json`` holds (of the package as it is)
RETIMED = (("timing-first.json", "timed first, in a slow phase of the machine and before the changes the later timings "
                                 "name", True),
           ("timing-repeat.json", "timed again, straight after", True),
           ("timing-again.json", "timed a third time, with the plugin's slab lookup rid of its division", True),
           ("timing-virial.json", "timed a fourth time, with the per-atom virial tallied at the plugin's "
                                  "evaluations only", True),
           ("timing-saves.json", "timed a fifth time, with the measurements' window files written at checkpoints "
                                 "instead of at every window and the worker's lasting objects frozen for Python's "
                                 "collector", True))


def table(args) -> int:
    timing = json.loads((OUT / "timing.json").read_text())
    warm = f" --warm {timing['warm']}" if is_warm(timing) else ""
    rows = [("chosen" + (f" (--preset {timing['preset']}{warm})" if timing.get("preset") else ""), timing)]
    full_path = OUT / f"timing{outputs('full')}.json"
    full = json.loads(full_path.read_text()) if full_path.exists() else None
    if full:  # the full-precision design, timed the same way
        warm_full = f" --warm {full['warm']}" if is_warm(full) else ""
        rows.append((f"full precision (--preset full{warm_full})", full))
    earlier_path = OUT / "timing-sample04.json"  # the fast design before it sampled every 2 (make_presets.py)
    earlier = json.loads(earlier_path.read_text()) if earlier_path.exists() else None
    if earlier:
        rows.append(("the same, sampled every 0.4 and summed every half contact (timing-sample04.json)", earlier))
    lit_path = HERE.parents[0] / "study_t1000" / "results.json"
    lines = ["# The full study from scratch (generated by study_timing.py)", "",
             f"{timing['cores']} cores; load before {timing['load_before'][0]:.2f}, after {timing['load_after'][0]:.2f}.",
             "", "| settings | total s | DEM s | analysis s (per case) | report s | δt | seeds | t_steady | "
                 "steady-profile RMS error (ν, θ, u_x) |", "|---|---|---|---|---|---|---|---|---|"]
    for label, t in rows:
        err = "; ".join(f"{c}: " + ", ".join(f"{v:.4f}" for v in e.values()) for c, e in t["steady_profile_err"].items())
        an = ", ".join(f"{c} {v:.0f}" for c, v in (t.get("analysis_s") or {}).items())
        lines.append(f"| {label} | {t['total_s']:.0f} | {t['dem_s']:.0f} | {an} | {t['report_s']:.0f} | "
                     f"{', '.join(f'{c} {v:g}' for c, v in t['dt'].items())} | "
                     f"{', '.join(f'{c} {v}' for c, v in t['seeds'].items())} | "
                     f"{', '.join(f'{c} {v}' for c, v in t['t_steady'].items())} | {err} |")
    single = [f"{label}: {c}" for label, t in rows for c, n in (t.get("seeds") or {}).items() if n == 1]
    if single:  # one seed's error is its block error: it leaves out the band's slow modes (analysis/warm/long_stretches.md)
        lines += ["", "The steady-profile errors are the seed-to-seed standard errors of the seed mean, except with one "
                  "seed (" + "; ".join(single) + "), whose error is that seed's block error: it leaves out the band's "
                  "slow changes over thousands of time units, which the seeds' spread holds."]
    for label, t in rows:
        if len(t.get("sessions") or []) > 1:
            lines += ["", f"{label}: the total is summed over {len(t['sessions'])} sessions of the same study "
                      "(" + ", ".join(f"{x['wall_s']:.0f} s" for x in t["sessions"]) + "): "
                      f"{t['sessions'][0].get('note') or ''}."]
    lines += ["", f"The chosen row is the latest timing (timing.json), of shearstudy {timing.get('version')} as it is "
              "now; the same computation timed at other times and after other changes follows below."]
    cold = timing.get("cold_reference")
    if cold:
        lines += ["", f"Beside it, {cold['what']}: {cold['total_s']:.0f} s in all, t_steady "
                  + ", ".join(f"{c} {v}" for c, v in cold["t_steady"].items()) + "."]
    if timing.get("verdicts_reference"):
        lines += ["", f"Against the study in {timing['verdicts_reference']}: {_flags(timing)} (verdicts.md)."]
    ref = None
    if lit_path.exists():  # the committed literal study (4-5 seeds to t = 1000, not the real steady state)
        lit = json.loads(lit_path.read_text())
        ref = {c: profile_error(HERE.parents[0] / "study_t1000" / "profiles" / f"{c}-steady.npz") for c in lit["cases"]}
        lines += ["", "Committed literal study (analysis/study_t1000: seeds to t = 1000, averaged from its older "
                      "profile criterion; not the real steady state): steady-profile RMS error " +
                  "; ".join(f"{c}: " + ", ".join(f"{v:.4f}" for v in e.values()) for c, e in ref.items()) + "."]
        if args.literal_runs:
            lr = literal_reference(Path(args.literal_runs))
            lines.append(f"Its DEM: {lr['seeds']} seeds, CPU seconds per case {lr['dem_cpu_s']} "
                         f"(≈ {sum(lr['dem_cpu_s'].values()) / 2:.0f} s of wall time on 2 cores).")
            timing["literal_reference"] = {**lr, "steady_profile_err": ref}
    retimed = [(json.loads((OUT / name).read_text()), what, name, changed) for name, what, changed in RETIMED
               if (OUT / name).exists()]
    for repeat, what, name, changed in retimed:  # the same study timed again (study_timing.py run --tag repeat, --tag again)
        lines += ["", f"The same study {what} ({name}): {repeat['total_s']:.0f} s in all, {repeat['dem_s']:.0f} s "
                  f"of DEM, onsets {repeat['t_steady']}; load before {repeat['load_before'][0]:.2f}, after "
                  f"{repeat['load_after'][0]:.2f}" + (".  Its steady-profile errors equal the chosen row's to the last "
                  "digit: the same computation, so what differs is the machine's speed"
                  + (" and the code changes since" if changed else "") + "."
                  if repeat.get("steady_profile_err") == timing.get("steady_profile_err") else ".")
                  + (f"  Against the study in {repeat['verdicts_reference']}: {_flags(repeat)} "
                     f"(verdicts{name[len('timing'):-len('.json')]}.md)." if repeat.get("verdicts_reference") else "")]
    earlier_repeat = OUT / "timing-sample04-repeat.json"
    if earlier and earlier_repeat.exists():
        rep = json.loads(earlier_repeat.read_text())
        lines += ["", f"The design sampled every 0.4, timed again (timing-sample04-repeat.json): {rep['total_s']:.0f} s in "
                  f"all, {rep['dem_s']:.0f} s of DEM."]
    if full and full.get("verdicts_reference"):
        lines += ["", f"The full-precision design against the study in {full['verdicts_reference']}: verdicts_match = "
                  f"{str(full.get('verdicts_match')).lower()} (verdicts{outputs('full')}.md)."]
    (OUT / "timing.md").write_text("\n".join(lines) + "\n")
    _plot(timing, ref, OUT / "timing.png", full, earlier, retimed)
    print("\n".join(lines))
    return 0


def _plot(timing: dict, ref: dict | None, path: Path, full: dict | None = None, earlier: dict | None = None,
          retimed: list | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.6, 4.2))
    warm = " (warm starts)" if is_warm(timing) else ""
    cold = timing.get("cold_reference") or {}
    for case, mk in (("rotational", "s"), ("nonrotational", "o")):
        e = timing["steady_profile_err"].get(case)
        if e:
            ax.plot(timing["total_s"] / 60, e["nu"], mk, color="C0", label=f"chosen settings{warm}, latest timing: {case}")
        f = ((full or {}).get("steady_profile_err") or {}).get(case)
        if f:
            fw = " (warm starts)" if is_warm(full) else ""
            ax.plot(full["total_s"] / 60, f["nu"], mk, color="C3", label=f"full precision{fw}: {case}")
        for k, (repeat, what, _, _) in enumerate(retimed or []):
            r = (repeat.get("steady_profile_err") or {}).get(case)
            if r:
                ax.plot(repeat["total_s"] / 60, r["nu"], mk, color="C0", mfc="none", ms=6 + 3 * k,
                        label=f"chosen settings, {what.split(',')[0]}: {case}")
        g = ((earlier or {}).get("steady_profile_err") or {}).get(case)
        if g:
            ax.plot(earlier["total_s"] / 60, g["nu"], mk, color="C4", mfc="none",
                    label=f"the same, sampled every 0.4: {case}")
        c = (cold.get("steady_profile_err") or {}).get(case)
        if c:
            ax.plot(cold["total_s"] / 60, c["nu"], mk, color="C2", label=f"cold starts, 1 + 2 seeds: {case}")
        lit = (timing.get("literal_reference") or {})
        if ref and case in ref and lit.get("dem_cpu_s"):
            ax.plot(sum(lit["dem_cpu_s"].values()) / 2 / 60, ref[case]["nu"], mk, color="C1",
                    label=f"literal study to t = 1000: {case}")
    ax.axvline(20, color="k", lw=0.8, ls="--")
    if cold:
        from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

        ax.set_xscale("log")
        ax.xaxis.set_major_locator(FixedLocator([10, 15, 20, 30, 60, 120]))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("wall time from scratch on 2 cores [min]")
    ax.set_ylabel("RMS standard error of the steady ν profile [1]")
    ax.set_title("The full study: time against steady-profile error", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the axes: no point hidden
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/study_timing.py")
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run")
    r.add_argument("--shearstudy", default="shearstudy", help="the installed shearstudy command")
    r.add_argument("--out", required=True)
    r.add_argument("--preset", default="fast")
    r.add_argument("--earlier-s", type=float, default=0.0,
                   help="wall seconds of an earlier, interrupted session of this study (its DEM resumes)")
    r.add_argument("--earlier-note", default="", help="why the earlier session was interrupted")
    r.add_argument("--warm", default="none", choices=("none", "states"), help="the study's --warm")
    r.add_argument("--reference", help="a committed study folder (analysis/study) whose verdicts this one must match")
    r.add_argument("--tag", default="", help="write timing-TAG... and verdicts-TAG... instead of the design's own "
                                             "names (a repeat timing of the same design)")
    t = sub.add_parser("table")
    t.add_argument("--literal-runs", help="run folders of a literal study (their wall times)")
    c = sub.add_parser("compare")
    c.add_argument("--study", required=True, help="a finished study folder (its results.json)")
    c.add_argument("--reference", required=True, help="the study folder it must agree with")
    c.add_argument("--tag", required=True, help="names the output: verdicts-TAG.{json,md} ('' for verdicts.{json,md})")
    a = ap.parse_args(argv)
    return {"run": run, "table": table, "compare": compare}[a.what](a)


if __name__ == "__main__":
    sys.exit(main())
