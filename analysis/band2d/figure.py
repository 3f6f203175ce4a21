"""The band's undulation against the box length: the DEM, the 2D continuum and the linear theory side by side.

    python analysis/band2d/figure.py      # reads results.json (results.py), writes band2d.png

Left: the undulation amplitude (σ) against L — the DEM's (dem_series.py: one run per L and case, L = 180σ the
committed four seeds; open markers where the run was not yet steady) and the 2D continuum's displaced band, with
the best closure run at each L (results.py's ``closure``), at its largest and at the end of its run (hydro2d.py).
Middle: the growth rate of the leading box mode k = 2π/L of the linearised 1D steady state (linear.py) for each
closure; below zero every mode decays.  Right: time scales (2σ/U) — how long the DEM's undulation lasts (twice
the relaxation time of its amplitude, the decay time of a damped mode whose amplitude fluctuates:
``amplitude_relaxation``), the 2D continuum's displaced band's 1/e time, and 1/|growth| of the linear box mode.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).parent
STYLE = {"nonrotational": ("o", "C0"), "rotational": ("s", "C3")}
LINEAR = (("dem-calibrated", "-"), ("garzo-dufty", "--"), ("paper", ":"))


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def main() -> int:
    res = json.loads((HERE / "results.json").read_text())
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(14, 4.4))
    for case, (mk, col) in STYLE.items():
        Ls = sorted(float(L) for L, cs in res["L"].items() if case in cs)
        entry = {L: res["L"][f"{L:g}"][case] for L in Ls}
        dem = [(L, e["dem"]) for L, e in entry.items() if "dem" in e]
        for L, d in dem:
            ax.plot(L, d["amplitude"], mk, color=col, mfc=col if d["steady"] else "none", ms=8)
        ax.plot([L for L, _ in dem], [d["amplitude"] for _, d in dem], "-", color=col, lw=1.2, label=f"DEM, {case}")
        h = [(L, e["hydro2d"], e["closure"]) for L, e in entry.items() if "hydro2d" in e]
        if h:
            names = sorted({c for _, _, c in h})
            ax.plot([L for L, _, _ in h], [x["amplitude_max"] for _, x, _ in h], mk + "--", color=col, mfc="none", lw=1,
                    label=f"2D continuum ({'/'.join(names)}), {case}: largest")
            ax.plot([L for L, _, _ in h], [max(x["amplitude"], 1e-3) for _, x, _ in h], mk + ":", color=col, mfc="none",
                    lw=1, label=f"2D continuum, {case}: at its end (floor 10⁻³)")
        for closure, ls in LINEAR:
            g = [(L, e.get("closures", {}).get(closure, {}).get("linear", {}).get("growth_at_box_mode")) for L, e in entry.items()]
            g = [(L, v) for L, v in g if v is not None]
            if g:
                bx.plot([L for L, _ in g], [v for _, v in g], mk + ls, color=col, label=f"{case}, {closure}")
        # time scales
        tr = [(L, 2 * d["amplitude_relaxation"], 2 * d["amplitude_relaxation_err"]) for L, d in dem
              if _finite(d.get("amplitude_relaxation")) and _finite(d.get("amplitude_relaxation_err"))]
        if tr:
            cx.errorbar([L for L, _, _ in tr], [v for _, v, _ in tr], yerr=[e for _, _, e in tr], fmt=mk + "-", color=col,
                        ms=8, capsize=3, label=f"DEM, {case}: 2 × amplitude relaxation (± its error)")
        hd = [(L, x["decay_time"]) for L, x, _ in h if _finite(x.get("decay_time"))]
        if hd:
            cx.plot([L for L, _ in hd], [v for _, v in hd], mk + "--", color=col, mfc="none",
                    label=f"2D continuum, {case}: displaced band's 1/e time")
        lt = [(L, -1.0 / e["linear"]["growth_at_box_mode"]) for L, e in entry.items()
              if "linear" in e and e["linear"]["growth_at_box_mode"] < 0]
        if lt:
            cx.plot([L for L, _ in lt], [v for _, v in lt], mk + ":", color=col, mfc="none",
                    label=f"linear box mode, {case}: 1/|growth|")
    for a in (ax, bx, cx):
        a.set_xscale("log", base=2)
        a.set_xticks([90, 180, 360], ["90", "180", "360"])
        a.set_xlabel("box length L [σ]")
    ax.set_yscale("log")
    ax.set_ylabel("undulation amplitude [σ]")
    ax.set_title("Band undulation: DEM (filled: steady) and 2D continuum", fontsize=9)
    ax.legend(fontsize=6, loc="lower right")
    bx.axhline(0.0, color="k", lw=0.8)
    bx.set_ylabel("growth rate of the box mode k = 2π/L [1/(2σ/U)]")
    bx.set_title("Linear stability of the 1D steady state", fontsize=9)
    bx.legend(fontsize=6.5)
    cx.set_yscale("log")
    cx.set_ylabel("time scale [2σ/U]")
    cx.set_title("How long an undulation lasts", fontsize=9)
    cx.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(HERE / "band2d.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
