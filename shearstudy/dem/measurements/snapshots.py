"""Particle snapshots at given times (``measure.snapshots``): positions (σ), velocities (U/2) and spins of the
mobile disks in ``snapshots.npz`` (Fig. 2 and the band analysis of single configurations).

Besides the given times, the worker asks for the frame at which a ``time.stop = "steady"`` run finds its
steady state, and the last frame of every run; ``label`` says which is which ("t", "steady found", "end").

In a Lees–Edwards box (``box.kind = "lees-edwards"``) each snapshot also holds ``tilt``, the box's xy tilt [σ]
at that step as LAMMPS has it (γ̇L_y t modulo the flips by L_x): the x offset of the images above and below,
which the pairs across the y boundary need (:func:`shearstudy.lees_edwards.image_separation`).
"""

from __future__ import annotations

import json
import math

import numpy as np

from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.runfolder import SNAPSHOTS


class Snapshots(Measurement):
    def prepare(self, resume_step):
        s = self.scene
        dt, S = s.time.dt, s.measure.sample_every
        # each snapshot at the first sample step at or after its time
        self.steps = sorted({int(math.ceil(round(t / dt, 6) / S)) * S for t in s.measure.snapshot_times})
        self.path = self.ctx.folder.path / SNAPSHOTS
        self.snaps: dict[str, list] = {}
        self.last = None
        if not self.ctx.root:
            return
        if resume_step is None:
            self.path.unlink(missing_ok=True)
        elif self.path.exists():
            with np.load(self.path, allow_pickle=False) as f:
                keep = f["t"] <= resume_step * dt + 1e-9
                self.snaps = {k: list(f[k][keep]) for k in f.files if k != "meta"}

    def sample(self, frame: Frame) -> dict:
        self.last = frame
        if self.ctx.root and frame.step in self.steps:
            self.record(frame, "t")
        return {}

    def record(self, frame: Frame, label: str) -> None:
        """Write ``frame`` as a snapshot labelled ``label`` (rank 0; once per step)."""
        if not self.ctx.root or frame.step in self.snaps.get("step", []):
            return
        m, U = frame.mobile, self.scene.walls.U
        snap = {"t": frame.t, "step": frame.step, "label": label, "x": frame.x[m, 0], "y": frame.x[m, 1],
                "ux": 2 * frame.v[m, 0] / U, "uy": 2 * frame.v[m, 1] / U,
                "omega": frame.omega[m, 2] if frame.omega is not None else np.zeros(int(m.sum()))}
        if self.scene.box.kind == "lees-edwards":
            from shearstudy.dem.measurements.homogeneous import box_tilt

            snap["tilt"] = box_tilt(self.ctx.lmp)[2]
        for k, val in snap.items():
            self.snaps.setdefault(k, []).append(val)
        meta = {"L": self.scene.length, "height": self.scene.box.height, "n": int(m.sum()), "U": self.scene.walls.U,
                "units": {"x": "sigma", "t": "2 sigma/U", "u": "U/2", "omega": "U0/sigma (LAMMPS)",
                          **({"tilt": "sigma"} if "tilt" in snap else {})}}
        tmp = self.path.with_name("snapshots.tmp.npz")
        np.savez(tmp, meta=np.array(json.dumps(meta)), **{k: np.array(v) for k, v in self.snaps.items()})
        tmp.replace(self.path)

    def conclude(self) -> dict:
        last = getattr(self, "last", None)
        if last is not None:
            self.record(last, "end")
        return {}
