"""The band's undulation against the box length: the DEM, the 2D continuum and the linear theory side by side.

    python analysis/band2d/figure.py      # reads results.json (results.py), writes band2d.png

Left: the undulation amplitude (σ) against L — the DEM's (dem_series.py: one run per L and case, L = 180σ the
committed four seeds; open markers where the run was not yet steady) and the 2D continuum's displaced band at its
largest and at the end of its run (hydro2d.py, dem-calibrated and garzo-dufty).  Right: the growth rate of the
leading box mode k = 2π/L of the linearised 1D steady state (linear.py) for each closure; below zero every mode decays.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).parent
STYLE = {"nonrotational": ("o", "C0"), "rotational": ("s", "C3")}


def main() -> int:
    res = json.loads((HERE / "results.json").read_text())
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2))
    for case, (mk, col) in STYLE.items():
        Ls = sorted((float(L) for L, cs in res["L"].items() if case in cs), key=float)
        dem = [(L, res["L"][f"{L:g}"][case].get("dem")) for L in Ls]
        dem = [(L, d) for L, d in dem if d]
        for L, d in dem:
            ax.plot(L, d["amplitude"], mk, color=col, mfc=col if d["steady"] else "none", ms=8)
        ax.plot([L for L, _ in dem], [d["amplitude"] for _, d in dem], "-", color=col, lw=1, label=f"DEM, {case}")
        for closure, ls in (("dem-calibrated", "--"), ("garzo-dufty", "-.")):
            h = [(L, res["L"][f"{L:g}"][case].get("closures", {}).get(closure, {}).get("hydro2d", {})) for L in Ls]
            h = [(L, x) for L, x in h if "amplitude_max" in x]
            if h:
                ax.plot([L for L, _ in h], [x["amplitude_max"] for _, x in h], mk + ls, color=col, mfc="none", lw=1,
                        label=f"2D continuum, {case}, {closure}: largest")
                ax.plot([L for L, _ in h], [max(x["amplitude"], 1e-3) for _, x in h], mk + ":", color=col, mfc="none",
                        lw=1, alpha=0.6 if closure != "dem-calibrated" else 1.0,
                        label=f"2D continuum, {case}, {closure}: at its end (floor 1e-3)")
        for closure, ls in (("dem-calibrated", "-"), ("garzo-dufty", "--"), ("paper", ":")):
            g = [(L, res["L"][f"{L:g}"][case].get("closures", {}).get(closure, {}).get("linear", {}).get("growth_at_box_mode"))
                 for L in Ls]
            g = [(L, v) for L, v in g if v is not None]
            if g:
                bx.plot([L for L, _ in g], [v for _, v in g], mk + ls, color=col, label=f"{case}, {closure}")
    ax.set_yscale("log")
    for a in (ax, bx):
        a.set_xscale("log", base=2)
        a.set_xticks([90, 180, 360], ["90", "180", "360"])
    ax.set_xlabel("box length L [σ]")
    ax.set_ylabel("undulation amplitude [σ]")
    ax.set_title("Band undulation: DEM (filled: steady) and 2D continuum", fontsize=9)
    ax.legend(fontsize=6.5, loc="lower right")
    bx.axhline(0.0, color="k", lw=0.8)
    bx.set_xlabel("box length L [σ]")
    bx.set_ylabel("growth rate of the box mode k = 2π/L [1/(2σ/U)]")
    bx.set_title("Linear stability of the 1D steady state", fontsize=9)
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "band2d.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
