"""The locality test: the channel's local constitutive ratios against the closure measured in homogeneous shear.

    python analysis/closure/locality.py [--out analysis/closure]

For each paper case and each frame (x-averaged, band) of the committed study (``analysis/study/``), every slab
of the steady profile is compared with ``dem-calibrated`` (docs/closures.md §7) at that slab's ν and θ by the
study's own constitutive test (``shearstudy.study.local.constitutive_test``), and the fit's uncertainty band is
added (``shearstudy.study.local.locality``).  Elements: pressure P_yy/(p_dc θ), viscosity
−P_xy/((η_dc/2)θ^½∂_y u_x), loss χ/χ_dc; regions: the wall layer (x-averaged only), the dense band's edges and
core, the dilute gas.

What the committed study stores, and so what this can use: the seed-combined steady profiles (ν, u_x, θ ± the
seed-to-seed error) in both frames, the x-averaged loss profile χ(y) (``dissipation/<case>.npz``), and the wall
stresses τ, p.  It does not store the per-slab stresses (the run folders are gone), so P_xy(y) and P_yy(y) are
the wall stresses (the momentum balance with u_y = 0, docs/physics.md §8) — exact up to the momentum storage
term, which the committed momentum balance measures (``results.json`` ``momentum_balance``).  The cost of that
substitution is measured here too: the same test against ``enskog`` is set beside the study's own
local-stress ratios to ``enskog``, region by region (the ``cross_check`` of the JSON).  The band frame has no
stored loss profile, so the loss is tested x-averaged only.

Writes ``locality.json`` (every slab and region, the command, ``shearstudy.__version__``), ``locality.md`` and
``locality.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy import calibration, paper
from shearstudy.profiles import Profiles
from shearstudy.study import local

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "analysis" / "study"
CASES = ("nonrotational", "rotational")
FRAMES = {"xavg": ("x-averaged", "{case}-steady.npz", "momentum_balance"),
          "band": ("band", "{case}-steady-band.npz", "band_frame")}
STUDY_REGIONS = ("wall", "dense", "dilute")


def case_inputs(case: str) -> dict:
    """What the committed study holds for ``case``: results.json's case block, the two steady profiles, the
    x-averaged loss profile; the friction μ the closure calibration is read for."""
    res = json.loads((STUDY / "results.json").read_text())["cases"][case]
    prof = {f: Profiles.load(STUDY / "profiles" / spec[1].format(case=case)) for f, spec in FRAMES.items()}
    diss = np.load(STUDY / "dissipation" / f"{case}.npz")
    mu = 0.0 if case == "nonrotational" else paper.CONTACT["mu"]
    return {"res": res, "profiles": prof, "chi": diss["chi"], "chi_err": diss["chi_err"], "mu": mu}


def steady(case: str, frame: str, x: dict):
    """The :class:`SteadyRun` of one case and frame, with the wall stresses of that frame's momentum balance."""
    res, prof = x["res"], x["profiles"][frame]
    meta = x["profiles"]["band"].meta  # the band file carries the scene's numbers
    mb = res[FRAMES[frame][2]] if frame == "xavg" else res["band_frame"]["momentum_balance"]
    chi = (x["chi"], x["chi_err"]) if frame == "xavg" else (None, None)
    # band frame: only the ỹ-curves that stay inside the channel (centre offset and undulation amplitude from
    # results.json's band block); the x-averaged slabs run from wall crest to wall crest
    band = res["band"]
    half = None if frame == "xavg" else 0.5 * meta["height"] - abs(band["centre_mean"]) - band["amplitude"]
    return local.steady_from_profiles(
        prof, label=f"{case} ({frame})", e=res["e_theory"], ebar=meta["theory"]["ebar"],
        tangential=case == "rotational", nubar=meta["nubar"], L=meta["length"], tau=mb["tau_wall"],
        tau_err=mb["tau_wall_err"], p=mb["p_wall"], p_err=mb["p_wall_err"], chi=chi[0], chi_err=chi[1],
        frame=FRAMES[frame][0], half_width=half)


