"""``shearstudy bench [--quick] [--out DIR] [--only PART ...] [--keep-work]``."""

from __future__ import annotations


def register(sub) -> None:
    from ..bench import PARTS  # light: the suite itself is imported only when the command runs

    p = sub.add_parser("bench", help="run the benchmark suite (run time against error, stress tests, parallel speed)",
                       description="Run the benchmarks and write their tables as JSON and Markdown, with Pareto "
                                   "plots. Benchmarks measure; they never fail on a wall-clock number.")
    p.add_argument("--quick", action="store_true", help="the short CI form (small N, short runs, coarse meshes)")
    p.add_argument("--out", default=None, help="output folder (default: analysis/benchmarks/quick or .../full)")
    p.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS), metavar="PART",
                   help=f"run only these parts ({', '.join(PARTS)})")
    p.add_argument("--keep-work", action="store_true", help="keep the run folders under OUT/work")
    p.set_defaults(func=main)


def main(args) -> int:
    import time

    from ..bench.suite import run_suite

    out = args.out or f"analysis/benchmarks/{'quick' if args.quick else 'full'}"
    t0 = time.perf_counter()
    run_suite(out, quick=args.quick, parts=tuple(args.only), keep_work=args.keep_work)
    print(f"bench: tables in {out}/bench.md and {out}/bench.json ({time.perf_counter() - t0:.0f} s)")
    return 0
