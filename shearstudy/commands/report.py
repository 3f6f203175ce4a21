"""``shearstudy report --from DIR --out REPORT.html``: execute the shipped report notebook on a study folder, headless."""

from __future__ import annotations

import sys


def register(sub) -> None:
    from shearstudy.cli import positive_int

    p = sub.add_parser("report", help="execute the report notebook on a study folder into one offline HTML page",
                       description="Runs the shipped report notebook (shearstudy/data/report.ipynb) headless "
                                   "(nbclient, a kernel of this environment) on the cached results of "
                                   "`shearstudy study` and writes one self-contained HTML page: figures embedded, "
                                   "no network request, code folded, a table of contents. Progress (cells "
                                   "executed) goes to stderr.")
    p.add_argument("--from", dest="study", required=True, metavar="STUDY_DIR",
                   help="study folder written by `shearstudy study --out STUDY_DIR` (not a run folder)")
    p.add_argument("--out", required=True, metavar="REPORT.html", help="HTML file to write")
    p.add_argument("--band2d", metavar="DIR",
                   help="also show the committed band-undulation results in DIR (analysis/band2d in the repository: "
                        "the DEM box-length series, the 2D continuum and its linear stability); the report labels "
                        "them as reference results, not this study's")
    p.add_argument("--notebook", help="notebook to execute (default: the shipped shearstudy/data/report.ipynb)")
    p.add_argument("--timeout", type=positive_int, default=900, help="seconds allowed per cell (default 900)")
    p.add_argument("--keep-notebook", action="store_true", help="also write the executed notebook beside the HTML")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=main)


def _progress():
    tty = sys.stderr.isatty()

    def show(done: int, total: int, title: str) -> None:
        line = f"report: cell {done}/{total} executed ({title})"
        if tty:
            sys.stderr.write("\r\033[K" + line[:150] + ("\n" if done == total else ""))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    return show


def main(args) -> int:
    from shearstudy.report import NOTEBOOK, check_band2d_dir, check_study_dir, render

    check_study_dir(args.study)  # before the kernel starts: a wrong folder fails at once
    if args.band2d is not None:
        check_band2d_dir(args.band2d)
    r = render(args.study, args.out, notebook=args.notebook or NOTEBOOK, timeout=args.timeout,
               keep_notebook=args.keep_notebook, progress=None if args.quiet else _progress(), band2d_dir=args.band2d)
    print(f"report written to {r['html']} in {r['seconds']:.0f} s ({r['cells']} cells, kernel {r['kernel']})")
    return 0
