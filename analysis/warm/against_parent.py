"""Is a run continued from a steady seed's last configuration in that seed's own steady state?

    python analysis/warm/against_parent.py CONT_DIR PARENT_DIR [CONT_DIR PARENT_DIR ...] \\
        [--stretches 0:700,1000:] [--out analysis/warm/against_parent]

Each CONT_DIR started from the final frame of the cold seed PARENT_DIR (``initial.state``, with
``initial.velocities = "kept"`` its own velocities continued; the contact springs start relaxed, as a data file
holds no contact history).  For the parent's steady window (its own criterion, ``shearstudy.dem.steadiness``)
and for each stretch of the continuation (``t0:t1`` in 2σ/U, empty t1 = to the end) this lists the mean of every
order parameter the criterion follows (per profile window: the band's peak ν, width, undulation amplitude and
centre height in its frame, and the channel's x-momentum) with its correlated error over the windows
(``shearstudy.stats.correlated_mean``), and the walls' shear stress τ and pressure p with the study's errors
(``shearstudy.study.local.momentum_balance``).  Pull = (stretch − parent)/√(err² + err²).  A stretch in the
parent's state has every |pull| ≤ 2; one still relaxing shows pulls that shrink from stretch to stretch.  The
same pull between the two halves of the parent's own steady window says how far one steady seed strays from
itself on that time scale: the band's structure and position wander over hundreds to thousands of time units,
and a correlated error taken over a window of one or two such times is itself uncertain.
Writes ``OUT.json`` (every number, the command and the package version) and ``OUT.md``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from shearstudy import results, stats
from shearstudy.dem import steadiness
from shearstudy.runfolder import RunFolder
from shearstudy.study import local

ORDER = ("band_nu_peak", "band_width", "band_amplitude", "band_centre", "x_momentum")


def _stretch(path: Path, t0: float, t1: float | None) -> dict:
    """Means ± errors of the order parameters and wall stresses over the profile windows in [t0, t1]."""
    folder = RunFolder(path)
    inputs = steadiness.run_inputs(folder)
    end = inputs["window_end"]
    pick = (inputs["window_start"] >= t0 - 1e-9) & (end <= (t1 if t1 is not None else end[-1]) + 1e-9)
    out = {"t0": float(inputs["window_start"][pick][0]), "t1": float(end[pick][-1]), "windows": int(pick.sum())}
    for name in ORDER:
        x = np.asarray(inputs["order"][name], float)[pick]
        x = x[np.isfinite(x)]
        m = stats.correlated_mean(x)
        out[name] = {"mean": m.mean, "err": m.error, "tau_int_windows": m.tau_int}
    mb = local.momentum_balance([local.steady_run(path, out["t0"], out["t1"])])
    out["tau"] = {"mean": float(mb.tau_wall), "err": float(mb.tau_wall_err)}
    out["p"] = {"mean": float(mb.p_wall), "err": float(mb.p_wall_err)}
    return out


def _pulls(stretch: dict, parent: dict) -> dict:
    pulls = {}
    for k in (*ORDER, "tau", "p"):
        a, b = stretch[k], parent[k]
        den = math.hypot(a["err"], b["err"])
        pulls[k] = (a["mean"] - b["mean"]) / den if den > 0 else float("nan")
    return pulls


def compare(cont: Path, parent: Path, stretches: list[tuple[float, float | None]]) -> dict:
    v = steadiness.of_run(RunFolder(parent))
    if v.t_steady is None:
        raise SystemExit(f"{parent}: not steady by its own criterion; no steady window to compare with")
    ref = _stretch(parent, v.t_steady, None)
    mid = 0.5 * (ref["t0"] + ref["t1"])
    first, second = _stretch(parent, ref["t0"], mid), _stretch(parent, mid, None)
    rows = []
    for t0, t1 in stretches:
        s = _stretch(cont, t0, t1)
        rows.append({**s, "pull": _pulls(s, ref)})
    scene = RunFolder(cont).scene()
    return {"run": str(cont), "parent_path": str(parent), "start": scene.initial.state,
            "velocities": scene.initial.velocities, "parent_t_steady": v.t_steady, "parent": ref, "stretches": rows,
            "parent_halves": {"first": first, "second": second, "pull": _pulls(second, first)}}


def _cell(q: dict, digits: int = 4) -> str:
    return f"{q['mean']:.{digits}g} ± {q['err']:.2g}"


def markdown(res: dict) -> str:
    lines = ["# A continued seed against its parent's steady state (made by against_parent.py)", ""]
    for r in res["pairs"]:
        p = r["parent"]
        run, parent = Path(r["run"]), Path(r["parent_path"])
        h = r["parent_halves"]
        lines += [f"## {run.parent.name}/{run.name}: from {r['start']}, {r['velocities']} velocities; parent "
                  f"{parent.parent.name}/{parent.name}, steady over {p['t0']:g}–{p['t1']:g}", "",
                  "| quantity | parent | " + " | ".join(f"{s['t0']:g}–{s['t1']:g}" for s in r["stretches"])
                  + " | " + " | ".join(f"pull {s['t0']:g}–{s['t1']:g}" for s in r["stretches"])
                  + f" | parent {h['second']['t0']:g}–{h['second']['t1']:g} against {h['first']['t0']:g}–"
                  f"{h['first']['t1']:g}: pull |",
                  "|---|---|" + "---|" * (2 * len(r["stretches"]) + 1)]
        for k in (*ORDER, "tau", "p"):
            lines.append(f"| {k} | {_cell(p[k])} | " + " | ".join(_cell(s[k]) for s in r["stretches"]) + " | "
                         + " | ".join(f"{s['pull'][k]:+.2f}" for s in r["stretches"]) + f" | {h['pull'][k]:+.2f} |")
        lines.append("")
    lines += ["Means over each stretch's profile windows (10 time units) with correlated errors; τ and p the walls' "
              "stresses (units ρ_pU²/4) with the study's errors.  band_centre is the height of the band's centreline "
              "(σ), x_momentum the criterion's momentum split ½(M_below − M_above) at the channel's centre (ρ_p(U/2)σ per "
              "unit length).  With friction the contact springs start relaxed in the continuation (its start is a data "
              "file).", "",
              f"Command: `{res['made_by']['command']}` (shearstudy {res['made_by']['version']})."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/against_parent.py")
    ap.add_argument("pairs", nargs="+", type=Path, help="CONT_DIR PARENT_DIR, repeated")
    ap.add_argument("--stretches", default="0:700,1000:", help="stretches t0:t1 of the continuation (2σ/U)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "against_parent")
    a = ap.parse_args(argv)
    if len(a.pairs) % 2:
        raise SystemExit("give CONT_DIR PARENT_DIR pairs")
    stretches = []
    for part in a.stretches.split(","):
        t0, _, t1 = part.partition(":")
        stretches.append((float(t0), float(t1) if t1 else None))
    pairs = []
    for cont, parent in zip(a.pairs[::2], a.pairs[1::2]):
        pairs.append(compare(cont.resolve(), parent.resolve(), stretches))
    res = {"pairs": pairs, "made_by": results.made_by("analysis/warm/against_parent.py", argv)}
    print(results.write(a.out, res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
