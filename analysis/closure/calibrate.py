"""The `dem-calibrated` closure's calibration file, from the ratios measured in homogeneous shear.

    python analysis/closure/calibrate.py        # reads analysis/closure/homogeneous.json (sweep.py report)

For each contact law and each of p, η, Γ: the ratio r = measured / `enskog` closure at the measured ν and θ of every
point of either box size that is steady, balances energy and is nearly uniform (:func:`usable`); points at the same
ν (two box sizes) are combined with inverse-variance weights.  The closure reads r(ν) as the shape-preserving
piecewise cubic through (0, 1) and these knots (shearstudy.calibration.RatioFit): the dilute limit is Enskog's
(Chapman–Enskog at low density) by construction, the curve has a continuous slope (α′ = dp/dν of the steady
theory needs one) and does not overshoot between knots; beyond the densest knot it is held.  (Polynomials
1 + Σ a_k ν^k fitted to the same points needed order 5 to follow the drop at ν ≥ 0.7, and then swung by 5–10 %
between ν = 0 and the first knot, where there is no measurement.)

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


def main() -> None:
    from shearstudy import __version__, calibration

    src = json.loads((HERE / "homogeneous.json").read_text())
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
        laws[key] = entry
    doc = {"format": calibration.CLOSURE_FORMAT, "format_version": 1,
           "what": "ratios of p, eta and the loss rate measured in steady, nearly uniform homogeneous shear "
                   "(Lees-Edwards) to the enskog closure at the measured nu and theta; r(nu) is the PCHIP curve "
                   "through (0, 1) and these knots, held beyond the last; kappa, lambda and xi are the enskog "
                   "closure's (not measured)",
           "made_by": {"command": "python analysis/closure/calibrate.py", "version": __version__,
                       "source": "analysis/closure/homogeneous.json", "sweep_commands": src["commands"],
                       "sweep_version": src["version"]},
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

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    grid = np.linspace(0.0, 0.8, 161)
    for key, entry in laws.items():
        for ax, name in zip(axes, calibration.CLOSURE_RATIOS):
            f = calibration.RatioFit(tuple(entry[name]["nu"]), tuple(entry[name]["r"]), tuple(entry[name]["err"]))
            line, = ax.plot(grid, f(grid), label=f"{key} (e = {entry['e']:.3f})")
            ax.fill_between(grid, f(grid) - f.error(grid), f(grid) + f.error(grid), color=line.get_color(), alpha=0.25)
            ax.errorbar(f.nu[1:], f.r[1:], f.err[1:], fmt="o", color=line.get_color(), ms=3, capsize=2)
    for ax, name in zip(axes, ("p / p_enskog", "η / η_enskog", "Γ / Γ_enskog")):
        ax.axhline(1, color="k", lw=0.5)
        ax.set(xlabel="ν (area fraction)", ylabel=name + " at the measured ν, θ")
        ax.legend(fontsize=8)
    fig.suptitle("dem-calibrated: measured over enskog in homogeneous shear (knots) and the PCHIP curves through (0, 1)")
    fig.tight_layout()
    fig.savefig(HERE / "calibration.png", dpi=110)


if __name__ == "__main__":
    main()
