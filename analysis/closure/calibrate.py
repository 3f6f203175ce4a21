"""The `dem-calibrated` closure's calibration file, from the ratios measured in homogeneous shear.

    python analysis/closure/calibrate.py        # reads analysis/closure/homogeneous.json (sweep.py report)
                                                # and analysis/closure/conductivity.json (conductivity.py report)

For each contact law and each of p, η, Γ: the ratio r = measured / `enskog` closure at the measured ν and θ of every
point of either box size that is steady, balances energy and is nearly uniform (:func:`usable`); points at the same
ν (two box sizes) are combined with inverse-variance weights.  The closure reads r(ν) as the shape-preserving
piecewise cubic through (0, 1) and these knots (shearstudy.calibration.RatioFit): the dilute limit is Enskog's
(Chapman–Enskog at low density) by construction, the curve has a continuous slope (α′ = dp/dν of the steady
theory needs one) and does not overshoot between knots; beyond the densest knot it is held.  (Polynomials
1 + Σ a_k ν^k fitted to the same points needed order 5 to follow the drop at ν ≥ 0.7, and then swung by 5–10 %
between ν = 0 and the first knot, where there is no measurement.)

κ and λ (Eq. 22) cannot be measured in homogeneous shear (no heat flux); they come from the bulk of small sheared
channels (analysis/closure/conductivity.py): per ν bin, a = κ/κ_E and b = λ/λ_E fitted to the measured q_y.
:func:`conduction_knots` turns those bins into knots of the same PCHIP form through (0, 1): κ's from a where b is
determined in the bin, else from a₁ (b held at 1, i.e. λ = λ_E); λ's only when b is determined in every bin with
slabs (else λ stays enskog's, and the file says so).  Bins with fewer than 3 stencils are skipped.

Writes shearstudy/data/closure-dem.json with the command, the package version and the points it used, and
analysis/closure/calibration.png (the knots and curves with their bands).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
OUT = REPO / "shearstudy" / "data" / "closure-dem.json"
LAWS = {"nonrotational": "mu=0", "rotational": "mu=0.2"}
#: the largest departures from flat (relative, shearstudy.study.homogeneous) of a point that is used: the box
#: averages of the stresses are the constitutive functions at the box's ν, θ, γ̇ up to second order in these
#: (the shear stress is uniform in y, so the box's η is the harmonic mean of the local ones): ≲ 1 %
MAX_DEPARTURE = {"nu": 0.10, "ux_minus_shear": 0.10, "theta": 0.15}


def usable(p: dict) -> bool:
    """Steady, with the energy balance closed within 3 errors, and nearly uniform (:data:`MAX_DEPARTURE`)."""
    if not p.get("steady") or "ratios" not in p:
        return False
    w, we = p["measured"]["work_over_loss"]
    u = p["uniformity"]
    return abs(w - 1) <= 3 * we and all(u[k]["max_relative"] <= v for k, v in MAX_DEPARTURE.items())


def knots(pts: list[dict], name: str) -> tuple[list, list, list]:
    """(ν, r, err) with (0, 1, 0) first and the points at one ν combined by inverse-variance weights."""
    by_nu: dict[float, list] = {}
    for p in pts:
        by_nu.setdefault(p["nu"], []).append(p["ratios"]["enskog"][name])
    nu, r, err = [0.0], [1.0], [0.0]
    for x in sorted(by_nu):
        v = np.array(by_nu[x], float)
        w = 1.0 / v[:, 1] ** 2
        nu.append(float(x))
        r.append(float(np.sum(w * v[:, 0]) / np.sum(w)))
        err.append(float(1.0 / np.sqrt(np.sum(w))))
    return nu, r, err


def conduction_knots(bins: list[dict]) -> tuple[dict | None, dict | None, str]:
    """(κ knots, λ knots or None, how) from the ν bins of conductivity.json (module docstring): each knots dict
    {"nu", "r", "err"} starts at (0, 1, 0)."""
    rows = [b for b in bins if b["n"] >= 3 and np.isfinite(b["a1"])]
    if not rows:
        return None, None, "no bin with 3 stencils: kappa and lambda are enskog's"
    lam_ok = all(b["b_determined"] for b in rows)
    kappa = {"nu": [0.0], "r": [1.0], "err": [0.0]}
    for b in rows:
        a, ae = (b["a"], b["a_err"]) if b["b_determined"] else (b["a1"], b["a1_err"])
        kappa["nu"].append(float(b["nu_mean"]))
        kappa["r"].append(float(a))
        kappa["err"].append(float(ae))
    lam = None
    if lam_ok:
        lam = {"nu": [0.0] + [float(b["nu_mean"]) for b in rows], "r": [1.0] + [float(b["b"]) for b in rows],
               "err": [0.0] + [float(b["b_err"]) for b in rows]}
    n_b = sum(b["b_determined"] for b in rows)
    how = (f"kappa from a (b free) in the {n_b} bins where b is determined, from a1 (lambda = lambda_enskog) in the "
           f"other {len(rows) - n_b}; " + ("lambda measured in every bin" if lam_ok else
                                          "lambda not determined in every bin: lambda is enskog's"))
    return kappa, lam, how


def main() -> None:
    from shearstudy import __version__, calibration

    src = json.loads((HERE / "homogeneous.json").read_text())
    cond_file = HERE / "conductivity.json"
    cond = json.loads(cond_file.read_text()) if cond_file.exists() else {"laws": {}}
    laws = {}
    for law, key in LAWS.items():
        pts = [p for k, rows in src["points"].items() if k.split("-N")[0] == law for p in rows if usable(p)]
        if len(pts) < 2:
            print(f"{law}: {len(pts)} usable points, not calibrated", file=sys.stderr)
            continue
        entry = {"mu": pts[0]["mu"], "e": pts[0]["e"],
                 "points": [{"nu": p["nu"], "N": p["N"]} for p in sorted(pts, key=lambda p: (p["nu"], p["N"]))]}
        for name in calibration.CLOSURE_RATIOS:
            nu, r, err = knots(pts, name)
            entry[name] = {"nu": nu, "r": r, "err": err}
        kappa, lam, how = conduction_knots((cond["laws"].get(law) or {}).get("bins", []))
        if kappa is not None:
            entry["kappa"] = kappa
        if lam is not None:
            entry["lam"] = lam
        entry["conduction"] = how
        laws[key] = entry
    doc = {"format": calibration.CLOSURE_FORMAT, "format_version": 1,
           "what": "ratios of p, eta and the loss rate measured in steady, nearly uniform homogeneous shear "
                   "(Lees-Edwards) to the enskog closure at the measured nu and theta; r(nu) is the PCHIP curve "
                   "through (0, 1) and these knots, held beyond the last; kappa (and lambda where 'lam' is "
                   "present) over the enskog closure's from the heat flux of small sheared channels "
                   "(conductivity.json), same curve form; xi, and lambda where absent, are the enskog closure's "
                   "(not measured); 'conduction' says per law how kappa and lambda were taken",
           "made_by": {"command": "python analysis/closure/calibrate.py", "version": __version__,
                       "source": "analysis/closure/homogeneous.json", "sweep_commands": src["commands"],
                       "sweep_version": src["version"],
                       "conduction_source": "analysis/closure/conductivity.json",
                       "conduction_commands": cond.get("commands"), "conduction_version": cond.get("version")},
           "laws": laws}
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    figure(laws)
    print(f"wrote {OUT}: " + ", ".join(f"{k} ({len(v['points'])} points)" for k, v in laws.items()))


def figure(laws: dict) -> None:
    """analysis/closure/calibration.png: the knots and each curve with its one-error band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shearstudy import calibration

    names = calibration.CLOSURE_RATIOS + calibration.CLOSURE_OPTIONAL
    labels = ("p / p_enskog", "η / η_enskog", "Γ / Γ_enskog", "κ / κ_enskog", "λ / λ_enskog")
    fig, axes = plt.subplots(1, 5, figsize=(21, 4))
    grid = np.linspace(0.0, 0.8, 161)
    for key, entry in laws.items():
        for ax, name in zip(axes, names):
            if name not in entry:
                continue
            f = calibration.RatioFit(tuple(entry[name]["nu"]), tuple(entry[name]["r"]), tuple(entry[name]["err"]))
            line, = ax.plot(grid, f(grid), label=f"{key} (e = {entry['e']:.3f})")
            ax.fill_between(grid, f(grid) - f.error(grid), f(grid) + f.error(grid), color=line.get_color(), alpha=0.25)
            ax.errorbar(f.nu[1:], f.r[1:], f.err[1:], fmt="o", color=line.get_color(), ms=3, capsize=2)
    for ax, name, label in zip(axes, names, labels):
        ax.axhline(1, color="k", lw=0.5)
        where = "homogeneous shear" if name in calibration.CLOSURE_RATIOS else "sheared channels"
        ax.set(xlabel="ν (area fraction)", ylabel=label + f" [1] ({where})")
        if name == "lam" and not any("lam" in e for e in laws.values()):
            ax.text(0.5, 0.5, "not determined:\nλ = λ_enskog", transform=ax.transAxes, ha="center", va="center")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle("dem-calibrated: measured over enskog (knots) and the PCHIP curves through (0, 1); "
                 "p, η, Γ in homogeneous shear, κ, λ in sheared channels")
    fig.tight_layout()
    fig.savefig(HERE / "calibration.png", dpi=110)


if __name__ == "__main__":
    main()
