"""What a Lees–Edwards box measures (``box.kind = "lees-edwards"``; docs/physics.md §10), per sample.

Velocities are taken about the imposed shear and the box's drift, c = v − γ̇ y e_x − ⟨v − γ̇ y e_x⟩ (y of the disk
in the box, −L_y/2 ≤ y < L_y/2), in a box of area A = L_x L_y.  The drift is there because the box's x-momentum is
not conserved: a disk crossing the y boundary gains or loses γ̇L_y, so the total momentum random-walks, and a
uniform velocity is a zero mode of the sheared box (measured: 1–7 % of U/2 in the sweep's boxes, which biased θ
by up to 2 % when it was left in).  Written to ``homogeneous.csv`` (:data:`COLUMNS`), in the paper's units (stress ρ_pU²/4,
energy mU²/2, power (mU²/2)/(2σ/U), temperature U²/8, spin (2σ/U)⁻¹):

* ``Pk_xx, Pk_yy, Pk_xy``: kinetic stress Σ m c_a c_b / A at the sample;
* ``Pc_xx, Pc_yy, Pc_xy``: collisional (virial) stress Σ_pairs r_a F_b / A of LAMMPS's ``compute pressure ... virial``
  (every ``stress_every`` steps, about half a contact, averaged over the steps since the previous sample); LAMMPS
  keeps r_x F_y for the off-diagonal, which differs from r_y F_x by the couple stress only (zero on average in a
  steady state, where the mean spin does not change);
* ``E_pec``: the kinetic energy about the imposed shear, ½Σ(m c² + I ω²), I = m d²/8;
* ``P_shear``: the power the shear puts in, −γ̇ A P_xy with P_xy = Pk_xy + Pc_xy.  With no walls the energy about
  the imposed shear changes only by it and by the contacts: dE_pec/dt = −γ̇ A P_xy − (loss) − d(elastic)/dt
  (velocity is continuous across the boundary in c, which is why the shift of ``remap v`` does no work there);
* ``theta``: θ = 8T/U² with T = Σ m c²/(2 N m), the 2D kinetic energy per disk m T;
* ``drift``: ⟨v_x − γ̇y⟩ of the box (U/2);
* ``omega``: mean spin ⟨ω⟩ (rigid rotation with the flow would be −∂_y u_x/2), ``theta_rot``: 8 T_r/U² with
  T_r = I ⟨(ω − ⟨ω⟩)²⟩/m, so that equipartition between one rotational and one translational degree of freedom
  is θ_rot = θ.

``pairs-rdf.npz``: per window the mean g(r) of LAMMPS's ``compute rdf`` (the periodic sheared images included) in
bins of :data:`RDF_BIN` σ out to :data:`RDF_CUT` σ, at the samples.
"""

from __future__ import annotations

import numpy as np

from shearstudy.dem.lees_edwards import RDF_BIN, RDF_CUT, RDF_FIX, VIRIAL_FIX
from shearstudy.dem.measurements.dissipation import Dissipation
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.dem.measurements.series import global_fix_vector
from shearstudy.dem.sampling import TimeSeries
from shearstudy.lees_edwards import image_separation, shear_rate_lammps
from shearstudy.runfolder import HOMOGENEOUS_SERIES, PAIR_DISTRIBUTION

COLUMNS = ["step", "t", "Pk_xx", "Pk_yy", "Pk_xy", "Pc_xx", "Pc_yy", "Pc_xy", "E_pec", "P_shear", "theta",
           "omega", "theta_rot", "drift"]
LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY = 0, 2


def box_tilt(lmp) -> tuple[float, float, float]:
    """(L_x, L_y, xy tilt) of the LAMMPS box now (σ)."""
    lo, hi, xy, _yz, _xz, _per, _change = lmp.extract_box()
    return hi[0] - lo[0], hi[1] - lo[1], xy


