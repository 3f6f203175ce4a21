"""Time-series measurements: the kinetic energy of Eq. (9), the forces on both walls, the contact fractions.

* ``E``: E = ½ Σ (m c² + I ω²) over the mobile disks, I = m d²/8 (a disc), in units mU²/2; with it the
  row's ``finite`` flag (energy and positions finite), which the run monitors check;
* ``fx_top, fy_top, fx_bot, fy_bot``: forces exerted by the gas on each wall, averaged over every step
  since the previous sample by the deck's ``fix ave/time`` (LAMMPS units m U₀²/σ, so a stress is force/L);
* ``contact_frac``: fraction of mobile disks touching another mobile disk; ``multibody_frac``: fraction of
  those touching two or more (Sec. V); ``contacts_per_disk``: mean contacts per mobile disk.
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy.dem.measurements.protocol import Frame, Measurement

LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR = 0, 1


def global_fix_vector(lmp, ident: str, n: int) -> list[float]:
    return [lmp.extract_fix(ident, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i) for i in range(n)]


def global_compute_vector(lmp, ident: str, n: int) -> list[float]:
    ptr = lmp.extract_compute(ident, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
    return [ptr[i] for i in range(n)]


class Energy(Measurement):
    columns = ("step", "t", "E")

    def sample(self, frame: Frame) -> dict:
        s, m = self.scene, frame.mobile
        v = frame.v
        # Eq. (9) in units m U²/2: Σ (c² + (I/m) ω²) / U², I/m = d²/8 for a disc
        e_rot = 0.0
        if frame.omega is not None:
            e_rot = (s.particles.diameter**2 / 8) * float(np.sum(frame.omega[m, 2] ** 2))
        E = (float(np.sum(v[m, 0] ** 2 + v[m, 1] ** 2)) + e_rot) / s.walls.U**2
        return {"step": frame.step, "t": round(frame.t, 12), "E": E,
                "finite": math.isfinite(E) and bool(np.all(np.isfinite(frame.x[m])))}


class WallForces(Measurement):
    columns = ("fx_top", "fy_top", "fx_bot", "fy_bot")

    def forces(self) -> list[float]:
        """[fx_top, fy_top, fx_bot, fy_bot], averaged over the last sample interval (units m U₀²/σ)."""
        return global_fix_vector(self.ctx.lmp, "wallforce", 4)

    def sample(self, frame: Frame) -> dict:
        return dict(zip(self.columns, self.forces()))


class Contacts(Measurement):
    columns = ("contact_frac", "multibody_frac", "contacts_per_disk")

    def sample(self, frame: Frame) -> dict:
        c = global_compute_vector(self.ctx.lmp, "contacts", 3)
        n = self.scene.particles.n
        return {"contact_frac": c[0] / n, "multibody_frac": (c[1] / c[0]) if c[0] else 0.0,
                "contacts_per_disk": c[2] / n}
