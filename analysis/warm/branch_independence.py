"""Are seeds started from one steady configuration independent?  Branches of one state against cold seeds.

    python analysis/warm/branch_independence.py RUN_A RUN_B [RUN ...] --case rotational [--t0 100]
        [--study analysis/study] [--out analysis/warm]

Every RUN started from the same steady configuration (``initial.state``) with its own ``time.seed``, so they
share the band, its shape and its position at t = 0 and differ in their velocity fluctuations.  Two measures of
how soon they forget each other, for every pair of branches:

* **the band's position**: the difference of their centreline heights y_c (each window's mean over x, σ) in
  blocks of ``--block`` time units, against √2 times the spread of y_c over the cold seeds of the committed study
  (``cases[case].band.centre_std``): two independent seeds differ by that much on average;
* **the profiles**: the RMS over the bulk slabs (more than ``--edge`` σ from either wall) of the difference of
  their x-averaged ν, θ and u_x averaged over [t0, end], in units of √2 times the seed-to-seed spread of the
  committed cold ensemble's steady profiles (``profiles/<case>-steady.npz``: its seed-to-seed error × √n_seeds,
  for averages of about 1000 time units).  About 1 for seeds as independent as cold ones; well below 1 for
  branches that still share their band.

The cost of a branch is its own wall time per simulated time unit (``summary.json``, on the machine as loaded then).
Writes ``branch_independence_<case>.{json,md}`` with the command and package version.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.dem.measurements.windows import load
from shearstudy.profiles import Profiles
from shearstudy.runfolder import BAND_LINE, RunFolder

HERE = Path(__file__).resolve().parent


def branch(path: Path, t0: float) -> dict:
    rf = RunFolder(path)
    prof = rf.profiles()
    sel = prof.t_start >= t0 - 1e-9
    nu = np.nanmean(prof.nu[sel], axis=0)
    w = np.nansum(prof.nu[sel], axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        theta = np.nansum(prof.nu[sel] * prof.theta[sel], axis=0) / w
        ux = np.nansum(prof.nu[sel] * prof.ux[sel], axis=0) / w
    line = load(rf.file(BAND_LINE))
    summ = rf.summary() or {}
    return {"path": str(path), "seed": rf.scene().time.seed, "state": rf.scene().initial.state, "y": prof.y,
            "nu": nu, "theta": theta, "ux": ux, "t_end": float(prof.t_end[-1]),
            "line_t": 0.5 * (np.asarray(line["t_start"]) + np.asarray(line["t_end"])),
            "centre": np.asarray(line["mean_window"], float), "amplitude": np.asarray(line["amplitude_window"], float),
            "wall_s_per_time": float(summ.get("wall_s", np.nan)) / max(float(summ.get("t_end", np.nan)), 1e-300)}


def compare(a: dict, b: dict, cold: Profiles, centre_std: float, n_seeds: int, edge: float, block: float,
            height: float) -> dict:
    bulk = np.abs(a["y"]) <= height / 2 - edge
    out = {"seeds": [a["seed"], b["seed"]], "profiles": {}}
    for q, err in (("nu", cold.nu_err), ("theta", cold.theta_err), ("ux", cold.ux_err)):
        spread = np.sqrt(2.0) * np.asarray(err[0], float) * np.sqrt(n_seeds)  # two independent seeds differ by
        d = a[q] - b[q]
        ok = bulk & np.isfinite(d) & np.isfinite(spread) & (spread > 0)
        out["profiles"][q] = float(np.sqrt(np.mean(d[ok] ** 2)) / np.sqrt(np.mean(spread[ok] ** 2)))
    n = min(a["centre"].size, b["centre"].size)
    t = a["line_t"][:n]
    dy = a["centre"][:n] - b["centre"][:n]
    da = a["amplitude"][:n] - b["amplitude"][:n]
    rows = []
    for lo in np.arange(0.0, float(t[-1]) + 1e-9, block):
        k = (t >= lo) & (t < lo + block) & np.isfinite(dy)
        if k.any():
            rows.append({"t0": float(lo), "t1": float(lo + block), "centre_rms": float(np.sqrt(np.mean(dy[k] ** 2))),
                         "centre_rms_over_independent": float(np.sqrt(np.mean(dy[k] ** 2)) / (np.sqrt(2) * centre_std)),
                         "amplitude_rms": float(np.sqrt(np.nanmean(da[k] ** 2)))})
    out["band"] = rows
    return out


def markdown(res: dict) -> str:
    lines = [f"# Branches of one steady configuration: how independent (made by branch_independence.py)", "",
             f"Case {res['case']}; {len(res['branches'])} branches of `{res['branches'][0]['state']}` (seeds "
             f"{', '.join(str(b['seed']) for b in res['branches'])}), profiles over t ≥ {res['t0']:g} to "
             f"{min(b['t_end'] for b in res['branches']):g}; cold reference: the committed study's "
             f"{res['cold_n_seeds']} seeds (y_c spread {res['centre_std']:.2f}σ).", "",
             "| pair | ν | θ | u_x |", "|---|---|---|---|"]
    for p in res["pairs"]:
        lines.append(f"| {p['seeds'][0]}–{p['seeds'][1]} | " + " | ".join(f"{p['profiles'][q]:.2f}" for q in ("nu", "theta", "ux"))
                     + " |")
    lines += ["", "Profile difference (bulk RMS) over √2 × the cold seed-to-seed spread: 1 for independent seeds.", "",
              "| t [2σ/U] | " + " | ".join(f"Δy_c pair {p['seeds'][0]}–{p['seeds'][1]} [σ] (/ independent)"
                                          for p in res["pairs"]) + " |",
              "|---|" + "---|" * len(res["pairs"])]
    for i, row in enumerate(res["pairs"][0]["band"]):
        cells = [f"{p['band'][i]['centre_rms']:.2f} ({p['band'][i]['centre_rms_over_independent']:.2f})"
                 for p in res["pairs"] if i < len(p["band"])]
        lines.append(f"| {row['t0']:g}–{row['t1']:g} | " + " | ".join(cells) + " |")
    lines += ["", "Wall seconds per simulated time unit: "
              + ", ".join(f"seed {b['seed']} {b['wall_s_per_time']:.2f}" for b in res["branches"])
              + " (on the machine as loaded then).", "", f"Command: `{res['made_by']['command']}` "
              f"(shearstudy {res['made_by']['version']})."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/branch_independence.py")
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--case", required=True, choices=("rotational", "nonrotational"))
    ap.add_argument("--t0", type=float, default=100.0)
    ap.add_argument("--block", type=float, default=100.0)
    ap.add_argument("--edge", type=float, default=5.0)
    ap.add_argument("--study", type=Path, default=HERE.parent / "study")
    ap.add_argument("--out", type=Path, default=HERE)
    a = ap.parse_args(argv)
    if len(a.runs) < 2:
        raise SystemExit("give at least two branches of one configuration")
    br = [branch(p, a.t0) for p in a.runs]
    if len({b["state"] for b in br}) != 1 or not br[0]["state"]:
        raise SystemExit("the branches must all start from one configuration (initial.state)")
    study = json.loads((a.study / "results.json").read_text())
    cold = Profiles.load(a.study / "profiles" / f"{a.case}-steady.npz")
    n_seeds = int(cold.meta["n_seeds"])
    centre_std = float(study["cases"][a.case]["band"]["centre_std"])
    height = float(RunFolder(a.runs[0]).scene().box.height)
    pairs = [compare(x, y, cold, centre_std, n_seeds, a.edge, a.block, height) for x, y in itertools.combinations(br, 2)]
    res = {"case": a.case, "t0": a.t0, "cold_n_seeds": n_seeds, "centre_std": centre_std, "pairs": pairs,
           "branches": [{k: v for k, v in b.items() if k in ("path", "seed", "state", "t_end", "wall_s_per_time")}
                        for b in br],
           "made_by": {"command": " ".join(["python", "analysis/warm/branch_independence.py",
                                            *(argv if argv is not None else sys.argv[1:])]),
                       "version": shearstudy.__version__}}
    stem = a.out / f"branch_independence_{a.case}"
    stem.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    text = markdown(res)
    stem.with_suffix(".md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
