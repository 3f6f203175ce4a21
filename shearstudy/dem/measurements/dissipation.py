"""The direct dissipation measurement (``measure.dissipation``): the power every contact loses, per sample.

At every sample, every pair LAMMPS has in contact is read (``compute pair/local`` with the atom IDs of
``compute property/local`` on the same neighbour list) and its losses are evaluated with the contact law of
Eqs. (3)–(4) as LAMMPS applies it:

* the normal dashpot m_eff γ_n v_n² (v_n the normal relative velocity, m_eff = m_i m_j/(m_i+m_j));
* with tangential forces, the tangential loss −F_t·v_t of LAMMPS's own tangential force F_t and the
  contact-point relative sliding velocity v_t (rotation included), read from ``compute pair/local`` (its
  ``p1 p2`` and ``p8 p9`` are the tangential force and sliding velocity of ``gran/hooke/history``, matched to
  atom IDs by ``compute property/local`` on the same neighbour list).  Its time average is the tangential
  dashpot plus the Coulomb sliding loss plus the tangential spring energy a contact still holds when it
  ends — every way the tangential force loses energy — so the frictional case closes its energy balance
  directly.

Summed over mobile–mobile pairs (bulk; also binned by the slab of the pair midpoint) and mobile–wall pairs,
with the elastic energy ½K_n δ² stored in the normal springs.  Written to ``dissipation.csv``
(:data:`COLUMNS`) and, per profile window, ``dissipation.npz`` (window means of the per-slab bulk power ``D``
and, with friction, its tangential part ``D_t``).  With ``measure.band`` the same per-slab powers are also
binned by the distance ỹ of the pair midpoint from the band's frame at the sample (the fitted centreline
averaged over ``measure.band_frame_time``, as the band-frame stress uses), on the band profiles' ỹ slabs,
in ``dissipation-band.npz`` with each slab's accessible ``area`` (σ², window mean); samples before the first
band are left out of it.  Power is in units (mU²/2)/(2σ/U), the unit of dE/dt of
the ``E`` column.  Velocities are those at the end of the step and the power is sampled at sample
instants: an unbiased estimate of its time average, not an integral.  The pair data are those of one
process: the measurement needs ``--np 1``.

With ``measure.compiled`` (the channel only) the plugin's ``fix shearstudy/dissipation/bins``
(:mod:`shearstudy.dem.native`, :func:`shearstudy.dem.deck.compiled_dissipation`) evaluates the same losses of
the same contacts inside LAMMPS every ``measure.dissipation_every`` steps (by default ``measure.stress_every``) and averages them between samples: the
powers of a sample's row and of its slabs are then the mean over the interval that the sample closes, not an
instant, and sampling less often no longer costs the loss its error (``analysis/benchmarks/full/dem/
sample_cadence_<case>.md``).  ``E_el`` and the contact counts stay those of the sample instant, as they enter the
energy E of the stop rule with the kinetic energy of the same instant.  The band frame's slabs are then those of
the centreline stored in the atoms at the sample that opens the interval, continued along its tangent (the
band-frame stress's frame, docs/physics.md §8), and their ``area`` that centreline's; an interval opened
before any band is left out.  With ``measure.dissipation_every`` = ``measure.sample_every`` the compiled sums are the
instantaneous ones (``tests/lammps/test_native.py``).
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy.dem.deck import DISSIPATION_FIX, compiled_dissipation, lammps_contact
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.dem.sampling import TimeSeries, gather
from shearstudy.errors import RunAborted
from shearstudy.runfolder import DISSIPATION_BAND_PROFILES, DISSIPATION_PROFILES, DISSIPATION_SERIES

COLUMNS = ["step", "t", "D_pp", "D_pw", "E_el", "n_pp", "n_pw", "Dt_pp", "Dt_pw"]
LMP_STYLE_LOCAL, LMP_TYPE_ARRAY = 2, 2
LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR = 0, 1
#: the compiled fix's global vector: D_pp D_pw Dt_pp Dt_pw (interval means), E_el n_pp n_pw (at the sample)
FIX_TOTALS = 7


class Dissipation(Measurement):
    def prepare(self, resume_step):
        s, ctx = self.scene, self.ctx
        self.radius = gather(ctx.lmp, "radius", 1, 1)  # collective: on every rank
        self.mass = gather(ctx.lmp, "rmass", 1, 1)
        self.ids = np.arange(1, self.radius.size + 1)
        self.tangential = s.contact.tangential
        self.compiled = compiled_dissipation(s)
        if ctx.lmp.extract_setting("world_size") > 1:
            raise RunAborted("measure.dissipation reads LAMMPS's pair list of one process: run it with --np 1")
        if not ctx.root:
            return
        folder = ctx.folder
        if resume_step is None:
            for stale in (DISSIPATION_PROFILES, DISSIPATION_SERIES):
                folder.file(stale).unlink(missing_ok=True)
        self.series = TimeSeries(folder.file(DISSIPATION_SERIES), keep_until=resume_step, columns=COLUMNS)
        lc = lammps_contact(s)
        self.gamma_n, self.Kn = lc.gamma_n, lc.Kn
        self.edges = np.linspace(-s.box.height / 2, s.box.height / 2, s.n_bins + 1)
        meta = {"units": {"D": "(m U^2/2)/(2 sigma/U) per slab", "y": "sigma", "t": "2 sigma/U"},
                "L": s.length, "height": s.box.height,
                "what": "power lost by mobile-mobile contacts, binned by the slab of the pair midpoint, mean over "
                        "the window's samples: D = normal dashpot + tangential loss, D_t = tangential loss alone"}
        self.store = self.open_store(folder.file(DISSIPATION_PROFILES), meta, resume_step,
                                     static={"y_edges": self.edges})
        self.frames: list[np.ndarray] = []
        self.band = None
        if s.measure.band:
            from shearstudy.dem.band import BandFrameAccumulator, CentrelineSmoother

            if resume_step is None:
                folder.file(DISSIPATION_BAND_PROFILES).unlink(missing_ok=True)
            self.band = BandFrameAccumulator(s.box.height, s.length, bin=s.measure.bin, diameter=s.particles.diameter)
            self.smoother = CentrelineSmoother(s.measure.band_frame_time)
            band_meta = {**meta, "y": "ytilde: normal distance from the band centreline (sigma)", "frame": "band",
                         "what": meta["what"].replace("pair midpoint", "pair midpoint's distance from the band "
                                                      "centreline") + "; area: the slab's accessible area (sigma^2)"}
            band_meta["units"] = {**meta["units"], "area": "sigma^2"}
            self.band_store = self.open_store(folder.file(DISSIPATION_BAND_PROFILES), band_meta, resume_step,
                                              static={"y_edges": self.band.y_edges})
            self.band_frames: list[np.ndarray] = []
            self.active = None  # compiled: the centreline the running interval is binned in

    # -- one sample ------------------------------------------------------------------------------------
    def _pairs(self) -> tuple[np.ndarray, ...]:
        """Every pair LAMMPS has in contact: indices i, j (0-based atom IDs − 1), distance, and with friction
        the tangential loss −F_t·v_t (LAMMPS power units), from the deck's pair/local and property/local."""
        lmp = self.ctx.lmp
        vals = lmp.numpy.extract_compute("dispair", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        ids = lmp.numpy.extract_compute("disids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        if vals is None or ids is None or np.size(vals) == 0:
            return np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0)
        vals = np.array(vals, float).reshape(len(ids), -1)
        ids = np.array(ids).astype(int).reshape(-1, 2)
        tang = -(vals[:, 1] * vals[:, 3] + vals[:, 2] * vals[:, 4]) if vals.shape[1] >= 5 else np.zeros(len(vals))
        return ids[:, 0] - 1, ids[:, 1] - 1, vals[:, 0], tang

    def _separation(self, frame: Frame, i, j):
        """Branch x_i − x_j and relative velocity v_i − v_j of each pair on the periodic image LAMMPS used, and the
        height of its midpoint (σ, LAMMPS velocity units)."""
        x, v = frame.x, frame.v
        d = x[i, :2] - x[j, :2]
        d[:, 0] -= self.scene.length * np.round(d[:, 0] / self.scene.length)  # the periodic image LAMMPS used
        return d, v[i, :2] - v[j, :2], 0.5 * (x[i, 1] + x[j, 1])

    def sample(self, frame: Frame) -> dict:
        if not self.ctx.root:
            return {}
        if self.compiled:
            return self._sample_compiled(frame)
        mob = frame.mobile
        s, x, v = self.scene, frame.x, frame.v
        to_paper = 1.0 / s.units.power  # LAMMPS power -> (m U²/2)/(2σ/U)
        i, j, r, tang = self._pairs()
        overlap = self.radius[i] + self.radius[j] - r
        d, dv, ymid_all = self._separation(frame, i, j)
        vn = np.sum(dv * d, axis=1) / np.where(r > 0, r, 1.0)
        m_eff = self.mass[i] * self.mass[j] / (self.mass[i] + self.mass[j])
        power = m_eff * self.gamma_n * vn * vn * to_paper
        tang = tang * to_paper
        bulk = mob[i] & mob[j]
        ymid = ymid_all[bulk]
        per_slab_n, per_slab_t = self._bin(ymid, power[bulk]), self._bin(ymid, tang[bulk])
        row = {"step": frame.step, "t": frame.t, "D_pp": float(power[bulk].sum()), "D_pw": float(power[~bulk].sum()),
               "E_el": float(np.sum(0.5 * self.Kn * overlap**2)) / s.units.energy,
               "n_pp": int(bulk.sum()), "n_pw": int((~bulk).sum()),
               "Dt_pp": float(tang[bulk].sum()) if self.tangential else float("nan"),
               "Dt_pw": float(tang[~bulk].sum()) if self.tangential else float("nan")}
        self.series.write(row)
        self.frames.append(np.stack([per_slab_n + per_slab_t, per_slab_t]))
        sampled = {"E_el": row["E_el"]}  # the sample's row carries it to the run's stop rule (E of steadiness)
        if self.band is not None:
            from shearstudy.dem.measurements.band import frame_centreline

            cl = self.smoother.update(frame.t, frame_centreline(frame, s))
            if cl is not None:
                xmid = x[i, 0][bulk] - 0.5 * d[bulk, 0]  # the midpoint on the periodic image LAMMPS used
                yt = self.band.ytilde(np.mod(xmid, s.length), ymid, cl)
                edges = self.band.y_edges
                self.band_frames.append(np.stack([self._bin(yt, (power + tang)[bulk], edges),
                                                  self._bin(yt, tang[bulk], edges), self.band.accessible_area(cl)]))
        return sampled

    def _sample_compiled(self, frame: Frame) -> dict:
        """One sample from the plugin's fix: the interval's mean powers per slab and in total, the instant's
        elastic energy and contact counts (the module docstring says what differs from :meth:`sample`)."""
        s, lmp = self.scene, self.ctx.lmp
        to_paper = 1.0 / s.units.power
        tot = [lmp.extract_fix(DISSIPATION_FIX, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(FIX_TOTALS)]
        rows = s.n_bins + (self.band.nbins if self.band is not None else 0)  # the deck's ỹ bins are the band's
        D, Dt = (np.ctypeslib.as_array(lmp.extract_variable(name, None, 2), shape=(rows,)) * to_paper
                 for name in ("dsD", "dsDt"))
        nan = float("nan")
        row = {"step": frame.step, "t": frame.t, "D_pp": tot[0] * to_paper, "D_pw": tot[1] * to_paper,
               "E_el": tot[4] / s.units.energy, "n_pp": int(round(tot[5])), "n_pw": int(round(tot[6])),
               "Dt_pp": tot[2] * to_paper if self.tangential else nan,
               "Dt_pw": tot[3] * to_paper if self.tangential else nan}
        self.series.write(row)
        n = s.n_bins
        self.frames.append(np.stack([D[:n], Dt[:n]]))
        if self.band is not None:
            from shearstudy.dem.measurements.band import frame_centreline

            # the same smoothing of the same frames as the band-frame stress, which stores it in the atoms
            cl = self.smoother.update(frame.t, frame_centreline(frame, s))
            if self.active is not None:
                self.band_frames.append(np.stack([D[n:], Dt[n:], self.band.accessible_area(self.active)]))
            self.active = cl
        return {"E_el": row["E_el"]}

    def _bin(self, y, w, edges=None) -> np.ndarray:
        edges = self.edges if edges is None else edges
        n = edges.size - 1
        idx = np.clip(np.searchsorted(edges, y, side="right") - 1, 0, n - 1)
        return np.bincount(idx, weights=w, minlength=n)

    def _window(self, frames: list) -> dict:
        """Window means of the per-slab powers (and areas) over the samples, errors from the block scatter."""
        f = np.array(frames)  # (samples, 2 or 3, slabs)
        blocks = [b.mean(axis=0) for b in np.array_split(f, min(self.scene.measure.blocks, len(f)))]
        err = (np.std(blocks, axis=0, ddof=1) / math.sqrt(len(blocks)) if len(blocks) > 1
               else np.full(f.shape[1:], np.nan))
        mean = f.mean(axis=0)
        arrays = {"D": mean[0], "D_err": err[0]}
        if self.tangential:
            arrays.update(D_t=mean[1], D_t_err=err[1])
        if f.shape[1] > 2:
            arrays["area"] = mean[2]
        return arrays

    def close_window(self, t0, t1):
        if not self.ctx.root or not self.frames:
            return
        self.store.append(t0, t1, self._window(self.frames))
        self.frames = []
        if self.band is not None:
            if self.band_frames:
                self.band_store.append(t0, t1, self._window(self.band_frames))
            self.band_frames = []

    def conclude(self) -> dict:
        if self.ctx.root:
            self.series.close()
        return {}
