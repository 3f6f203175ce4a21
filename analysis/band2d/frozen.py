"""Frozen-time linear stability of the 1D banded transient.

The 1D continuum's steady state has no central band (``linear.md``); a band imposed by hand lives for ~10⁴ time
units (``linear.json``'s ``band_transient``).  Here the eigenproblem of ``shearstudy.theory.hydro2d.stability`` is
solved about that banded state at t = ``--t-band`` (the same start as ``hydro2d.py --start band``), as if it were
steady: valid for modes much faster than the base's own evolution (at t = 3000 the centre density changes by
~10⁻⁵ per 2σ/U).  For L ∈ {90, 180, 360}σ: the leading mode at k = 2π/L, and the *displacement* mode: of the 40 least damped
modes, the one whose ν̂ overlaps most with the band's rigid shift δν ∝ ν₀′(y) (overlap |⟨ν₀′, ν̂⟩|/‖ν₀′‖‖ν̂‖,
reported), whose decay the 2D runs' band straightening can be held against.

    python analysis/band2d/frozen.py [--h 2] [--hx 0.5]     # writes frozen.json, frozen.md here

Units: growth 1/(2σ/U), phase speed U/2, lengths σ.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import shearstudy  # noqa: E402
from shearstudy.theory.hydro2d import stability as stb  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from hydro2d import base_line  # noqa: E402

HERE = Path(__file__).parent
BOXES = (90.0, 180.0, 360.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, default=2.0)
    ap.add_argument("--hx", type=float, default=0.5)
    ap.add_argument("--t-band", type=float, default=3000.0)
    ap.add_argument("--closure", default="garzo-dufty")
    ap.add_argument("--out", default=str(HERE))
    args = ap.parse_args(argv)
    res = {"command": "python analysis/band2d/frozen.py " + " ".join(sys.argv[1:] if argv is None else argv),
           "version": shearstudy.__version__, "closure": args.closure, "t_band": args.t_band,
           "units": {"growth": "1/(2 sigma/U)", "phase_speed": "U/2 (|c|)", "L": "sigma"}, "cases": {}}
    for case in ("nonrotational", "rotational"):
        line = base_line(case, args.closure, args.h, "band", args.t_band)
        op = stb.operator(line, hx=args.hx)
        out = {"nu_centre": line.at_centre("nu"), "nu_max": float(line.field("nu").max()), "boxes": {}}
        for L in BOXES:
            modes = stb.spectrum(op, 2 * np.pi / L, vectors=True)
            lead = modes[0]
            dnu = np.gradient(line.field("nu"), line.y)

            def overlap(m):
                v = m.vector["nu"]
                return float(abs(np.vdot(dnu, v)) / (np.linalg.norm(dnu) * np.linalg.norm(v)))

            sinuous = max(modes[:40], key=overlap)
            out["boxes"][f"{L:g}"] = {"leading": {"growth": lead.growth, "phase_speed": abs(lead.phase_speed),
                                                  "parity": lead.parity()},
                                      "sinuous": {"growth": sinuous.growth, "phase_speed": abs(sinuous.phase_speed),
                                                  "parity": sinuous.parity(), "overlap": overlap(sinuous)}}
        out["k0_leading"] = [m.s.real for m in stb.spectrum(op, 0.0)[:3]]
        res["cases"][case] = out
        print(case, out["boxes"], flush=True)
    (Path(args.out) / "frozen.json").write_text(json.dumps(res, indent=1, default=float))
    lines = ["# Frozen-time linear stability of the 1D banded transient", "",
             f"Command: `{res['command']}` (shearstudy {res['version']}); closure {args.closure}, base at t = {args.t_band:g}.",
             "Units: growth 1/(2σ/U), phase speed |c| in U/2, L in σ.", "",
             "| case | ν centre | L | leading growth (\\|c\\|, parity) | displacement mode growth (\\|c\\|, parity, overlap) |",
             "|---|---|---|---|---|"]
    for case, c in res["cases"].items():
        for L, b in c["boxes"].items():
            s = b["sinuous"]
            ss = f"{s['growth']:.3e} ({s['phase_speed']:.3f}, {s['parity']:.2f}, {s['overlap']:.2f})"
            lines.append(f"| {case} | {c['nu_centre']:.3f} | {L} | {b['leading']['growth']:.3e} "
                         f"({b['leading']['phase_speed']:.3f}, {b['leading']['parity']:.2f}) | {ss} |")
    (Path(args.out) / "frozen.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
