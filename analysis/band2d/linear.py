"""Linear stability of the 1D steady channel to perturbations ∝ exp(i k x + s t).

For the paper's two cases (Δ = 180σ, ν̄ = 0.121, φ = 0.2, Φ = 0.24, the e each scene's theory uses:
closed-form ē, Eq. (12) with friction; `shearstudy.contact.theory_restitution`) and the closures
`dem-calibrated` (at the case's friction; docs/closures.md §7), `garzo-dufty` and `paper`: the 1D hydro's discrete steady state (full model), the k = 0 spectrum (the mass mode
and the slowest decaying one), the leading mode's growth rate and phase speed against k, the most unstable k,
and the box modes k = 2π/L for L ∈ {90, 180, 360}σ.  Method: `shearstudy.theory.hydro2d.stability`.

    python analysis/band2d/linear.py [--h 2] [--hx 0.5]      # writes linear.json, linear.md, linear.png here

Units: k in 1/σ, wavelength and L in σ, growth rate in 1/(2σ/U), phase speed in U/2 (channel frame).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import shearstudy  # noqa: E402
from shearstudy.theory.hydro2d import stability as stb  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from hydro2d import CASES, paper_line  # noqa: E402

HERE = Path(__file__).parent
CLOSURES = ("dem-calibrated", "garzo-dufty", "paper")
BOXES = (90.0, 180.0, 360.0)
UNITS = {"k": "1/sigma", "wavelength": "sigma", "L": "sigma", "growth": "1/(2 sigma/U)", "phase_speed": "U/2 (channel frame)",
         "y": "sigma"}


def case(name: str, closure: str, h: float, hx: float, ks) -> dict:
    t0 = time.perf_counter()
    sc, line = paper_line(name, closure, h)
    e = line.e
    stb.steady_base(line, sc.box.nubar)
    op = stb.operator(line, hx=hx)
    zero = stb.spectrum(op, 0.0)
    disp = stb.dispersion(op, ks)
    best = stb.most_unstable(op, float(ks[1]), float(ks[-1]), n=len(ks) - 1)
    best["phase_speed"] = abs(best["phase_speed"])
    boxes = {}
    for L in BOXES:
        m = stb.spectrum(op, 2 * np.pi / L, vectors=True)[0]
        # the box allows k = 2πm/L only: the most unstable of those, m up to the scan's largest k
        allowed = [(stb.spectrum(op, 2 * np.pi * j / L)[0].growth, j) for j in range(1, int(ks[-1] * L / (2 * np.pi)) + 1)]
        g_best, j_best = max(allowed)
        boxes[f"{L:g}"] = {"growth": m.growth, "phase_speed": abs(m.phase_speed), "parity": m.parity(), "grows": m.growth > 0,
                           "most_unstable_allowed": {"m": j_best, "wavelength": L / j_best, "growth": g_best}}
    return {"e": e, "nubar": sc.box.nubar, "height": sc.box.height, "h": line.h, "hx": op.hx,
            "base": {"y": line.y.tolist(), "nu": line.field("nu").tolist(), "theta": line.field("theta").tolist(),
                     "ux": line.field("ux").tolist(), "nu_centre": line.at_centre("nu"),
                     "nu_wall_cell": float(line.field("nu")[-1])},
            "k0": {"mass_mode": zero[0].s.real, "slowest_decay": zero[1].s.real,
                   "largest_other_growth": max(m.s.real for m in zero[1:])},
            "curve": {"k": disp["k"].tolist(), "growth": disp["growth"].tolist(),
                      "phase_speed": np.abs(disp["phase_speed"]).tolist(), "parity": disp["parity"].tolist()},
            "band_transient": band_transient(name, closure, h),
            "most_unstable": best, "boxes": boxes, "seconds": time.perf_counter() - t0}


def band_transient(name: str, closure: str, h: float) -> dict:
    """A central band imposed by hand in the 1D hydro, ν ∝ 0.03 + exp(−y²/(2·10²)) at the channel mean,
    θ = 10⁻³/p(ν), u_x = 0.8 tanh(y/30): ν at the centre and at the wall cell against time, to t = 10⁶."""
    from shearstudy.theory import kinetic
    from shearstudy.theory.hydro import integrate
    from shearstudy.theory.hydro.solve import Settings

    sc, line = paper_line(name, closure, h)
    e = line.e
    y = line.y
    nu = 0.03 + np.exp(-y**2 / (2 * 10.0**2))
    nu *= sc.box.nubar / nu.mean()
    line.set_state(nu=nu, ux=0.8 * np.tanh(y / 30.0), uy=0.0, theta=1e-3 / kinetic.p(nu, e))
    run = integrate(line, 0.0, times=(1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6), settings=Settings(h=line.h, dt_max=2000.0))
    return {"t": [o["t"] for o in run.outputs], "nu_centre": [o["nu0"] for o in run.outputs],
            "nu_wall_cell": [float(st["nu"][-1]) for st in run.states]}


def table(res: dict) -> str:
    lines = ["# Linear stability of the 1D steady channel", "",
             f"Command: `{res['command']}` (shearstudy {res['version']}).  Units: {', '.join(f'{k} {v}' for k, v in UNITS.items())}.",
             "Growth rate and phase speed are those of the leading mode (largest Re s) at each k; its phase speed is "
             "given as |c| (the wall modes come in mirror pairs ±c, docs/physics.md §11).  'Most unstable λ' is the "
             "largest leading growth over the scan 2π/2000 ≤ k ≤ 2π/10 (at its edge: the growth still rises towards k → 0).", "",
             "| case | closure | e | ν centre | ν wall cell | k = 0: mass mode, slowest decay | most unstable λ | its growth | "
             + " | ".join(f"growth at L = {L:g}" for L in BOXES) + " | " + " | ".join(f"c at L = {L:g}" for L in BOXES) + " |",
             "|---|---|---|---|---|---|---|---|" + "---|" * (2 * len(BOXES))]
    for key, c in res["cases"].items():
        name, closure = key.split("/")
        mu = c["most_unstable"]
        edge = " (edge of scan)" if mu["at_edge"] else ""
        lines.append(f"| {name} | {closure} | {c['e']:.4f} | {c['base']['nu_centre']:.4f} | {c['base']['nu_wall_cell']:.4f} | "
                     f"{c['k0']['mass_mode']:.1e}, {c['k0']['slowest_decay']:.2e} | {mu['wavelength']:.1f}{edge} | "
                     f"{mu['growth']:.3e} | " + " | ".join(f"{c['boxes'][f'{L:g}']['growth']:.3e}" for L in BOXES) + " | "
                     + " | ".join(f"{c['boxes'][f'{L:g}']['phase_speed']:+.3f}" for L in BOXES) + " |")
    conv = res["convergence"]["growth_at_box_mode"]
    lines += ["", f"Grid convergence ({res['convergence']['case']}): leading growth at the box modes.", "",
              "| grid | " + " | ".join(f"L = {L:g}" for L in BOXES) + " |", "|---|" + "---|" * len(BOXES)]
    lines += [f"| {g} | " + " | ".join(f"{v[f'{L:g}']:.4e}" for L in BOXES) + " |" for g, v in conv.items()]
    lines += ["", "A central band imposed by hand in 1D (`band_transient`): ν at the centre / at the wall cell against t.", "",
              "| case | closure | " + " | ".join(f"t = {t:g}" for t in next(iter(res["cases"].values()))["band_transient"]["t"]) + " |",
              "|---|---|" + "---|" * len(next(iter(res["cases"].values()))["band_transient"]["t"])]
    for key, c in res["cases"].items():
        b = c["band_transient"]
        lines.append(f"| {key.replace('/', ' | ')} | " + " | ".join(f"{a:.3f} / {w:.3f}" for a, w in zip(b["nu_centre"], b["nu_wall_cell"])) + " |")
    return "\n".join(lines) + "\n"


def figure(res: dict, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for key, c in res["cases"].items():
        k = np.array(c["curve"]["k"])
        ax[0].plot(k[1:], c["curve"]["growth"][1:], label=key)
        ax[1].plot(k[1:], c["curve"]["phase_speed"][1:], label=key)
    for a in ax:
        for L in BOXES:
            a.axvline(2 * np.pi / L, color="0.8", lw=0.8)
        a.set_xscale("log")
        a.set_xlabel(r"$k_x$ (1/$\sigma$); grey: $2\pi/L$, L = 90, 180, 360 $\sigma$")
    ax[0].axhline(0, color="k", lw=0.6)
    ax[0].set_yscale("symlog", linthresh=1e-5)
    ax[0].set_ylabel(r"growth rate Re $s$ (1/(2$\sigma$/U))")
    ax[1].set_ylabel(r"phase speed $|$Im $s|/k_x$ (U/2)")
    ax[0].legend(fontsize=7)
    ax[0].set_title("leading mode: growth")
    ax[1].set_title("leading mode: phase speed")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def convergence(h: float, hx: float) -> dict:
    """The box-mode growth rates of nonrotational/garzo-dufty on the y grid h and h/2 and with h_x and h_x/2."""
    out = {}
    for hh, hhx in ((h, hx), (h / 2, hx), (h, hx / 2)):
        sc, line = paper_line("nonrotational", "garzo-dufty", hh)
        stb.steady_base(line, sc.box.nubar)
        op = stb.operator(line, hx=hhx)
        out[f"h={hh:g},hx={hhx:g}"] = {f"{L:g}": stb.spectrum(op, 2 * np.pi / L)[0].growth for L in BOXES}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=2.0, help="y spacing, sigma")
    ap.add_argument("--hx", type=float, default=0.5, help="x spacing of the discrete operator, sigma")
    ap.add_argument("--nk", type=int, default=25)
    ap.add_argument("--out", default=str(HERE))
    args = ap.parse_args(argv)
    ks = np.concatenate([[0.0], np.geomspace(2 * np.pi / 2000.0, 2 * np.pi / 10.0, args.nk)])
    res = {"command": "python analysis/band2d/linear.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "version": shearstudy.__version__, "units": UNITS, "cases": {}}
    for name in CASES:
        for closure in CLOSURES:
            res["cases"][f"{name}/{closure}"] = case(name, closure, args.h, args.hx, ks)
            print(name, closure, res["cases"][f"{name}/{closure}"]["most_unstable"], flush=True)
    res["convergence"] = {"case": "nonrotational/garzo-dufty", "growth_at_box_mode": convergence(args.h, args.hx)}
    out = Path(args.out)
    (out / "linear.json").write_text(json.dumps(res, indent=1, default=float))
    (out / "linear.md").write_text(table(res))
    figure(res, out / "linear.png")


if __name__ == "__main__":
    main()
