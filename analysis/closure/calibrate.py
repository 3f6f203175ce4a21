"""Fit the ratios measured in homogeneous shear and write the `dem-calibrated` closure's calibration file.

    python analysis/closure/calibrate.py        # reads analysis/closure/homogeneous.json (sweep.py report)

For each contact law and each of p, η, Γ: the ratio r = measured / `enskog` closure at the measured ν and θ of every
point of either box size that is steady, balances energy and is nearly uniform (:func:`usable`), fitted by weighted
least squares as

    r(ν) = 1 + Σ_{k=1}^{K} a_k ν^k,   K = 3 (fewer with fewer points),

so that the dilute limit is the Enskog (Chapman–Enskog at low density) value by construction.  The covariance of
the a_k is scaled by χ²/dof when that exceeds 1 (the scatter of the points about the fit, not only their errors).
The fit is used for ν ≤ the densest point fitted and held at its value beyond (shearstudy.calibration.RatioFit).
Writes shearstudy/data/closure-dem.json with the command, the package version and the points it used.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
OUT = REPO / "shearstudy" / "data" / "closure-dem.json"
K_MAX = 3
LAWS = {"nonrotational": "mu=0", "rotational": "mu=0.2"}


#: the largest departures from flat (relative, shearstudy.study.homogeneous) of a point the fit uses: the box
#: averages of the stresses are the constitutive functions at the box's ν, θ, γ̇ up to second order in these
#: (the shear stress is uniform in y, so the box η is the harmonic mean of the local ones), a few 1e-3 here
MAX_DEPARTURE = {"nu": 0.05, "ux_minus_shear": 0.05, "theta": 0.10}


def usable(p: dict) -> bool:
    """Steady, with the energy balance closed within 3 errors, and nearly uniform (:data:`MAX_DEPARTURE`)."""
    if not p.get("steady") or "ratios" not in p:
        return False
    w, we = p["measured"]["work_over_loss"]
    u = p["uniformity"]
    return abs(w - 1) <= 3 * we and all(u[k]["max_relative"] <= v for k, v in MAX_DEPARTURE.items())


def fit(nu, r, err, K):
    """Weighted least squares of r − 1 = Σ a_k ν^k; (coeffs, cov, chi2/dof)."""
    A = np.stack([nu ** (k + 1) for k in range(K)], axis=1) / err[:, None]
    b = (r - 1.0) / err
    coeffs, *_ = np.linalg.lstsq(A, b, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    dof = max(1, len(nu) - K)
    chi2 = float(np.sum((A @ coeffs - b) ** 2) / dof)
    return coeffs, cov * max(1.0, chi2), chi2


def main() -> None:
    from shearstudy import __version__, calibration

    src = json.loads((HERE / "homogeneous.json").read_text())
    laws = {}
    for law, key in LAWS.items():
        pts = [p for key, rows in src["points"].items() if key.split("-N")[0] == law for p in rows if usable(p)]
        if len(pts) < 2:
            print(f"{law}: {len(pts)} steady uniform points, not fitted", file=sys.stderr)
            continue
        nu = np.array([p["nu"] for p in pts])
        entry = {"mu": pts[0]["mu"], "e": pts[0]["e"], "points_nu": nu.tolist()}
        for name in calibration.CLOSURE_RATIOS:
            r = np.array([p["ratios"]["enskog"][name][0] for p in pts])
            err = np.array([p["ratios"]["enskog"][name][1] for p in pts])
            K = min(K_MAX, len(nu) - 1)
            a, cov, chi2 = fit(nu, r, err, K)
            entry[name] = {"coeffs": a.tolist(), "cov": cov.tolist(), "chi2_dof": chi2, "nu_max": float(nu.max()),
                           "measured": r.tolist(), "measured_err": err.tolist()}
        laws[key] = entry
    doc = {"format": calibration.CLOSURE_FORMAT, "format_version": 1,
           "what": "ratios of p, eta and the loss rate measured in steady uniform homogeneous shear (Lees-Edwards) "
                   "to the enskog closure at the measured nu and theta; r(nu) = 1 + sum_k a_k nu^k (k = 1..K), "
                   "held at r(nu_max) beyond nu_max; kappa, lambda and xi are the enskog closure's (not measured)",
           "made_by": {"command": "python analysis/closure/calibrate.py", "version": __version__,
                       "source": "analysis/closure/homogeneous.json", "sweep_commands": src["commands"],
                       "sweep_version": src["version"]},
           "laws": laws}
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT}: " + ", ".join(f"{k} ({len(v['points_nu'])} points)" for k, v in laws.items()))


if __name__ == "__main__":
    main()
