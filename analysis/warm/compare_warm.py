"""Does a warm start reach the committed cold-start study's steady state, and how soon?

    python analysis/warm/compare_warm.py RUN_DIR [RUN_DIR ...] --case nonrotational [--out analysis/warm]

Each RUN_DIR is a warm-started run of a paper case (``initial.profile = "paper-<case>"``, the committed study's
steady band profile; e.g. ``shearstudy run warm-nonrotational.toml``, the scene beside this script).  The runs are
judged and analysed with the study's own functions (``shearstudy.study.steadystate``, ``measurements``,
``local``) over each run's steady window, and every steady-state group is set against the committed cold-start
study (``analysis/study/results.json`` and its ``profiles/``): the energy ratio, the band's peak ν in both frames
and its width, the undulation amplitude, the wall stresses, and the ν, θ, u_x profiles in both frames (RMS pull
over the bulk slabs).  Pull = (warm − cold)/√(err_warm² + err_cold²); "same" when |pull| ≤ 2 (profiles: RMS pull
≤ 2), and only once every warm seed is steady by the study's criterion.  The cold errors are seed-to-seed standard errors of its mean over n seeds.  A single warm seed is one
draw of the state, not a mean over seeds: its error is at least the cold seeds' own spread, err_cold·√n (the
spread that its band's position and shape, set where the band formed, add to a time average), and at least its
own time error.  With the runs' contact route and energy flux (this version's measurements), it also gives the full-size
numbers of the conservation checks: the momentum balance with its storage term, the energy balance slab by slab
and the two routes to the collisional stress.

Writes ``OUT/<case>.json`` (every number, the command and the package version) and ``OUT/<case>.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.profiles import Profiles
from shearstudy.study import local, steadystate
from shearstudy.study import measurements as dem

ROOT = Path(__file__).resolve().parents[2]
COLD = ROOT / "analysis" / "study"
BULK = 10.0  # σ from each wall crest left out of the profile comparison (the wall layer)
#: what the comparison keeps of a momentum balance, in either frame (the x-averaged one adds the walls' pulls)
BALANCE_KEYS = ("pxy_rms_over_err", "pyy_rms_over_err", "pxy_steady_rms_over_err", "pyy_steady_rms_over_err",
                "pxy_storage_rms", "pyy_storage_rms", "pxy_residual_rms", "pyy_residual_rms", "tau_wall", "tau_wall_err")


def _pull(a, ea, b, eb) -> float:
    e = math.hypot(ea or 0.0, eb or 0.0)
    return float((a - b) / e) if e > 0 else math.nan


def _one_seed(err_warm, err_cold, n_cold: int, n_warm: int):
    """The warm error to judge with (module docstring): its own, or for a single seed at least the cold seeds'
    spread err_cold·√n_cold."""
    if n_warm > 1:
        return err_warm
    return np.fmax(np.nan_to_num(np.asarray(err_warm, float)), np.asarray(err_cold, float) * math.sqrt(n_cold))


def _profile_pulls(warm: Profiles, cold: Profiles, height: float, n_warm: int) -> dict:
    """RMS pull of ν, θ, u_x over the slabs both hold, away from the walls (x-averaged: |y| ≤ Δ/2 − BULK)."""
    out = {}
    y = warm.y
    keep = np.abs(y) <= height / 2 - BULK
    n_cold = int(cold.meta.get("n_seeds") or 1)
    for name in ("nu", "theta", "ux"):
        a, ea = getattr(warm, name)[0], getattr(warm, name + "_err")[0]
        b, eb = np.interp(y, cold.y, getattr(cold, name)[0]), np.interp(y, cold.y, getattr(cold, name + "_err")[0])
        ea = _one_seed(ea, eb, n_cold, n_warm)
        z = (a - b) / np.hypot(ea, eb)
        ok = keep & np.isfinite(z)
        out[name] = float(np.sqrt(np.mean(z[ok] ** 2))) if ok.any() else math.nan
    return out


def compare(paths: list[Path], case: str, t0: float | None = None) -> dict:
    runs = dem.load_runs(paths)
    cold = json.loads((COLD / "results.json").read_text())["cases"][case]
    steady = steadystate.case_steadiness(runs)
    c = dem.analyse_case(case, runs, steady=steady)
    xavg = c.profiles["steady"]
    band = steadystate.steady_band_ensemble(runs, steady)
    bs = steadystate.band_statistics(runs, steady, xavg, band).as_dict()
    st, cb = c.numbers["stress"], cold["band"]
    height = float(xavg.y_edges[-1] - xavg.y_edges[0])
    rows = {
        "energy_ratio": (steady.energy_ratio, steady.energy_ratio_err, cold["steady"]["energy_ratio"],
                         cold["steady"]["energy_ratio_err"]),
        "peak_nu_band": (bs["peak_nu_band"], bs["peak_nu_band_err"], cb["peak_nu_band"], cb["peak_nu_band_err"]),
        "peak_nu_xavg": (bs["peak_nu_xavg"], bs["peak_nu_xavg_err"], cb["peak_nu_xavg"], cb["peak_nu_xavg_err"]),
        "amplitude": (bs["amplitude"], bs["amplitude_err"], cb["amplitude"], cb["amplitude_err"]),
        "tau": (st["tau"], st["tau_err"], cold["stress"]["tau"], cold["stress"]["tau_err"]),
        "p": (st["p"], st["p_err"], cold["stress"]["p"], cold["stress"]["p_err"]),
    }
    n_cold, n_warm = int(cold.get("n_seeds") or len(cold.get("seeds", [])) or 1), len(runs)
    groups = {}
    for k, (a, ea, b, eb) in rows.items():
        ej = float(_one_seed(ea, eb, n_cold, n_warm)) if eb is not None and np.isfinite(eb) else ea
        groups[k] = {"warm": a, "warm_err": ea, "warm_err_judged": ej, "cold": b, "cold_err": eb,
                     "pull": _pull(a, ej, b, eb)}
    groups["width_band"] = {"warm": bs["width_band"], "cold": cb["width_band"]}
    profiles = {"x-averaged": _profile_pulls(xavg, Profiles.load(COLD / "profiles" / f"{case}-steady.npz"), height,
                                             n_warm)}
    if band is not None:
        cold_band = Profiles.load(COLD / "profiles" / f"{case}-steady-band.npz")
        profiles["band"] = _profile_pulls(band, cold_band, np.inf, n_warm)
    # the steady state is the same only if the warm seeds reached one (by the study's criterion) and every group
    # and profile agrees with the cold study's
    same = all(s.t_steady is not None for s in steady.seeds) and \
        all(abs(g["pull"]) <= 2 for g in groups.values() if "pull" in g and np.isfinite(g["pull"])) and \
        all(v <= 2 for f in profiles.values() for v in f.values() if np.isfinite(v))
    out = {"case": case, "runs": [str(p) for p in paths], "seeds": [r.seed for r in runs],
           "t_steady_warm": steady.t_steady, "t_steady_warm_seeds": [s.t_steady for s in steady.seeds],
           "t_steady_cold_seeds": cold["steady"]["t_steady_seeds"], "windows": {s.seed: [s.t_from, s.t_end] for s in steady.seeds},
           "groups": groups, "profiles_rms_pull": profiles, "same_state": bool(same)}
    # the conservation checks hold in any state: over each run's steady window, or from t0 on when given
    windows = [(s.t_from, s.t_end) if t0 is None else (t0, r.t_end) for r, s in zip(runs, steady.seeds)]
    steady_runs = [local.steady_run(r, a, b, label=case) for r, (a, b) in zip(runs, windows)]
    conservation = {"windows": [list(w) for w in windows]}
    mb = local.momentum_balance(steady_runs)
    conservation["momentum_balance"] = {k: getattr(mb, k) for k in BALANCE_KEYS + ("walls_z", "walls_steady_z")}
    try:  # the band frame: across the moving curves, with their content's change where the run measured it
        mbb = local.momentum_balance([local.steady_run(r, a, b, label=case, frame="band") for r, (a, b) in zip(runs, windows)])
        conservation["momentum_balance_band"] = {k: getattr(mbb, k) for k in BALANCE_KEYS}
    except shearstudy.errors.ShearstudyError as exc:
        conservation["momentum_balance_band"] = {"error": str(exc)}
    for name, fn in (("energy_balance_local", lambda: local.energy_balance_local(steady_runs)),
                     ("stress_methods", lambda: local.stress_methods([r.path for r in runs], windows=windows))):
        try:
            res = fn()
        except shearstudy.errors.ShearstudyError as exc:
            conservation[name] = {"error": str(exc)}
            continue
        keys = (("rms_over_err", "steady_rms_over_err", "storage_rms", "route") if name == "energy_balance_local"
                else ("rms_over_err", "lammps_rms_over_err", "same_step_max_rel", "couple_rms"))
        conservation[name] = {k: getattr(res, k) for k in keys}
    out["conservation"] = conservation
    return out


def markdown(res: dict) -> str:
    lines = [f"# Warm start against the committed cold-start study: {res['case']} (made by compare_warm.py)", "",
             f"Warm seeds {res['seeds']}, steady from t = {res['t_steady_warm_seeds']} (cold seeds: "
             f"{res['t_steady_cold_seeds']}); steady windows {res['windows']}.  Same state: **{res['same_state']}**.",
             "", "A single warm seed is judged with at least the cold seeds' own spread as its error (module docstring):",
             "the third column.", "",
             "| group | warm (own error) | warm error judged with | cold | pull |", "|---|---|---|---|---|"]
    for k, g in res["groups"].items():
        if "pull" in g:
            lines.append(f"| {k} | {g['warm']:.4g} ± {g['warm_err']:.2g} | {g.get('warm_err_judged', g['warm_err']):.2g} "
                         f"| {g['cold']:.4g} ± {g['cold_err']:.2g} | {g['pull']:+.2f} |")
        else:
            lines.append(f"| {k} | {g['warm']:.4g} | | {g['cold']:.4g} | |")
    lines += ["", "| profiles (RMS pull, bulk) | ν | θ | u_x |", "|---|---|---|---|"]
    for f, v in res["profiles_rms_pull"].items():
        lines.append(f"| {f} | {v['nu']:.2f} | {v['theta']:.2f} | {v['ux']:.2f} |")
    lines += ["", f"Conservation checks on the warm runs (full size), over {res['conservation']['windows']}:", "", "```",
              json.dumps(res["conservation"], indent=1, default=float), "```", "",
              f"Command: `{res['made_by']['command']}` (shearstudy {res['made_by']['version']})."]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/compare_warm.py")
    ap.add_argument("runs", nargs="+", type=Path, help="warm-started run folders of one case")
    ap.add_argument("--case", choices=("nonrotational", "rotational"), required=True)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    ap.add_argument("--name", default=None, help="stem of the files written (default: the case)")
    ap.add_argument("--t0", type=float, default=None,
                    help="take the conservation checks from this time on (2σ/U) instead of each run's steady window")
    a = ap.parse_args(argv)
    res = compare([p.resolve() for p in a.runs], a.case, a.t0)
    res["made_by"] = {"command": " ".join(["python", "analysis/warm/compare_warm.py", *(argv or sys.argv[1:])]),
                      "version": shearstudy.__version__}
    a.out.mkdir(parents=True, exist_ok=True)
    stem = a.name or a.case
    (a.out / f"{stem}.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    (a.out / f"{stem}.md").write_text(markdown(res) + "\n")
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
