"""How often the collisional stress must be evaluated: its cost against the error it adds, on a steady restart.

``measure.stress_every`` sets how many steps pass between two evaluations of the per-bin force sums behind the
collisional stress (``shearstudy.dem.measurements.stress``; by default half a contact duration t_c, so each
contact is seen about twice).  Evaluating less often is cheaper, and it adds sampling noise: the sums are then
an average over fewer, less correlated configurations.  This script measures both on the real steady state of a
paper scene (N = 5000):

* **error**: one branch from ``--restart`` carries the sums at every cadence of ``--every`` at once, on the same
  trajectory.  Each window (``--window``, 2σ/U) gives each cadence's slab P^c_xy, P^c_yy.  The difference between
  a cadence's window mean and the densest cadence's is the noise that cadence adds; it is set against the spread
  of the densest cadence's window means, the fluctuation any measurement of the state has.  ``added`` is
  std_w(mean_E − mean_E0) / std_w(mean_E0), the median over the slabs of the dense band (ν > 0.4) and of its
  edges (0.15 < ν < 0.4; in the dilute gas the collisional stress is a small part and often zero in a window).  An added fraction r raises a window's error by the factor √(1 + r²); over a long
  average that spans correlated windows the factor is smaller still (the added noise decorrelates within a
  contact time, the state's fluctuations over hundreds of time units).
* **cost**: the branch deck's setup and one ``run --cost-steps`` with the stress (and, with ``--band``, the
  band-frame stress too) at each cadence, against the same deck with no stress, A B A B, best of ``--repeats``,
  LAMMPS alone (no Python in the loop: the measurement's Python side is per sample, not per evaluation).

Writes ``analysis/benchmarks/full/dem/stress_cadence_<case>.{json,md}`` (``-compiled`` with ``--compiled``: the cost
of the stress summed by the compiled plugin, ``measure.compiled``; the error part does not depend on how the sums
are made, they are the same numbers).

    python analysis/benchmarks/stress_cadence.py --restart RUN/restart.STEP --case nonrotational \\
        [--time 200] [--window 10] [--every 0,50,100,250] [--cost-steps 20000] [--repeats 3]

``0`` in ``--every`` is the default cadence (half a contact duration).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.dem.deck import _stress_sums, branch_setup, stress_bins, stress_every
from shearstudy.dem.engine import new_lammps
from shearstudy.dem.measurements.stress import collisional_slabs

sys.path.insert(0, str(Path(__file__).resolve().parent))
from worker_overhead import CASES, OUT, bench_scene  # noqa: E402  (the same steady-branch scene)

LAST_FIX = "fix             2d all enforce2d"
SUMS = ("fx", "fy", "fxy", "fyy")


def cadences(scene, every: list[int]) -> list[int]:
    """The steps between evaluations that each ``--every`` value gives (0: the default), as the deck would."""
    return [stress_every(scene.with_values({"measure.stress_every": e})) for e in every]


def trajectory_deck(scene, restart: Path, steps: list[int]) -> str:
    """The branch deck with the stress sums at the first cadence (its own lines) and again at every other."""
    deck = branch_setup(scene.with_values({"measure.stress": True, "measure.stress_every": steps[0]}), str(restart),
                        dump_path=os.devnull)
    geo = stress_bins(scene)
    extra = []
    for E in steps[1:]:  # LAMMPS refuses one chunk compute shared by averages of different cadences
        sc = scene.with_values({"measure.stress": True, "measure.stress_every": E})
        extra.append(f"compute         stbin{E} all chunk/atom bin/1d y {geo['y0']} {geo['h']} bound y {geo['y0']} "
                     f"{geo['y1']} units box")
        extra += _stress_sums(sc, f"stressE{E}", f"stbin{E}", "st", f"sc{E}", first_column=3)
    head, tail = deck.rsplit(LAST_FIX, 1)
    return head + "\n".join(extra) + "\n" + LAST_FIX + tail


def run_trajectory(scene, restart: Path, steps: list[int], t_total: float, window: float) -> dict:
    """Window means of every cadence's slab P^c_xy, P^c_yy (paper units) and of ν, on one branch."""
    geo = stress_bins(scene)
    S, dt = scene.measure.sample_every, scene.time.dt
    n_samples = int(round(t_total / (S * dt)))
    per_window = int(round(window / (S * dt)))
    prefixes = ["stcol"] + [f"sc{E}" for E in steps[1:]]
    inner = slice(geo["pad"], geo["pad"] + geo["n"])
    edges = np.linspace(-scene.box.height / 2, scene.box.height / 2, geo["n"] + 1)
    area = scene.length * geo["h"]
    disk = np.pi * scene.particles.diameter ** 2 / 4
    lmp = new_lammps(["-log", "none", "-screen", "none"])
    samples = {p: {"xy": [], "yy": []} for p in prefixes}
    nu = []
    try:
        lmp.commands_string(trajectory_deck(scene, restart, steps))
        for k in range(n_samples):
            lmp.command(f"run {S}" + (" pre no post no" if k else " post no"))
            for p in prefixes:
                C = {c: np.ctypeslib.as_array(lmp.extract_variable(f"{p}{c}", None, 2), shape=(geo["bins"],)).copy()
                     for c in SUMS}
                slab, _ = collisional_slabs(C, geo, scene.length)
                samples[p]["xy"].append(slab["x"][inner] / scene.units.stress)
                samples[p]["yy"].append(slab["y"][inner] / scene.units.stress)
            n = lmp.extract_global("nlocal")
            typ = lmp.numpy.extract_atom("type")[:n]
            y = lmp.numpy.extract_atom("x")[:n, 1][typ == 1]
            nu.append(np.histogram(y, edges)[0] * disk / area)
    finally:
        lmp.close()
    n_win = n_samples // per_window

    def means(a):
        a = np.array(a)[: n_win * per_window]
        return a.reshape(n_win, per_window, -1).mean(axis=1)

    return {"nu": means(nu).mean(axis=0), "windows": n_win,
            "means": {E: {c: means(samples[p][c]) for c in ("xy", "yy")} for E, p in zip(steps, prefixes)}}