def homogeneous_curves(case: str) -> dict:
    """ν and, per steady N = 300 point of the homogeneous sweep (homogeneous.json), P_yy/p (the normal stress the
    channel's pressure element sees over the mean normal stress r_p was fitted to) and R = γ̇/θ^½ (the shear
    rate over the thermal speed uniform shear sets) [1]."""
    pts = [p for p in json.loads((ROOT / "analysis" / "closure" / "homogeneous.json").read_text())["points"][case]
           if p.get("steady")]
    return {"nu": np.array([p["nu"] for p in pts]),
            "Pyy_over_p": np.array([p["measured"]["P_yy"][0] / p["measured"]["p"][0] for p in pts]),
            "R": np.array([p["measured"]["shear_over_thermal"][0] for p in pts])}


def analyse(case: str, x: dict) -> dict:
    fits = calibration.closure_fits(x["mu"])
    hom = homogeneous_curves(case)
    out = {"mu": x["mu"], "e": x["res"]["e_theory"], "frames": {}}
    for frame in FRAMES:
        run = steady(case, frame, x)
        test = local.constitutive_test(run, closures=("dem-calibrated", "enskog"),
                                       closure_params={"dem-calibrated": {"mu": x["mu"]}})
        loc = local.locality(test, fits)
        dc = next(k for k in test.closures if k.startswith("dem-calibrated"))
        z_dc = 2.0 * test.comparisons[dc]["pressure"].closure_value  # Z = 2p/(νθ) of the closure, per slab
        elements = {}
        for el, le in loc.items():
            d = {"regions": {r: s.as_dict() for r, s in le.regions.items()},
                 "slabs": {"y": le.y, "nu": le.nu, "theta": le.theta, "region": le.region.tolist(),
                           "ratio": le.ratio, "err_dem": le.err_dem, "err_fit": le.err_fit, "err": le.err}}
            used = test.comparisons[dc][el].used
            if el == "pressure":
                d["slabs"]["Z_closure"] = z_dc[used]
                d["slabs"]["Z_measured"] = le.ratio * z_dc[used]
                # homogeneous shear's own P_yy/p at the slab's ν: the part of a pressure ratio that is the normal
                # stress difference, not the equation of state
                d["slabs"]["Pyy_over_p_homogeneous"] = np.interp(le.nu, hom["nu"], hom["Pyy_over_p"])
            if el == "viscosity":
                # the slab's shear rate over its thermal speed against the one uniform shear sets at that ν
                d["slabs"]["R"] = np.abs(test.dux[used]) / np.sqrt(test.theta[used])
                d["slabs"]["R_homogeneous"] = np.interp(le.nu, hom["nu"], hom["R"])
            for reg in d["regions"]:
                k = (le.region == reg) if reg != "all" else np.ones(le.nu.size, bool)
                if not k.any():
                    continue
                for name in ("Pyy_over_p_homogeneous", "R", "R_homogeneous"):
                    if name in d["slabs"]:
                        d["regions"][reg][name] = float(np.mean(np.asarray(d["slabs"][name])[k]))
            elements[el] = d
        # the cost of the wall-stress substitution: the same slabs against enskog beside the study's own
        # local-stress ratios (results.json constitutive / band_frame.constitutive), per region of the study
        stored = (x["res"]["constitutive"] if frame == "xavg" else x["res"]["band_frame"]["constitutive"])["enskog"]
        # and the study's local-stress ratio to enskog as a ratio to dem-calibrated (region level: mean/<r(nu)>
        # over this region's slabs, local.rescale_region)
        cross = {}
        for el, rname in local.FITTED.items():
            cross[el] = {}
            comp = test.comparisons["enskog"][el]
            for reg in STUDY_REGIONS:
                s_here = test.stat("enskog", el, reg)
                s_st = stored[el].get(reg, {})
                if s_here.n == 0 or not s_st.get("n"):
                    continue
                nu_reg = test.nu[comp.used & (test.region == reg)]
                ratio, e_dem, e_fit = local.rescale_region(s_st["mean"], s_st["mean_err"], fits[rname], nu_reg)
                err = math.hypot(e_dem, e_fit)
                cross[el][reg] = {"wall_stress": [s_here.mean, s_here.mean_err, s_here.n],
                                  "study_local": [s_st["mean"], s_st["mean_err"], s_st["n"]],
                                  "factor": s_st["mean"] / s_here.mean,
                                  "local_vs_dem_calibrated": {"mean": ratio, "err_dem": e_dem, "err_fit": e_fit,
                                                              "pull": (ratio - 1.0) / err,
                                                              "differs": abs(ratio - 1.0) > local.LOCALITY_LIMIT * err,
                                                              "nu_range": [float(nu_reg.min()), float(nu_reg.max())]}}
        mb = x["res"][FRAMES[frame][2]] if frame == "xavg" else x["res"]["band_frame"]["momentum_balance"]
        out["frames"][frame] = {"elements": elements, "cross_check": cross, "nu_dense": list(test.nu_dense),
                                "closure": dc, "wall_stresses": {k: mb[k] for k in
                                                                 ("tau_wall", "tau_wall_err", "p_wall", "p_wall_err",
                                                                  "pxy_rms_over_err", "pyy_rms_over_err")}}
    return out