class HomogeneousShear(Measurement):
    columns = tuple(COLUMNS)

    def prepare(self, resume_step):
        s = self.scene
        self.rate = shear_rate_lammps(s)
        self.area = s.length * s.box.height
        self.I_over_m = s.particles.diameter ** 2 / 8
        self.n_rdf = round(RDF_CUT / RDF_BIN)
        if not self.ctx.root:
            return
        folder = self.ctx.folder
        if resume_step is None:
            for stale in (HOMOGENEOUS_SERIES, PAIR_DISTRIBUTION):
                folder.file(stale).unlink(missing_ok=True)
        self.series = TimeSeries(folder.file(HOMOGENEOUS_SERIES), keep_until=resume_step, columns=COLUMNS)
        edges = np.arange(self.n_rdf + 1) * RDF_BIN
        self.rdf = self.open_store(folder.file(PAIR_DISTRIBUTION),
                                   {"what": "g(r) of the mobile disks at the samples, window mean", "r": "sigma"},
                                   resume_step, static={"r_edges": edges})
        self.g_frames: list[np.ndarray] = []

    def sample(self, frame: Frame) -> dict:
        if not self.ctx.root:
            return {}
        s, u = self.scene, self.scene.units
        m = frame.mobile
        mass = s.particles.mass
        c = frame.v[m, :2].copy()
        c[:, 0] -= self.rate * frame.x[m, 1]
        drift = c.mean(axis=0)  # the box's uniform drift (module docstring)
        c -= drift
        pk = mass * np.array([np.sum(c[:, 0] ** 2), np.sum(c[:, 1] ** 2), np.sum(c[:, 0] * c[:, 1])]) / self.area
        pc = np.array(global_fix_vector(self.ctx.lmp, VIRIAL_FIX, 3))
        p_xy = pk[2] + pc[2]
        e_rot, om, th_r = 0.0, float("nan"), float("nan")
        if frame.omega is not None:
            w = frame.omega[m, 2]
            e_rot = 0.5 * mass * self.I_over_m * float(np.sum(w ** 2))
            om = float(np.mean(w)) * s.time_unit
            th_r = self.I_over_m * float(np.var(w)) / u.temperature
        e_pec = 0.5 * mass * float(np.sum(c ** 2)) + e_rot
        n = int(m.sum())
        row = {"step": frame.step, "t": round(frame.t, 12),
               "Pk_xx": pk[0] / u.stress, "Pk_yy": pk[1] / u.stress, "Pk_xy": pk[2] / u.stress,
               "Pc_xx": pc[0] / u.stress, "Pc_yy": pc[1] / u.stress, "Pc_xy": pc[2] / u.stress,
               "E_pec": e_pec / u.energy, "P_shear": -self.rate * self.area * p_xy / u.power,
               "theta": float(np.sum(c ** 2)) / (2 * n) / u.temperature, "omega": om, "theta_rot": th_r,
               "drift": float(drift[0]) / u.velocity}
        self.series.write(row)
        lmp = self.ctx.lmp  # (numpy.extract_fix does not return a global array: element by element)
        self.g_frames.append(np.array([lmp.extract_fix(RDF_FIX, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, k, 1)
                                       for k in range(self.n_rdf)]))
        return {}

    def close_window(self, t0, t1):
        if not self.ctx.root or not self.g_frames:
            return
        self.rdf.append(t0, t1, {"g": np.mean(self.g_frames, axis=0)})
        self.g_frames = []

    def conclude(self) -> dict:
        if self.ctx.root:
            self.series.close()
        return {}


class HomogeneousDissipation(Dissipation):
    """:class:`Dissipation` with the Lees–Edwards images: a pair across the y boundary is separated by the tilted
    image vector (xy, L_y) and its relative velocity by the image's shift γ̇ L_y (``remap v``;
    :func:`shearstudy.lees_edwards.image_separation`)."""

    def _separation(self, frame: Frame, i, j):
        L, H, xy = box_tilt(self.ctx.lmp)
        d = frame.x[i, :2] - frame.x[j, :2]
        dv = frame.v[i, :2] - frame.v[j, :2]
        d[:, 0], d[:, 1], dv[:, 0] = image_separation(d[:, 0], d[:, 1], dv[:, 0], L, H, xy,
                                                      shear_rate_lammps(self.scene))
        ymid = frame.x[j, 1] + 0.5 * d[:, 1]
        ymid = ymid - H * np.round(ymid / H)
        return d, dv, ymid
