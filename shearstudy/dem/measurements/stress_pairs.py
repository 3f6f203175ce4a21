"""A second, independent measurement of the collisional stress and heat flux (``measure.stress_pairs``).

``measure.stress`` gets the collisional P_xy, P_yy from sums of the per-atom forces below each plane, inside
LAMMPS.  This measurement gets them from the contacts themselves: at every sample, every pair LAMMPS has in
contact is read (``compute pair/local`` with the atom IDs of ``compute property/local``, :func:`shearstudy.dem.deck.stress_pairs_lines`), with its branch
vector r = x_i − x_j and the force F on i from j that LAMMPS applied (the normal part from the contact law at
the step's half-step velocities, the tangential part from LAMMPS's contact history, :meth:`StressPairs._contacts`).  Each contact's r ⊗ F is shared among the slabs its branch crosses in
proportion to the length of its y-extent inside each (the Irving–Kirkwood slab form, docs/physics.md §8):

    P^c_ab(slab k) = Σ_pairs F_a r_b · ℓ_k / |r_y| / (L h),

with ℓ_k the length of [y_j, y_i] inside slab k (a branch inside one slab counts wholly there).  ``Pxy_c``
(a = x, b = y: the x-force across a y-plane, which carries x-momentum across the channel and enters its
momentum balance) and ``Pyx_c`` (F_y r_x) differ with friction: the antisymmetric part is the couple stress
(§8).  The collisional energy flux (channel frame) carries each contact's power at the mean contact-point
velocity of its two disks, J^c_y = Σ (F·v̄_c) r_y ℓ_k/|r_y|/(L h), v̄_c = ½[(v_i + ω_i × a_i) + (v_j + ω_j × a_j)] with a_i = −R_i n,
a_j = +R_j n and n = r/|r| (with friction the spin part is the couple flux that the per-atom virial lacks).

Beside them, at the same steps, the per-atom route of ``measure.stress`` evaluated in Python
(``Pxy_c_atoms``, ``Pyy_c_atoms``: −[h Σ_{y_i<Y_k} f_i + Σ_{i∈k} f_i (Y_{k+1} − y_i)]/(L h) from the forces
LAMMPS applied): for the same contacts the two must agree slab by slab, up to how much ``compute pair/local``'s
re-evaluation of each force with end-of-step velocities differs from the applied force (a fraction of a per
cent, ``tests/lammps/test_stress.py``).  Against ``stress.npz``, which sums the forces every
``measure.stress_every`` steps, the samples here (every ``measure.sample_every`` steps) are a second, sparser
estimate of the same time average: the study compares them window by window (``stress_methods``).

Written per profile window to ``stress-pairs.npz`` in the stress file's units (ρ_pU²/4, heat flux ρ_pU³/8) on
the profile slabs, with block errors.  Like the dissipation measurement it reads one process's pair list:
``--np 1``.
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy.dem.deck import lammps_contact
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.dem.sampling import gather
from shearstudy.errors import RunAborted
from shearstudy.runfolder import STRESS_PAIRS_PROFILES

LMP_STYLE_LOCAL, LMP_TYPE_ARRAY = 2, 2

#: what the file holds: name -> (unit, meaning)
FIELDS = {
    "Pxy_c": ("rho_p U^2/4", "collisional P_xy from the contacts: F_x r_y, the x-force across a y-plane"),
    "Pyx_c": ("rho_p U^2/4", "collisional F_y r_x (differs from Pxy_c by the couple stress with friction)"),
    "Pyy_c": ("rho_p U^2/4", "collisional P_yy from the contacts"),
    "Pxx_c": ("rho_p U^2/4", "collisional P_xx from the contacts (Irving-Kirkwood, not the half split)"),
    "Jy_c": ("rho_p U^3/8", "collisional energy flux in the channel frame from the contacts, at the mean "
                            "contact-point velocity (F.v_c r_y)"),
    "Pxy_c_atoms": ("rho_p U^2/4", "collisional P_xy from the per-atom forces of the same steps"),
    "Pyy_c_atoms": ("rho_p U^2/4", "collisional P_yy from the per-atom forces of the same steps"),
    "n_contacts": ("1", "contacts per sample whose branch lies in the slab, by length share"),
}


def slab_shares(y_i, y_j, edges) -> np.ndarray:
    """(pairs, slabs): the fraction of each branch's y-extent [min(y_i, y_j), max] inside each slab; a branch
    with no y-extent counts wholly in the slab that holds it.  Slabs outside the edges get nothing."""
    lo, hi = np.minimum(y_i, y_j)[:, None], np.maximum(y_i, y_j)[:, None]
    a, b = edges[None, :-1], edges[None, 1:]
    inside = np.clip(np.minimum(hi, b) - np.maximum(lo, a), 0.0, None)
    extent = hi - lo
    flat = extent[:, 0] <= 1e-12
    share = np.where(extent > 1e-12, inside / np.where(extent > 1e-12, extent, 1.0), 0.0)
    if flat.any():
        k = np.searchsorted(edges, lo[flat, 0], side="right") - 1
        ok = (k >= 0) & (k < edges.size - 1)
        rows = np.flatnonzero(flat)[ok]
        share[rows, :] = 0.0
        share[rows, k[ok]] = 1.0
    return share


def pair_slab_sums(r, F, power, y_i, y_j, edges) -> dict:
    """Per slab: Σ F_a r_b share, Σ (F·v̄_c) r_y share (``Jy_c``) and Σ share over the pairs (LAMMPS units, not divided by
    the slab area).  ``r`` = x_i − x_j and ``F`` (on i from j) are (pairs, 2); ``power`` = F·v̄_c (pairs,)."""
    w = slab_shares(y_i, y_j, edges)
    return {"Pxy_c": (F[:, 0] * r[:, 1]) @ w, "Pyx_c": (F[:, 1] * r[:, 0]) @ w,
            "Pyy_c": (F[:, 1] * r[:, 1]) @ w, "Pxx_c": (F[:, 0] * r[:, 0]) @ w,
            "Jy_c": (power * r[:, 1]) @ w, "n_contacts": w.sum(axis=0)}


def atom_slab_sums(y, f, edges) -> dict:
    """The per-atom route of ``measure.stress`` for one step: −[h Σ_{y_i<Y_k} f_i + Σ_{i∈k} f_i (Y_{k+1} − y_i)]
    per slab k (force × length; every atom, wall disks included; atoms outside the edges count in the planes
    above them)."""
    h, n = np.diff(edges), edges.size - 1
    k = np.searchsorted(edges, y, side="right") - 1  # slab k holds edges[k] <= y < edges[k+1]
    inside = (k >= 0) & (k < n)
    under = k < 0  # below the lowest edge: in every plane's sum
    out = {}
    for a, name in ((0, "Pxy_c_atoms"), (1, "Pyy_c_atoms")):
        per_slab = np.bincount(k[inside], weights=f[inside, a], minlength=n)
        below = f[under, a].sum() + np.concatenate([[0.0], np.cumsum(per_slab)[:-1]])  # Σ over y < edges[k]
        own = np.bincount(k[inside], weights=f[inside, a] * (edges[1:][k[inside]] - y[inside]), minlength=n)
        out[name] = -(h * below + own)
    return out


class StressPairs(Measurement):
    """The collisional stress and heat flux from every contact, per slab of the channel (``stress-pairs.npz``)."""

    path = STRESS_PAIRS_PROFILES

    def prepare(self, resume_step):
        s, ctx = self.scene, self.ctx
        if ctx.lmp.extract_setting("world_size") > 1:
            raise RunAborted("measure.stress_pairs reads LAMMPS's pair list of one process: run it with --np 1")
        self.radius = gather(ctx.lmp, "radius", 1, 1)  # collective: on every rank
        self.mass = gather(ctx.lmp, "rmass", 1, 1)
        self.law = lammps_contact(s)
        self.edges = np.linspace(-s.box.height / 2, s.box.height / 2, s.n_bins + 1)
        self.frames: list[np.ndarray] = []
        if not ctx.root:
            return
        meta = {"units": {k: u for k, (u, _) in FIELDS.items()}, "meaning": {k: w for k, (_, w) in FIELDS.items()},
                "L": s.length, "height": s.box.height, "y": "sigma", "t": "2 sigma/U", "blocks": s.measure.blocks,
                "frame": "x-averaged", "sampled": "every measure.sample_every steps"}
        if resume_step is None:
            ctx.folder.file(self.path).unlink(missing_ok=True)
        self.store = self.open_store(ctx.folder.file(self.path), meta, resume_step, static={"y_edges": self.edges})

    def _contacts(self, frame: Frame, f: np.ndarray, torque: np.ndarray | None):
        """(i, j, r, F, power): 0-based atom indices, branch x_i − x_j and the force on i that LAMMPS applied
        (pairs, 2), and F·v̄_c.  ``f``, ``torque``: every atom's total force and torque of this step.

        ``compute pair/local`` evaluates a contact again with the end-of-step velocities v(n+1), while LAMMPS
        applied the force at the half-step velocities v(n+½) = v(n+1) − ½δt f/m of velocity Verlet (ω likewise
        with τ/I, I = mR²/2): the damping differs by a fraction of a per cent, which a same-step comparison sees.
        So the normal force is the contact law's, F_n = K_n δ − m_eff γ_n v_n(n+½) along n = r/|r| (Eq. 3; the
        deck's pair styles leave an attractive damping force as it is), and the tangential force, from LAMMPS's contact history
        (p1 p2), gets its damping moved to the half step, −m_eff γ_t Δv_t, or, when it sits at the Coulomb cap,
        μ|F_n| with the half-step F_n.  Wall disks move at their set velocity (no half-step kick)."""
        lmp, s = self.ctx.lmp, self.scene
        vals = lmp.numpy.extract_compute("stpair", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        ids = lmp.numpy.extract_compute("stpids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        if vals is None or ids is None or np.size(vals) == 0:
            z = np.zeros((0, 2))
            return np.zeros(0, int), np.zeros(0, int), z, z, np.zeros(0)
        ids = np.array(ids).astype(int).reshape(-1, 2)
        vals = np.array(vals, float).reshape(len(ids), -1)
        i, j = ids[:, 0] - 1, ids[:, 1] - 1
        r = vals[:, 0:2]
        dist = np.hypot(r[:, 0], r[:, 1])
        n = r / np.where(dist > 0, dist, 1.0)[:, None]
        perp = np.stack([-n[:, 1], n[:, 0]], axis=1)  # ẑ × n
        m, R, mob = self.mass, self.radius, frame.mobile
        half = 0.5 * s.dt_lammps
        v_end = frame.v[:, :2]
        v_half = v_end - np.where(mob[:, None], half * f / m[:, None], 0.0)
        law = self.law
        m_eff = m[i] * m[j] / (m[i] + m[j])

        def normal(v):
            vn = np.sum((v[i] - v[j]) * n, axis=1)
            return law.Kn * (R[i] + R[j] - dist) - m_eff * law.gamma_n * vn  # the deck's styles do not limit damping

        fn = normal(v_half)
        F = fn[:, None] * n
        vc_i, vc_j = v_end[i].copy(), v_end[j].copy()
        if frame.omega is not None:
            w_end = frame.omega[:, 2]
            w_half = w_end - np.where(mob, half * torque / (0.5 * m * R * R), 0.0)

            def sliding_velocity(v, w):  # tangential contact-point velocity of i relative to j
                rel = (v[i] - v[j]) - ((R[i] * w[i] + R[j] * w[j])[:, None] * perp)
                return np.sum(rel * perp, axis=1)

            ft = vals[:, 4:6]
            mu = np.where(mob[i] & mob[j], law.mu, law.wall_mu)
            capped = np.hypot(ft[:, 0], ft[:, 1]) >= mu * np.abs(normal(v_end)) * (1 - 1e-6)
            dvt = sliding_velocity(v_half, w_half) - sliding_velocity(v_end, w_end)
            moved = ft - (m_eff * law.gamma_t * dvt)[:, None] * perp
            mag = np.hypot(ft[:, 0], ft[:, 1])
            at_cap = ft * (mu * np.abs(fn) / np.where(mag > 0, mag, 1.0))[:, None]
            F = F + np.where(capped[:, None], at_cap, moved)
            vc_i += (w_end[i] * -R[i])[:, None] * perp  # contact points: v + ω × a, a_i = −R_i n, a_j = +R_j n
            vc_j += (w_end[j] * R[j])[:, None] * perp
        power = np.sum(F * 0.5 * (vc_i + vc_j), axis=1)
        return i, j, r, F, power

    def sample(self, frame: Frame) -> dict:
        if not self.ctx.root:
            return {}
        lmp = self.ctx.lmp
        f = gather(lmp, "f", 1, 3)[:, :2]
        torque = gather(lmp, "torque", 1, 3)[:, 2] if frame.omega is not None else None
        i, j, r, F, power = self._contacts(frame, f, torque)
        y = frame.x[:, 1]
        sums = pair_slab_sums(r, F, power, y[i], y[j], self.edges)
        sums.update(atom_slab_sums(y, f, self.edges))
        self.frames.append(np.array([sums[k] for k in FIELDS]))
        return {}

    def _fields(self, frames: np.ndarray) -> dict:
        s = self.scene
        area = s.length * np.diff(self.edges)
        mean = frames.mean(axis=0)
        u = s.units
        scale = {k: (1.0 if k == "n_contacts" else 1.0 / area / (u.heat_flux if k == "Jy_c" else u.stress))
                 for k in FIELDS}
        return {k: mean[n] * scale[k] for n, k in enumerate(FIELDS)}

    def close_window(self, t0, t1):
        if not self.ctx.root or not self.frames:
            return
        f = np.array(self.frames)
        arrays = self._fields(f)
        nb = min(self.scene.measure.blocks, len(f))
        if nb >= 2:
            blocks = [self._fields(b) for b in np.array_split(f, nb)]
            for k in FIELDS:
                arrays[k + "_err"] = np.std([b[k] for b in blocks], axis=0, ddof=1) / math.sqrt(nb)
        self.store.append(t0, t1, arrays)
        self.frames = []