def _fmt(v, e):
    return f"{v:.3g} ± {e:.2g}" if math.isfinite(v) else "—"


def differences(result: dict) -> list[str]:
    """One line per case, frame, element: the regions more than LOCALITY_LIMIT combined errors from 1."""
    out = []
    for case, c in result["cases"].items():
        for frame, f in c["frames"].items():
            for el, d in f["elements"].items():
                bad = [f"{reg} {s['mean']:.3g} ± {s['err']:.2g} ({s['pull']:+.1f}σ, n = {s['n']}, "
                       f"ν {s['nu_range'][0]:.2f}–{s['nu_range'][1]:.2f})"
                       for reg, s in d["regions"].items() if reg != "all" and s["n"] and s["differs"]]
                local_ = [f"{reg} {v['local_vs_dem_calibrated']['mean']:.3g} ± "
                          f"{math.hypot(v['local_vs_dem_calibrated']['err_dem'], v['local_vs_dem_calibrated']['err_fit']):.2g}"
                          f"{' ✗' if v['local_vs_dem_calibrated']['differs'] else ''}"
                          for reg, v in f["cross_check"].get(el, {}).items()]
                out.append(f"- {case}, {frame}, {el}: slabs differ in " + ("; ".join(bad) if bad else "no region")
                           + (f".  Study's local stresses: {'; '.join(local_)}" if local_ else "") + ".")
    return out


