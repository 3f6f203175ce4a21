"""Run the benchmark suite and write its tables: ``python analysis/benchmarks/run.py [--quick] [--out DIR]``.

The suite (``analysis/benchmarks/bench/``) measures run time against error, stability stress tests and
parallel speed with the installed ``shearstudy``; it never fails on a wall-clock number.  Tables go to
``analysis/benchmarks/quick`` or ``analysis/benchmarks/full`` (JSON, Markdown, Pareto plots), each
recording the machine, its load, the command and the package version.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench import PARTS  # noqa: E402


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/run.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the short CI form (small N, short runs, coarse meshes)")
    ap.add_argument("--out", default=None, help="output folder (default: analysis/benchmarks/quick or .../full)")
    ap.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS), metavar="PART",
                    help=f"run only these parts ({', '.join(PARTS)})")
    ap.add_argument("--keep-work", action="store_true", help="keep the run folders under OUT/work")
    return ap


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    from bench.suite import run_suite

    out = Path(a.out) if a.out else HERE / ("quick" if a.quick else "full")
    t0 = time.perf_counter()
    run_suite(out, quick=a.quick, parts=tuple(a.only), keep_work=a.keep_work)
    print(f"bench: tables in {out}/bench.md and {out}/bench.json ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
