"""The dense band in its own frame (``measure.band``), from every sample (:mod:`shearstudy.dem.band`).

Per sample the band centreline y_c(x) is found from the mobile disks' positions (coarse-grained ν(x, y),
a density maximum per x-column, a smooth periodic fit) and the disks are binned by their distance from it
along the local normal, ỹ.  Written per window:

* ``band.npz``: ν, u_x, u_y, θ against ỹ (the shared profile format, ``meta["frame"] = "band"``), block
  errors as the x-averaged profiles;
* ``band_line.npz``: per window the centreline of every sample (``t``, ``mean`` height, undulation
  ``amplitude`` and ``wavelength``, σ; ``has_band``) and the window means, for the band's drift, diffusion
  and kymograph.
"""

from __future__ import annotations

import numpy as np

from shearstudy.dem import band as band_mod
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.dem.measurements.profiles import profile_meta
from shearstudy.errors import InputError
from shearstudy.profiles import FIELDS, Profiles
from shearstudy.runfolder import BAND_LINE, BAND_PROFILES

LINE = ("t", "mean", "amplitude", "wavelength", "has_band")


def on_common_slabs(earlier: Profiles, later: Profiles) -> Profiles:
    """``earlier`` windows followed by ``later`` ones on the union of their ỹ slabs (both on the same lattice
    of ``bin`` multiples; slabs one of them lacks are NaN there)."""
    h = float(np.diff(later.y_edges)[0])
    lo = min(earlier.y_edges[0], later.y_edges[0])
    hi = max(earlier.y_edges[-1], later.y_edges[-1])
    edges = lo + h * np.arange(int(round((hi - lo) / h)) + 1)

    def pad(p: Profiles) -> Profiles:
        i0 = int(round((p.y_edges[0] - lo) / h))
        kw = {}
        for name in FIELDS + tuple(f + "_err" for f in FIELDS):
            a = np.full((p.n_windows, edges.size - 1), np.nan)
            a[:, i0:i0 + p.y.size] = getattr(p, name)
            kw[name] = a
        return Profiles(y_edges=edges, t_start=p.t_start, t_end=p.t_end, meta=dict(p.meta), **kw)

    return pad(earlier).concat(pad(later))


def frame_centreline(frame: Frame, scene) -> band_mod.Centreline:
    """The band centreline of ``frame``'s mobile disks, fitted once per frame and shared by every measurement
    that works in the band frame (the profiles here, the band-frame stress and dissipation)."""
    cl = frame.derived.get("centreline")
    if cl is None:
        m = frame.mobile
        cl = band_mod.centreline(frame.x[m, 0], frame.x[m, 1], scene.length, scene.box.height,
                                 diameter=scene.particles.diameter, modes=band_mod.resolvable_modes(scene.length))
        frame.derived["centreline"] = cl
    return cl


class BandFrame(Measurement):
    def prepare(self, resume_step):
        s = self.scene
        self.per_window = s.window_steps // s.measure.sample_every
        self._current, self._unsaved = None, False  # the band profiles so far; closed since written
        if not self.ctx.root:
            return
        self.acc = band_mod.BandFrameAccumulator(s.box.height, s.length, bin=s.measure.bin,
                                                 diameter=s.particles.diameter, U=s.walls.U, blocks=s.measure.blocks)
        self.line: list[tuple] = []
        self.previous = None
        folder = self.ctx.folder
        path = folder.file(BAND_PROFILES)
        t_keep = None if resume_step is None else resume_step * s.time.dt
        if resume_step is None:
            for stale in (BAND_PROFILES, BAND_LINE):
                folder.file(stale).unlink(missing_ok=True)
        elif path.exists():
            prof = Profiles.load(path)
            keep = prof.t_end <= t_keep + 1e-9
            self.previous = prof.select(keep) if keep.any() else None
        meta = {"units": {"mean": "sigma", "amplitude": "sigma", "wavelength": "sigma", "t": "2 sigma/U"},
                "L": s.length, "height": s.box.height,
                "what": "band centreline of every sample (shearstudy.dem.band.centreline)"}
        self.store = self.open_store(folder.file(BAND_LINE), meta, resume_step)

    def sample(self, frame: Frame) -> dict:
        if not self.ctx.root:
            return {}
        m = frame.mobile
        x, y = frame.x[m, 0], frame.x[m, 1]
        cl = frame_centreline(frame, self.scene)
        self.acc.add(frame.t, x, y, frame.v[m, 0], frame.v[m, 1], cl)
        self.line.append((frame.t, cl.mean, cl.amplitude, cl.wavelength, float(cl.has_band)))
        return {}

    def current_order(self) -> dict | None:
        """Band-frame order parameters of every closed window so far (:func:`shearstudy.dem.steadiness.band_order`)."""
        prof = self._current
        if prof is None:
            return None
        from shearstudy.dem.steadiness import band_order

        centre, amplitude = (np.asarray(self.store.rows.get(k, []), float) for k in ("mean_window", "amplitude_window"))
        if centre.size != prof.n_windows:
            return None
        return band_order(prof, centre, amplitude if amplitude.size == centre.size else None)

    def close_window(self, t0, t1):
        if not self.ctx.root:
            return
        self.acc.close_window(t0, t1)
        try:
            prof = self.acc.profiles({**profile_meta(self.scene), "source": "dem-band", "frame": "band"})
        except InputError:  # no band in any window yet (an early, still uniform gas)
            prof = None
        if prof is not None and self.previous is not None:
            prof = on_common_slabs(self.previous, prof)
        self._current = prof
        self._unsaved = True
        rows = np.full((self.per_window, len(LINE)), np.nan)
        got = np.array(self.line[-self.per_window:], float).reshape(-1, len(LINE))
        rows[:len(got)] = got
        arrays = {k: rows[:, i] for i, k in enumerate(LINE)}
        with np.errstate(invalid="ignore"):
            ok = rows[:, 4] > 0
            for k in ("mean", "amplitude", "wavelength"):
                arrays[f"{k}_window"] = float(np.nanmean(rows[ok, LINE.index(k)])) if ok.any() else np.nan
        self.store.append(t0, t1, arrays)
        self.line = []

    def save(self):
        if not self.ctx.root:
            return
        if self._unsaved and self._current is not None:
            self._current.save(self.ctx.folder.file(BAND_PROFILES))
        self._unsaved = False
        super().save()
