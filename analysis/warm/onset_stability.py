"""Does a run's onset stay put as the run gets longer?  The criterion re-judged on the run cut at several ends.

    python analysis/warm/onset_stability.py RUN_DIR [RUN_DIR ...] [--cuts 0.5,0.6,0.7,0.8,0.9,1.0] [--out FILE]

For each run folder the criterion's inputs are read once (``shearstudy.dem.steadiness.run_inputs``, the run's
own frame) and judged by the run's own criterion (``tracker_for``: the band's position and, with a band, the
momentum content reported, not judged) on the data up to each cut: t_cut = cut × the run's last window end.
Each cut is also judged by both rules of ``time.steady_rule`` whatever the run's scene names (``t_trend``,
``t_settled``; ``settled_after`` says whether the settled onset was set by tests (a)/(c) or by the order
parameters).  The onset t_steady per cut, how far it moves between a cut T and the next cut that has half as much data again
(1.5 T, or the longest cut below it), and that move in blocks (``time.steady_block``) are printed and written as
JSON with the command and the package version.  The issue's target: a move of at most one block.

Beside the criterion's onset, each cut also gets a candidate that does not test for trends: the MSER
truncation point (the marginal standard error rule of simulation output analysis: the first d blocks are
dropped where Σ_{i≥d} (X_i − X̄_d)² / (n − d)² is smallest, d in the first half of the n blocks; a minimum at
the half means the series has not settled) of the block means of the band's peak ν, its width and E, each on
its own (``mser``: the block index per quantity, and ``t_mser``, the latest of them, None if any has not
settled).  A third candidate, ``t_relax``, ends the transient where the band has formed and the energy balances
from then on: the later of the MSER truncation of the peak ν alone and the start of the run's last stretch of
blocks that each pass the criterion's energy test (a); the band's slower modes (width, undulation, position) are
left to the seed-to-seed errors.

A run that started from a steady configuration (``initial.state``) also gets ``t_warm``: the onset of a candidate
rule for such starts that judges only the energy balance (a) and the profiles (c) and reports every order
parameter (``SteadinessTracker(reported=...)``); None for other runs.  It was tried and not adopted: the band's
structure goes on changing beyond its errors over such a start's first stretches, with fresh velocities or with
the stored ones (docs/physics.md §9).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from shearstudy import results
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


#: the quantities whose block means the MSER candidate truncates (window order parameters, and E from the samples)
MSER_QUANTITIES = ("band_nu_peak", "band_width", "E")


def mser_index(y) -> int | None:
    """The MSER truncation d (blocks) of the series ``y``: the d ≤ n/2 minimising Σ_{i≥d} (y_i − ȳ_d)²/(n − d)²
    (NaNs left out); None when the minimum lies at n/2, the series has not settled."""
    y = np.asarray(y, float)
    n = y.size
    best, d_best = np.inf, None
    for d in range(n // 2 + 1):
        z = y[d:][np.isfinite(y[d:])]
        if z.size < 2:
            break
        v = float(np.sum((z - z.mean()) ** 2)) / z.size ** 2
        if v < best:
            best, d_best = v, d
    return None if d_best is None or d_best >= n // 2 else d_best


def mser_onset(inputs: dict, block: float) -> dict:
    """Block means (``block`` time units from the first window's start) of :data:`MSER_QUANTITIES` and their
    MSER truncations; ``t_mser`` is the latest truncation time, None if any quantity has not settled."""
    ws, we = np.asarray(inputs["window_start"]), np.asarray(inputs["window_end"])
    nb = int((we[-1] - ws[0]) // block + 1e-9)
    edges = ws[0] + block * np.arange(nb + 1)
    tw = 0.5 * (ws + we)
    out = {}
    for name in MSER_QUANTITIES:
        t, x = (inputs["t"], inputs["E"]) if name == "E" else (tw, np.asarray(inputs["order"][name], float))
        i = np.searchsorted(t, edges)
        means = np.array([np.nanmean(x[a:b]) if b > a and np.isfinite(x[a:b]).any() else np.nan
                          for a, b in zip(i[:-1], i[1:])])
        out[name] = mser_index(means)
    done = all(d is not None for d in out.values())
    return {"mser": out, "t_mser": float(edges[max(out.values())]) if done else None}


def relax_onset(inputs: dict, block: float, mser: dict, judged) -> float | None:
    """``t_relax``: the later of the peak ν's MSER truncation (``mser``, from :func:`mser_onset`) and the start of
    the last stretch of blocks that each balance energy (``judged``, the criterion's result on the same data)."""
    d = mser["mser"]["band_nu_peak"]
    if d is None:
        return None
    ok = [b.energy_ok for b in judged.blocks]
    k = len(ok)
    while k > 0 and ok[k - 1]:
        k -= 1
    if k >= len(ok) - 1:  # fewer than two balanced blocks at the end
        return None
    return float(max(np.asarray(inputs["window_start"])[0] + d * block, judged.blocks[k].t0))


def held_back(res, tracker) -> str | None:
    """What set the onset: "energy/profiles" when it is the start of the tail of blocks that pass tests (a) and
    (c), "order" when the order parameters settled only later (test (b)); None without an onset."""
    if res.t_steady is None:
        return None
    return "order" if tracker.tail_start is not None and res.t_steady > tracker.tail_start else "energy/profiles"


def _moves(rows: list[dict], key: str, block: float) -> list[dict]:
    """How far ``key`` moves from each cut T to the longest cut up to 1.5 T."""
    moves = []
    for r in rows:
        later = [q for q in rows if r["t_cut"] < q["t_cut"] <= 1.5 * r["t_cut"] + 1e-9]
        if not later or r[key] is None:
            continue
        q = later[-1]
        d = None if q[key] is None else q[key] - r[key]
        moves.append({"from": r["t_cut"], "to": q["t_cut"], "move": d, "blocks": None if d is None else d / block})
    return moves


def _largest(moves: list[dict]):
    return max((abs(m["blocks"]) for m in moves if m["blocks"] is not None), default=None)


def judge(path: Path, cuts: list[float]) -> dict:
    folder = RunFolder(path)
    scene = folder.scene()
    inputs = steadiness.run_inputs(folder, scene)
    t_last = float(np.asarray(inputs["window_end"])[-1])
    block = scene.time.steady_block
    # a start from a steady configuration is also judged by the candidate that reports every order parameter
    every = tuple(dict.fromkeys(steadiness.ORDER_NAMES + steadiness.BAND_ORDER_NAMES + (steadiness.MOMENTUM_NAME,)))

    def warm():
        return steadiness.SteadinessTracker(windows_per_block=steadiness.tracker_for(scene).windows_per_block,
                                            reported=every)
    def by(rule):  # the same run judged by one rule of time.steady_rule, whichever its scene names
        return steadiness.tracker_for(scene.with_values({"time.steady_rule": rule}))
    rows = []
    for c in cuts:
        t_cut = round(c * t_last / scene.measure.window) * scene.measure.window
        cut = cut_inputs(inputs, t_cut)
        trackers = {rule: by(rule) for rule in steadiness.RULES}
        judged = {rule: tr.update(**cut) for rule, tr in trackers.items()}
        st = judged[scene.time.steady_rule]  # the run's own criterion is one of them
        m = mser_onset(cut, block)
        t_warm = warm().update(**cut).t_steady if scene.initial.state else None
        rows.append({"cut": c, "t_cut": t_cut, "t_steady": st.t_steady, **m, "t_relax": relax_onset(cut, block, m, st),
                     "t_warm": t_warm, "t_trend": judged["trend"].t_steady, "t_settled": judged["settled"].t_steady,
                     "settled_after": held_back(judged["settled"], trackers["settled"])})
    moves = {key: _moves(rows, key, block)
             for key in ("t_steady", "t_mser", "t_relax", "t_warm", "t_trend", "t_settled")}
    return {"run": str(path), "scene": scene.name, "t_last": t_last, "block": block, "rows": rows,
            "moves": moves["t_steady"], "max_abs_move_blocks": _largest(moves["t_steady"]),
            "moves_mser": moves["t_mser"], "max_abs_move_blocks_mser": _largest(moves["t_mser"]),
            "moves_relax": moves["t_relax"], "max_abs_move_blocks_relax": _largest(moves["t_relax"]),
            "moves_warm": moves["t_warm"], "max_abs_move_blocks_warm": _largest(moves["t_warm"]),
            "moves_trend": moves["t_trend"], "max_abs_move_blocks_trend": _largest(moves["t_trend"]),
            "moves_settled": moves["t_settled"], "max_abs_move_blocks_settled": _largest(moves["t_settled"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/onset_stability.py")
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--cuts", default="0.5,0.6,0.7,0.8,0.9,1.0")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "onset_stability.json")
    a = ap.parse_args(argv)
    cuts = [float(x) for x in a.cuts.split(",")]
    res = {"runs": [judge(p, cuts) for p in a.runs],
           "made_by": results.made_by("analysis/warm/onset_stability.py", argv)}
    for r in res["runs"]:
        print(f"{r['run']} ({r['scene']}, data to t = {r['t_last']:g}, block {r['block']:g}):")
        for row in r["rows"]:
            print(f"  judged on t <= {row['t_cut']:7.0f}: t_steady = {row['t_steady']}, MSER {row['t_mser']} "
                  f"(blocks {row['mser']}), t_relax {row['t_relax']}, t_warm {row['t_warm']}, t_trend {row['t_trend']}, t_settled {row['t_settled']} "
                  f"(after {row['settled_after']})")
        print(f"  largest move with half as much data again: {r['max_abs_move_blocks']} blocks "
              f"(MSER: {r['max_abs_move_blocks_mser']}, t_relax: {r['max_abs_move_blocks_relax']}, "
              f"t_warm: {r['max_abs_move_blocks_warm']}, t_trend: {r['max_abs_move_blocks_trend']}, "
              f"t_settled: {r['max_abs_move_blocks_settled']})")
    a.out.write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