def markdown(result: dict) -> str:
    L = ["# The locality test (generated by locality.py)", "",
         f"`{result['made_by']['command']}` (shearstudy {result['made_by']['version']}).", "",
         "Each slab of the committed channel's steady profile (`analysis/study/`, 4 seeds per case, errors "
         "seed-to-seed) against `dem-calibrated` at the slab's own ν and θ: pressure P_yy/(p_dc(ν)θ) = Z/Z_dc, "
         "viscosity −P_xy/((η_dc/2)θ^½∂_yu_x), loss χ/χ_dc (ratios [1]; 1 if the homogeneous-shear closure holds "
         "locally).  P_xy and P_yy are the wall stresses (momentum balance; the study stores no per-slab "
         "stress), χ(y) the measured x-averaged loss (none stored in the band frame).  Regions: wall layer "
         "(slab centre < 5σ from a wall crest, x-averaged only), the band's core (ν ≥ ½(ν_dense + ν_peak)) and "
         "edges (ν_dense ≤ ν below that), the dilute gas (ν < ν_dense = 1.2 ν̄).  Errors: DEM (slab scatter or "
         "combined slab errors, the larger) and the fit's band (knot errors; common to all slabs, so not "
         "divided by √n), in quadrature.  **✗**: the region mean is more than 2 combined errors from 1; "
         "'beyond' counts single slabs more than 2 of their own combined errors from 1.", "",
         "## Which element and region differ (ratio ± combined error)", "", *differences(result), ""]
    for case, c in result["cases"].items():
        for frame, f in c["frames"].items():
            L += [f"## {case}, {frame} ({f['closure']}, e = {c['e']})", "",
                  "| element | region | n | ν range | mean ratio ± DEM ± fit | pull | beyond | | homogeneous P_yy/p "
                  "| R = γ̇/θ^½ channel / homogeneous |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
            for el, d in f["elements"].items():
                for reg in (*local.LOCALITY_REGIONS, "all"):
                    s = d["regions"][reg]
                    if s["n"] == 0:
                        continue
                    L.append(f"| {el} | {reg} | {s['n']} | {s['nu_range'][0]:.3f}–{s['nu_range'][1]:.3f} | "
                             f"{s['mean']:.3g} ± {s['err_dem']:.2g} ± {s['err_fit']:.2g} | {s['pull']:+.1f} | "
                             f"{s['beyond']}/{s['n']} | {'✗' if s['differs'] else ''} | "
                             + (f"{s['Pyy_over_p_homogeneous']:.3f}" if "Pyy_over_p_homogeneous" in s else "")
                             + " | " + (f"{s['R']:.3g} / {s['R_homogeneous']:.3g}" if "R" in s else "") + " |")
            ws = f["wall_stresses"]
            L += ["", f"Wall stresses used: τ = {ws['tau_wall']:.4g} ± {ws['tau_wall_err']:.2g}, "
                      f"p = {ws['p_wall']:.4g} ± {ws['p_wall_err']:.2g} [ρ_pU²/4]; the study's local stresses "
                      f"against them: RMS pull {ws['pxy_rms_over_err']:.2f} (P_xy), {ws['pyy_rms_over_err']:.2f} "
                      "(P_yy).", "",
                  "The substitution's cost, and the study's local stresses against `dem-calibrated`: the ratio to "
                  "`enskog` of the slabs here (wall stresses, seed-combined profile) beside the study's own ratio to "
                  "`enskog` (per-seed slabs, local stresses of the same windows; `results.json`), their factor, and "
                  "the study's ratio divided by ⟨r(ν)⟩ over the region's slabs (a ratio to `dem-calibrated`, "
                  "± DEM ± fit).", "",
                  "| element | study region | ν range | to enskog, wall stress (n) | to enskog, study's local (n) | "
                  "factor | study's local to dem-calibrated | pull | |", "|---|---|---|---|---|---|---|---|---|"]
            for el, regs in f["cross_check"].items():
                for reg, v in regs.items():
                    a, b, d = v["wall_stress"], v["study_local"], v["local_vs_dem_calibrated"]
                    L.append(f"| {el} | {reg} | {d['nu_range'][0]:.3f}–{d['nu_range'][1]:.3f} | "
                             f"{_fmt(a[0], a[1])} ({a[2]}) | {_fmt(b[0], b[1])} ({b[2]}) | {v['factor']:.3f} | "
                             f"{d['mean']:.3g} ± {d['err_dem']:.2g} ± {d['err_fit']:.2g} | {d['pull']:+.1f} | "
                             f"{'✗' if d['differs'] else ''} |")
            L.append("")
    return "\n".join(L)


COLOURS = {"wall": "tab:gray", "edge": "tab:orange", "core": "tab:red", "dilute": "tab:blue"}
LABELS = {"pressure": "P_yy / (p_dc(ν) θ)  [1]", "viscosity": "−P_xy / ((η_dc/2) θ^½ ∂u_x/∂y)  [1]",
          "loss": "χ / χ_dc(ν, θ)  [1]"}


def figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    els = list(local.FITTED)
    fig, axes = plt.subplots(len(result["cases"]), len(els), figsize=(13, 7.5), layout="constrained",
                             squeeze=False)
    for i, (case, c) in enumerate(result["cases"].items()):
        fits = calibration.closure_fits(c["mu"])
        grid = np.linspace(0.0, 0.8, 200)
        for j, el in enumerate(els):
            a = axes[i, j]
            f = fits[local.FITTED[el]]
            band = 2.0 * np.asarray(f.error(grid)) / np.asarray(f(grid))
            a.fill_between(grid, 1 - band, 1 + band, color="0.85", label="fit's band (±2σ_r/r)")
            a.axhline(1.0, color="k", lw=0.8)
            for frame, marker in (("xavg", "o"), ("band", "s")):
                d = c["frames"][frame]["elements"].get(el)
                if d is None:
                    continue
                s = d["slabs"]
                reg = np.asarray(s["region"])
                for r, col in COLOURS.items():
                    k = reg == r
                    if not k.any():
                        continue
                    a.errorbar(np.asarray(s["nu"])[k], np.asarray(s["ratio"])[k], yerr=np.asarray(s["err"])[k],
                               fmt=marker, ms=3.5, mfc="none" if frame == "xavg" else col, color=col,
                               elinewidth=0.6, label=f"{r}, {'x-averaged' if frame == 'xavg' else 'band frame'}")
            for frame, ls in (("xavg", "--"), ("band", "-")):
                for reg, v in c["frames"][frame]["cross_check"].get(el, {}).items():
                    d = v["local_vs_dem_calibrated"]
                    a.plot(d["nu_range"], [d["mean"]] * 2, ls, color="k", lw=2.2, alpha=0.7,
                           label=f"study's local stress, {'x-avg' if frame == 'xavg' else 'band'} (region mean)"
                           if reg == "dense" else None)
            a.set_yscale("log")
            a.set_ylim(0.2, 5.0)
            a.set_yticks([0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0])
            a.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
            a.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            a.set_xlim(0.0, 0.8)
            a.set_xlabel("ν (slab area fraction)  [1]")
            a.set_ylabel(LABELS[el])
            a.set_title(f"{case} ({c['frames']['xavg']['closure']}): {el}", fontsize=9)
            if i == 0 and j == 0:
                a.legend(fontsize=6.5, ncol=2, loc="lower left")
    fig.suptitle("Channel slabs (committed study, steady, 4 seeds) over dem-calibrated at the slab's ν, θ.\nPoints: "
                 "P_xy, P_yy = the wall stresses; bars: the study's local-stress ratio per region (dense, dilute)",
                 fontsize=10)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/closure/locality.py")
    ap.add_argument("--out", type=Path, default=ROOT / "analysis" / "closure")
    a = ap.parse_args(argv)
    result = {"what": "channel slabs (committed study) against dem-calibrated at the slab's nu, theta",
              "made_by": {"command": " ".join(["python", "analysis/closure/locality.py",
                                               *(argv if argv is not None else sys.argv[1:])]),
                          "version": shearstudy.__version__},
              "cases": {case: analyse(case, case_inputs(case)) for case in CASES}}
    a.out.mkdir(parents=True, exist_ok=True)

    def plain(o):
        if isinstance(o, np.ndarray):
            return [None if not np.isfinite(v) else float(v) for v in o.tolist()] if o.dtype.kind == "f" else o.tolist()
        if isinstance(o, (np.floating, np.integer, np.bool_)):
            return o.item()
        raise TypeError(type(o))

    (a.out / "locality.json").write_text(json.dumps(result, indent=1, default=plain) + "\n")
    md = markdown(result)
    (a.out / "locality.md").write_text(md + "\n")
    figure(result, a.out / "locality.png")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
