"""``shearstudy study [--quick] --out DIR [--preset fast [--seeds N] [--warm states]] [--runs RUNS] [--dem all|usweep|none] [--json]``."""

from __future__ import annotations

import json
import sys


def register(sub) -> None:
    from shearstudy.cli import positive_int
    from shearstudy.states import WARM_STARTS

    p = sub.add_parser("study", help="run the paper's study (DEM ensembles, theory, hydro, figures) into a folder",
                       description="DEM ensembles of both cases run to their steady state (or reused), the steady "
                                   "state in both frames, local measurements, steady theory and FiPy "
                                   "hydrodynamics with every closure, the U sweep, figures and the results table, "
                                   "written to --out.")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="study folder (results.json, table.md, profiles/, figures/ ...); must be new, empty or a study")
    p.add_argument("--quick", action="store_true",
                   help="reduced study: N = 300, Δ = 30σ, t ≤ 30, 2 seeds per case (about a minute)")
    p.add_argument("--preset", default="", metavar="NAME",
                   help="run the shipped preset scenes paper-<case>-NAME instead of the literal ones "
                        "('fast': the time step chosen by the time-step benchmark, 2000 time units of steady state "
                        "per case; 'full': the paper's time step, 4 seeds per case)")
    p.add_argument("--seeds", type=positive_int, metavar="N",
                   help="with --preset: N seeds per case, each averaging 1000 time units after its own steady onset "
                        "(default: the preset's design; fast: 2000 time units per case, in 1 rotational and 2 "
                        "nonrotational seeds from cold starts or 4 seeds of each from warm ones; full: 4 seeds per "
                        "case)")
    p.add_argument("--warm", choices=WARM_STARTS, default="none",
                   help="with --preset: 'states' starts seed k of each case from the shipped steady configuration "
                        "paper-<case>-seed<k> with fresh velocity fluctuations (initial.state), so no transient is "
                        "run; 'none' (default): the paper's cold start")
    p.add_argument("--runs", metavar="DIR", help="folder of the DEM run folders (default OUT/runs); finished runs "
                                                 "in it are reused, interrupted ones resumed")
    p.add_argument("--dem", choices=("all", "usweep", "none"), default="all",
                   help="what DEM to run: all (default), only the U sweep (analyse an ensemble produced elsewhere), "
                        "none")
    p.add_argument("--sensitivity", metavar="DIR",
                   help="also include committed sensitivity-study results from DIR (analysis/sensitivity in the "
                        "repository); the report labels them as reference results, not this study's")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy.study.pipeline import run_study

    log = (lambda m: print(m, file=sys.stderr, flush=True)) if args.json else (lambda m: print(m, flush=True))
    res = run_study(args.out, quick=args.quick, runs=args.runs, dem_runs=args.dem, sensitivity=args.sensitivity,
                    log=log, preset=args.preset, progress=not args.no_progress, seeds=args.seeds, warm=args.warm)
    if args.json:
        print(json.dumps(res))
    else:
        print(f"study written to {args.out} in {res['timings']['total_s']:.0f} s; table: {args.out}/table.md")
    return 0
