"""2D hydrodynamics of the paper's channel at box lengths L: does a dense band undulate?

Two starts, both with 2 % multiplicative noise on ν (Π rescaled so that p(ν)θ is kept; numpy seed 1):

* ``steady``: the 1D hydro's discrete steady state (``analysis/band2d/linear.py``'s base; linearly stable at every k);
* ``band``: a central band imposed by hand (``--displace A``: shifted by A sin(2πx/L) column by column), ν ∝ 0.03 + exp(−y²/(2·10²)) at the channel mean, θ = 10⁻³/p(ν),
  u_x = 0.8 tanh(y/30), run in 1D to t = ``--t-band`` (the band is a transient of the 1D continuum: it
  dissolves into the steady state by t ~ 10⁵), then copied into every column.

Each run goes to ``--t-end`` by BDF2 with steps growing ×1.3 from 1 up to ``--dt-max``.  Measured on the kept
states with the DEM's centreline finder (``shearstudy.theory.hydro2d.measure``, via ``shearstudy.bandline``):
whether a band is found, its mean height, amplitude (½ peak-to-peak of y_c, σ), wavelength (L over the dominant
mode, σ) and the drift of the first mode along x (U/2, over the states whose amplitude is ≥ 0.1σ), plus the size of the x-structure,
max |ν − ⟨ν⟩_x|, against time.

    python analysis/band2d/hydro2d.py --case nonrotational --closure garzo-dufty --start steady --L 180

writes ``hydro2d-CASE-CLOSURE-START-L.json`` here (compact: the series of the measures, not the fields).
Units: σ, 2σ/U, U/2.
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
from shearstudy import contact, paper, scene  # noqa: E402
from shearstudy.theory import kinetic  # noqa: E402
from shearstudy.theory.closure_names import friction_params  # noqa: E402
from shearstudy.theory.hydro import HydroSystem, integrate as integrate_1d  # noqa: E402
from shearstudy.theory.hydro.solve import Settings  # noqa: E402
from shearstudy.theory.hydro2d import stability as stb  # noqa: E402
from shearstudy.theory.hydro2d.equations import Hydro2D  # noqa: E402
from shearstudy.theory.hydro2d.measure import band_of  # noqa: E402
from shearstudy.theory.hydro2d.solve import integrate  # noqa: E402

HERE = Path(__file__).parent
CASES = {"nonrotational": "paper-nonrotational", "rotational": "paper-rotational"}


def paper_line(case: str, closure: str, h: float):
    """The paper case's scene and its 1D hydro (full model, the paper's wall constants φ, Φ) with ``closure``,
    read at the case's own friction where the closure takes one (``dem-calibrated``, ``measured-cooling``), on
    a y grid of spacing ``h`` (σ): ``(scene, line)``."""
    sc = scene.load(CASES[case])
    e = contact.theory_restitution(sc.contact_law)["e"]
    params = friction_params(sc.contact_law.mu_effective).get(closure)
    return sc, HydroSystem(sc.box.height, h, e, model="full", phi=paper.PHI, Phi=paper.PHI_HARD, closure=closure,
                           closure_params=params)


def base_line(case: str, closure: str, h: float, start: str, t_band: float) -> HydroSystem:
    sc, line = paper_line(case, closure, h)
    e = line.e
    if start == "steady":
        return stb.steady_base(line, sc.box.nubar)
    y = line.y
    nu = 0.03 + np.exp(-y**2 / (2 * 10.0**2))
    nu *= sc.box.nubar / nu.mean()
    line.set_state(nu=nu, ux=0.8 * np.tanh(y / 30.0), uy=0.0, theta=1e-3 / kinetic.p(nu, e))
    integrate_1d(line, 0.0, times=(t_band,), settings=Settings(h=line.h, dt_max=50.0))
    return line


def measures(box: Hydro2D, t: float) -> dict:
    b = band_of(box)
    nu = box.val[0]
    return {"t": t, "has_band": bool(b["has_band"]), "mean": b["mean"], "amplitude": b["amplitude"],
            "wavelength": b["wavelength"], "dominant_mode": b["dominant_mode"], "contrast": b["contrast"],
            "mode_phase": [float(np.angle(c)) for c in b["modes"]] if b["has_band"] else [],
            "x_structure": float(np.max(np.abs(nu - nu.mean(axis=0, keepdims=True)))),
            "nu_max": float(nu.max())}


RESOLVED = 0.1  # σ: a centreline amplitude below this is not a band shape the finder tells from noise


def drift(rows, L) -> float:
    """−d(arg c₁)/dt / k₁ of the first mode over the kept states whose amplitude is at least RESOLVED (U/2); NaN
    with fewer than two of them."""
    ok = [r for r in rows if r["has_band"] and r["amplitude"] >= RESOLVED and r["mode_phase"]]
    if len(ok) < 2:
        return float("nan")
    ph = np.unwrap([r["mode_phase"][0] for r in ok])
    return float(-np.polyfit([r["t"] for r in ok], ph, 1)[0] / (2 * np.pi / L))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES), default="nonrotational")
    ap.add_argument("--closure", default="garzo-dufty")
    ap.add_argument("--start", choices=("steady", "band"), default="steady")
    ap.add_argument("--L", type=float, default=180.0, help="box length, sigma")
    ap.add_argument("--h", type=float, default=2.0, help="y spacing, sigma")
    ap.add_argument("--hx", type=float, default=6.0, help="x spacing, sigma (the DEM finder's column width)")
    ap.add_argument("--t-band", type=float, default=3000.0)
    ap.add_argument("--t-end", type=float, default=5000.0)
    ap.add_argument("--dt-max", type=float, default=100.0)
    ap.add_argument("--keep", type=float, default=100.0, help="keep a state every this many time units")
    ap.add_argument("--displace", type=float, default=0.0,
                    help="shift the 1D profiles of column x by this amplitude times sin(2 pi x/L), sigma (a sinuous band)")
    ap.add_argument("--out", default=str(HERE))
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    line = base_line(args.case, args.closure, args.h, args.start, args.t_band)
    box = Hydro2D.like(line, args.L, args.hx)
    box.set_columns(line)
    if args.displace:
        shift = args.displace * np.sin(2 * np.pi * box.x / box.length)
        for i, d in enumerate(shift):
            box.val[:, i, :] = [np.interp(box.y - d, box.y, f) for f in box.val[:, i, :]]
    base = box.val.copy()
    rng = np.random.default_rng(1)
    box.val[0] = base[0] * (1 + 0.02 * rng.standard_normal(base[0].shape))
    box.val[4] = base[4] * box.val[0] / base[0]
    m0, p0 = box.mass(), box.momentum_x()
    run = integrate(box, args.t_end, 1.0, grow=1.3, dt_max=args.dt_max, keep_every=args.keep, tol=1e-8)
    rows = [measures(box_at(box, v), t) for t, v in zip(run.times, run.states)]
    last = rows[-1]
    res = {"command": "python analysis/band2d/hydro2d.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "version": shearstudy.__version__,
           "units": {"L": "sigma", "t": "2 sigma/U", "amplitude": "sigma", "wavelength": "sigma", "mean": "sigma",
                     "drift": "U/2 (channel frame, along x)", "x_structure": "area fraction"},
           "case": args.case, "closure": args.closure, "start": args.start, "displace": args.displace, "L": box.length, "Nx": box.Nx, "hx": box.hx,
           "h": box.h, "e": box.e, "t_band": args.t_band if args.start == "band" else None,
           "base_nu_centre": line.at_centre("nu"), "base_nu_max": float(line.field("nu").max()),
           "mass_change": box.mass() - m0, "x_momentum_change": box.momentum_x() - p0,
           "series": rows, "final": {"has_band": last["has_band"], "amplitude": last["amplitude"],
                                     "wavelength": last["wavelength"], "mean": last["mean"],
                                     "x_structure": last["x_structure"], "drift": drift(rows, box.length)},
           "solver": run.stats, "seconds": time.perf_counter() - t0}
    tag = f"-displaced{args.displace:g}" if args.displace else ""
    out = Path(args.out) / f"hydro2d-{args.case}-{args.closure}-{args.start}{tag}-{box.length:g}.json"
    out.write_text(json.dumps(res, indent=1, default=float))
    print(out, res["final"], f"{res['seconds']:.0f} s", flush=True)


def box_at(box: Hydro2D, val):
    box.val = val
    return box


if __name__ == "__main__":
    main()