def added_noise(traj: dict, steps: list[int]) -> list[dict]:
    """Per cadence: the median over dense and dilute slabs of std_w(mean_E − mean_E0) / std_w(mean_E0)."""
    nu = traj["nu"]
    regions = {"band (nu > 0.4)": nu > 0.4, "edges (0.15 < nu < 0.4)": (nu > 0.15) & (nu < 0.4)}
    ref = traj["means"][steps[0]]
    rows = []
    for E in steps:
        row = {"every": E}
        for c in ("xy", "yy"):
            d = traj["means"][E][c] - ref[c]
            spread = ref[c].std(axis=0, ddof=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                r = d.std(axis=0, ddof=1) / spread
            for name, m in regions.items():
                m = m & np.isfinite(r)
                row[f"P{c} {name}"] = float(np.median(r[m])) if m.any() else float("nan")
        rows.append(row)
    return rows


def bare_time(deck: str, steps: int) -> float:
    lmp = new_lammps(["-log", "none", "-screen", "none"])
    try:
        t0 = time.perf_counter()
        lmp.commands_string(deck)
        lmp.command(f"run {steps}")
        return time.perf_counter() - t0
    finally:
        lmp.close()


def costs(scene, restart: Path, steps: list[int], run_steps: int, repeats: int, band: bool,
          compiled: bool = False) -> dict:
    """Best-of-``repeats`` seconds (A B A B) of the deck with no stress and with the stress at each cadence
    (summed by the compiled plugin with ``compiled``, else by LAMMPS variables)."""
    sc = scene  # the deck's lines do not depend on the run's length
    variants = {"none": {}}
    how = {"measure.compiled": True} if compiled else {}
    for E in steps:
        variants[f"stress {E}"] = {"measure.stress": True, "measure.stress_every": E, **how}
        if band:
            variants[f"stress+band {E}"] = {"measure.stress": True, "measure.band": True, "measure.stress_every": E,
                                            **how}
    decks = {k: branch_setup(sc.with_values(v) if v else sc, str(restart), dump_path=os.devnull)
             for k, v in variants.items()}
    times = {k: [] for k in decks}
    for _ in range(repeats):
        for k, d in decks.items():
            times[k].append(bare_time(d, run_steps))
    return {k: min(v) for k, v in times.items()}


def markdown(res: dict) -> str:
    lines = ["# Collisional stress: evaluation cadence against cost and added error (generated by stress_cadence.py)",
             "", f"Case {res['case']}, N = 5000, branched from the steady restart {Path(res['restart']).name}; "
             f"δt = {res['dt']:g} (2σ/U), contact duration t_c = {res['contact_steps']:.1f} steps.  Error: one "
             f"trajectory of {res['time']:g} time units, {res['windows']} windows of {res['window']:g}, every cadence "
             f"on the same steps.  Cost: {res['cost_steps']} steps, LAMMPS alone, best of {res['repeats']}, A B A B; "
             f"load before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}; the stress summed by "
             + ("shearstudy's compiled plugin (measure.compiled)." if res.get("compiled") else "LAMMPS variables."), "",
             "`added` = std over windows of (window mean at this cadence − at the densest) / std over windows of the "
             "densest cadence's window means; median over slabs.  A window's error grows by √(1 + added²).", ""]
    regions = [k for k in res["added"][0] if k != "every"]
    head = "| steps between evaluations | in t_c | no stress / stress | no stress / stress + band | " + \
        " | ".join(f"added, {k}" for k in regions) + " |"
    lines += [head, "|" + "---|" * (4 + len(regions))]
    for row in res["added"]:
        E = row["every"]
        c = res["cost_s"]
        band = f"{c['none'] / c[f'stress+band {E}']:.1%}" if f"stress+band {E}" in c else "—"
        lines.append(f"| {E} | {E / res['contact_steps']:.2f} | {c['none'] / c[f'stress {E}']:.1%} | {band} | "
                     + " | ".join(f"{row[k]:.3f}" for k in regions) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/benchmarks/stress_cadence.py")
    ap.add_argument("--restart", required=True, type=Path, help="a steady restart of the paper scene (N = 5000)")
    ap.add_argument("--case", choices=CASES, default="nonrotational")
    ap.add_argument("--dt-factor", type=float, default=None,
                    help="δt in units of the paper's 4e-4 (default: the -fast preset's, 2 nonrotational, 1 rotational)")
    ap.add_argument("--time", type=float, default=200.0, help="length of the error trajectory (2σ/U)")
    ap.add_argument("--window", type=float, default=10.0, help="window of the error comparison (2σ/U)")
    ap.add_argument("--every", default="0,50,100,250", help="cadences, steps (0: the default, half a contact)")
    ap.add_argument("--cost-steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-band", action="store_true", help="leave the band-frame stress out of the cost table")
    ap.add_argument("--compiled", action="store_true",
                    help="cost of the stress summed by the compiled plugin (measure.compiled); writes "
                         "stress_cadence_<case>-compiled.{json,md}")
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    factor = a.dt_factor or (2.0 if a.case == "nonrotational" else 1.0)
    scene = bench_scene(a.case, 100000, factor, 0.4 if a.case == "nonrotational" else 0.2)
    steps = sorted(set(cadences(scene, [int(x) for x in a.every.split(",")])))
    load_before = os.getloadavg()
    traj = run_trajectory(scene, a.restart.resolve(), steps, a.time, a.window)
    res = {"case": a.case, "restart": str(a.restart), "dt": scene.time.dt, "time": a.time, "window": a.window,
           "windows": traj["windows"], "contact_steps": scene.contact_time / scene.dt_lammps,
           "every": steps, "added": added_noise(traj, steps),
           "cost_s": costs(scene, a.restart.resolve(), steps, a.cost_steps, a.repeats, not a.no_band, a.compiled),
           "compiled": a.compiled,
           "cost_steps": a.cost_steps, "repeats": a.repeats, "load_before": load_before,
           "load_after": os.getloadavg(), "cores": os.cpu_count()}
    res["made_by"] = {"command": " ".join(["python", "analysis/benchmarks/stress_cadence.py",
                                           *(argv if argv is not None else sys.argv[1:])]),
                      "version": shearstudy.__version__}
    a.out.mkdir(parents=True, exist_ok=True)
    name = f"stress_cadence_{a.case}" + ("-compiled" if a.compiled else "")
    (a.out / f"{name}.json").write_text(json.dumps(res, indent=1) + "\n")
    (a.out / f"{name}.md").write_text(markdown(res) + "\n")
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
