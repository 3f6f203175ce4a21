"""Does a start from a steady configuration begin in the steady state?  The trends its first stretches show.

    python analysis/warm/relaxation.py RUN_DIR [RUN_DIR ...] [--blocks 6] [--out analysis/warm/relaxation]

Each RUN_DIR started from a steady configuration (``initial.state``: the disks where a steady run left them,
each 1σ slab's velocity fluctuations handed out anew).  The run's own criterion (``shearstudy.dem.steadiness``)
is applied to it, and for the stretches starting at each of its first ``--blocks`` blocks the change of every
order parameter over the stretch (the criterion's test (b): change and its error, in the units of the order
parameter) is listed with the blocks' energy test and profile χ².  A state that begins in the steady state shows
no trend beyond its errors from the first block on; one that relaxes shows trends that shrink block by block.
Writes ``OUT.json`` (every number, the command and the package version) and ``OUT.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shearstudy import results
from shearstudy.dem import steadiness
from shearstudy.runfolder import RunFolder


def stretches(path: Path, blocks: int) -> dict:
    folder = RunFolder(path)
    scene = folder.scene()
    v = steadiness.of_run(folder, scene)
    rows = []
    for b in v.blocks[:blocks]:
        rows.append({"t0": b.t0, "t1": b.t1, "energy_ok": bool(b.energy_ok), "chi2": b.chi2,
                     "trend": {k: {"change": c, "err": e} for k, (c, e) in (b.trend or {}).items()}})
    return {"run": str(path), "scene": scene.name, "start": scene.initial.state,
            "velocities": scene.initial.velocities, "t_end": v.t_end,
            "t_steady": v.t_steady, "stretches": rows}


def markdown(res: dict) -> str:
    lines = ["# Trends after a start from a steady configuration (made by relaxation.py)", ""]
    for r in res["runs"]:
        names = sorted({k for s in r["stretches"] for k in s["trend"]})
        run = Path(r["run"])
        lines += [f"## {run.parent.name}/{run.name}: from {r['start']}, {r.get('velocities', 'fresh')} velocities "
                  f"(data to t = {r['t_end']:g}, t_steady = {r['t_steady']})",
                  "", "Change over the stretch from each block to the end of the data ± its error "
                  "(the criterion's test (b)), the block's energy test and its profile χ² with the next block.", "",
                  "| stretch from t | energy | χ² | " + " | ".join(names) + " |",
                  "|---|---|---|" + "---|" * len(names)]
        for s in r["stretches"]:
            cells = []
            for k in names:
                t = s["trend"].get(k)
                cells.append("—" if t is None or t["change"] is None else f"{t['change']:+.3g} ± {t['err']:.2g}")
            chi2 = "—" if s["chi2"] is None or s["chi2"] != s["chi2"] else f"{s['chi2']:.2f}"
            lines.append(f"| {s['t0']:g} | {'ok' if s['energy_ok'] else 'fails'} | {chi2} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/relaxation.py")
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--blocks", type=int, default=6)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "relaxation")
    a = ap.parse_args(argv)
    res = {"runs": [stretches(p.resolve(), a.blocks) for p in a.runs],
           "made_by": results.made_by("analysis/warm/relaxation.py", argv)}
    print(results.write(a.out, res, markdown(res), default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
