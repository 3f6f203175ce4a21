"""The dense band of a 2D hydro state, measured with the DEM's centreline finder (:mod:`shearstudy.bandline`).

:func:`band_of` fits the centreline y_c(x) of the continuum ν(x, y) (the cells are the finder's columns and
slabs); :func:`band_motion` follows it through a run: mean height, amplitude (½ peak-to-peak of y_c over x),
wavelength (L over the dominant mode), and the drift of the dominant mode's phase along x, c = −Δ(arg c_m)/(k_m Δt)
(units U/2, channel frame), which is the band's travelling speed.  Units: σ, 2σ/U.
"""

from __future__ import annotations

import numpy as np

from shearstudy import bandline
from shearstudy.theory.hydro2d.equations import Hydro2D


def band_of(box: Hydro2D, val=None, **kw) -> dict:
    """The centreline of ν in ``val`` (default the box's state): ``has_band``, ``mean``, ``amplitude``, ``wavelength``
    (σ), ``modes`` (complex c_m, σ), ``contrast``; keyword arguments go to :func:`shearstudy.bandline.centreline_of_field`
    (default: as many modes as the box resolves with the DEM's 6σ columns, at most the DEM's 3)."""
    v = box.val if val is None else val
    kw.setdefault("modes", min(bandline.resolvable_modes(box.length), (box.Nx - 1) // 2))
    cl = bandline.centreline_of_field(v[0], box.length, box.height, **kw)
    return {"has_band": cl.has_band, "mean": cl.mean, "amplitude": cl.amplitude, "wavelength": cl.wavelength,
            "modes": cl.modes, "contrast": cl.contrast, "dominant_mode": cl.dominant_mode}


def band_motion(box: Hydro2D, times, states, **kw) -> dict:
    """:func:`band_of` at each kept state, and the drift speed of the dominant mode over the last half of the run."""
    rows = [band_of(box, v, **kw) for v in states]
    out = {"t": np.asarray(times, float), "rows": rows}
    ok = [i for i, r in enumerate(rows) if r["has_band"] and r["dominant_mode"] > 0]
    out["drift"] = float("nan")
    if len(ok) >= 2:
        m = rows[ok[-1]]["dominant_mode"]
        half = [i for i in ok if out["t"][i] >= 0.5 * out["t"][ok[-1]] and rows[i]["dominant_mode"] == m]
        if len(half) >= 2:
            ph = np.unwrap([np.angle(rows[i]["modes"][m - 1]) for i in half])
            k = 2 * np.pi * m / box.length
            out["drift"] = float(-np.polyfit(out["t"][half], ph, 1)[0] / k)
    return out
