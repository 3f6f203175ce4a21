"""The x-averaged profiles ν, u_x, u_y, θ per slab and window (``profiles.npz``) and the order parameters
of clustering (``order.json``), from the mobile disks of every sample (:mod:`shearstudy.profiles`)."""

from __future__ import annotations

import json

import numpy as np

from shearstudy import __version__
from shearstudy.contact import theory_restitution
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.dem.order import order_parameters
from shearstudy.profiles import ProfileAccumulator, Profiles
from shearstudy.runfolder import ORDER, PROFILES


def profile_accumulator(scene) -> ProfileAccumulator:
    """The accumulator for a scene's slabs: ``measure.bin`` wide from −Δ/2 to Δ/2."""
    H = scene.box.height
    edges = np.linspace(-H / 2, H / 2, scene.n_bins + 1)
    return ProfileAccumulator(edges, length=scene.length, diameter=scene.particles.diameter,
                              U=scene.walls.U, blocks=scene.measure.blocks)


def profile_meta(scene) -> dict:
    """What a DEM profile file records about the run that made it, including what theory needs."""
    theory = theory_restitution(scene.contact_law)
    return {"source": "dem", "scene": scene.name, "nubar": scene.box.nubar, "height": scene.box.height,
            "length": scene.length, "n": scene.particles.n, "U": scene.walls.U,
            "sample_every_steps": scene.measure.sample_every, "dt": scene.time.dt,
            "e_pp_closed_form": scene.e_pp_closed_form(), "mu": scene.contact.mu,
            "tangential": scene.contact.tangential, "e_theory": theory["e"], "theory": theory,
            "version": __version__}


def json_safe(obj):
    """NaN -> None, recursively, so the JSON files are strict JSON."""
    if isinstance(obj, float) and obj != obj:
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [json_safe(v) for v in obj]
    return obj


class XProfiles(Measurement):
    """Slab profiles averaged over x (the paper's σ × L cells) and their order parameters, reduced at every
    closed window (the stop rule reads them) and written when the worker saves."""

    def prepare(self, resume_step):
        self.acc = profile_accumulator(self.scene) if self.ctx.root else None
        self.previous = None  # windows closed before a resume
        f = self.ctx.folder.profiles_file
        if resume_step is not None and f.exists():
            prof = Profiles.load(f)
            keep = np.round(prof.t_end / self.scene.time.dt).astype(int) <= resume_step
            self.previous = prof.select(keep) if keep.any() else None
        self.n_samples = 0
        self._current = (None, None)
        self._unsaved = False  # windows closed since the files were written

    def current(self):
        """(every closed window as Profiles, their order parameters) so far; (None, None) before the first."""
        return self._current

    def sample(self, frame: Frame) -> dict:
        if self.acc is not None and np.all(np.isfinite(frame.x[frame.mobile])) and np.all(np.isfinite(frame.v[frame.mobile])):
            m = frame.mobile
            self.acc.add(frame.t, frame.x[m, 1], frame.v[m, 0], frame.v[m, 1])
            self.n_samples += 1
        return {}

    def close_window(self, t0, t1):
        if self.acc is None:
            return
        self.acc.close_window(t0, t1)
        prof = self.acc.profiles(profile_meta(self.scene))
        if self.previous is not None:
            prof = self.previous.concat(prof)
        self._current = (prof, order_parameters(prof, nubar=self.scene.box.nubar))
        self._unsaved = True

    def save(self):
        prof, op = self._current
        if self.acc is None or prof is None or not self._unsaved:
            return
        prof.save(self.ctx.folder.profiles_file)
        (self.ctx.folder.path / ORDER).write_text(json.dumps(json_safe(op)) + "\n")
        self._unsaved = False

    def conclude(self) -> dict:
        return {"n_samples": self.n_samples}


__all__ = ["XProfiles", "profile_accumulator", "profile_meta", "PROFILES"]
