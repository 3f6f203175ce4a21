"""Does a run's onset stay put as the run gets longer?  The criterion re-judged on the run cut at several ends.

    python analysis/warm/onset_stability.py RUN_DIR [RUN_DIR ...] [--cuts 0.5,0.6,0.7,0.8,0.9,1.0] [--out FILE]

For each run folder the criterion's inputs are read once (``shearstudy.dem.steadiness.run_inputs``, the run's
own frame) and judged by the run's own criterion (``tracker_for``: the band's position and, with a band, the
momentum content reported, not judged) on the data up to each cut: t_cut = cut × the run's last window end.
The onset t_steady per cut, how far it moves between a cut T and the next cut that has half as much data again
(1.5 T, or the longest cut below it), and that move in blocks (``time.steady_block``) are printed and written as
JSON with the command and the package version.  The issue's target: a move of at most one block.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.dem import steadiness
from shearstudy.runfolder import RunFolder


def cut_inputs(inputs: dict, t_cut: float) -> dict:
    """The criterion's inputs with every sample and window after ``t_cut`` left out."""
    n = int(np.searchsorted(inputs["t"], t_cut + 1e-9))
    w = np.asarray(inputs["window_end"]) <= t_cut + 1e-9
    prof = inputs["profiles"]
    return {"t": inputs["t"][:n], "E": inputs["E"][:n], "P": inputs["P"][:n],
            "window_end": np.asarray(inputs["window_end"])[w], "window_start": np.asarray(inputs["window_start"])[w],
            "order": {k: np.asarray(v)[w] for k, v in inputs["order"].items()},
            "profiles": prof.select(w) if hasattr(prof, "select") else prof}


def judge(path: Path, cuts: list[float]) -> dict:
    folder = RunFolder(path)
    scene = folder.scene()
    inputs = steadiness.run_inputs(folder, scene)
    t_last = float(np.asarray(inputs["window_end"])[-1])
    block = scene.time.steady_block
    rows = []
    for c in cuts:
        t_cut = round(c * t_last / scene.measure.window) * scene.measure.window
        st = steadiness.tracker_for(scene).update(**cut_inputs(inputs, t_cut))
        rows.append({"cut": c, "t_cut": t_cut, "t_steady": st.t_steady})
    moves = []
    for r in rows:
        later = [q for q in rows if r["t_cut"] < q["t_cut"] <= 1.5 * r["t_cut"] + 1e-9]
        if not later or r["t_steady"] is None:
            continue
        q = later[-1]
        if q["t_steady"] is None:
            moves.append({"from": r["t_cut"], "to": q["t_cut"], "move": None, "blocks": None})
            continue
        d = q["t_steady"] - r["t_steady"]
        moves.append({"from": r["t_cut"], "to": q["t_cut"], "move": d, "blocks": d / block})
    return {"run": str(path), "scene": scene.name, "t_last": t_last, "block": block, "rows": rows, "moves": moves,
            "max_abs_move_blocks": max((abs(m["blocks"]) for m in moves if m["blocks"] is not None), default=None)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/onset_stability.py")
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--cuts", default="0.5,0.6,0.7,0.8,0.9,1.0")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "onset_stability.json")
    a = ap.parse_args(argv)
    cuts = [float(x) for x in a.cuts.split(",")]
    res = {"runs": [judge(p, cuts) for p in a.runs],
           "made_by": {"command": " ".join(["python", "analysis/warm/onset_stability.py",
                                            *(argv if argv is not None else sys.argv[1:])]),
                       "version": shearstudy.__version__}}
    for r in res["runs"]:
        print(f"{r['run']} ({r['scene']}, data to t = {r['t_last']:g}, block {r['block']:g}):")
        for row in r["rows"]:
            print(f"  judged on t <= {row['t_cut']:7.0f}: t_steady = {row['t_steady']}")
        print(f"  largest move with half as much data again: {r['max_abs_move_blocks']} blocks")
    a.out.write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
