"""Local pressure tensor and heat flux per slab (``measure.stress``): kinetic plus collisional parts.

Slabs are the profiles' (``measure.bin`` wide, from −Δ/2 to Δ/2).  Quantities per slab and window, in the
paper's units (stress ρ_pU²/4, heat flux ρ_pU³/8; docs/physics.md §8 derives every expression):

* kinetic parts, from the mobile disks of every sample, with c = v − u the velocity relative to the slab's
  window-mean flow (as θ of Eq. 11):  P^k_ab = Σ m c_a c_b / (L h),  q^k_y = Σ ½ m |c|² c_y / (L h), and the
  flux of spin energy q^rot_y = Σ ½ I (ω − Ω)² c_y / (L h) (Ω the slab's mean spin, I = mσ²/8);
* collisional P_xy, P_yy exactly in the Irving–Kirkwood slab form (each contact's force times branch vector,
  shared among the slabs its branch crosses).  Per slab this equals the slab average of the method-of-planes
  stress, and that is a sum of per-atom forces: the force across a plane y = Y on everything below it is
  Σ_{i: y_i < Y} f_i (all atoms, walls included), so  P^c_ay(Y) = −(1/L) Σ_{y_i < Y} f_ia  and the slab average
  P^c_ay(slab k) = −[h Σ_{y_i < Y_k} f_ia + Σ_{i ∈ k} f_ia (Y_{k+1} − y_i)] / (L h).  LAMMPS sums f and f·y
  per bin (``fix ave/chunk``, bins spanning the whole box so the wall disks are counted) every
  ``measure.stress_every`` steps, by default half a contact duration: contacts last ~50 steps at the
  paper's δt, so the profile samples (every 100 steps) would miss most of them, while evaluating every
  step costs LAMMPS three times its own time (measured; docs/physics.md §8);
* collisional P_xx and q^c_y from LAMMPS's per-atom virial (``compute stress/atom``), binned by atom, every
  step: each contact's r⊗F is split half to each partner's slab instead of along its branch (exact for
  contacts inside one slab; the error is second order in σ/h-scale gradients), q^c_y = Σ_i −(S_xy c_x + S_yy
  c_y) with LAMMPS's S = −½Σ_j r_ij⊗F_ij and c = v − u the velocity in the slab's flow frame, as the kinetic
  part (the deck sums the channel-frame −S·v, the energy flux J^c_y, and the slab's mean flow times the
  summed S is taken off).  LAMMPS keeps only r_x F_y of the off-diagonal pair, which equals r_y F_x for
  central forces: with friction the antisymmetric (couple) part is missing from q^c_y;
* the energy flux in the channel frame, J_y = Σ ½(m|v|² + Iω²) v_y/(L h) + J^c_y (= q_y + P_xy u_x + P_yy
  u_y), and the kinetic energy per area e = Σ ½(m|v|² + Iω²)/(L h), for the energy balance with its storage
  term (docs/physics.md §8).

Written per window to ``stress.npz`` (arrays over slabs, with block errors ``*_err``; ``P*_plane`` at the slab
edges); with ``measure.band`` the same quantities against the distance from the band centreline go to
``stress-band.npz`` (:class:`StressBand`, docs/physics.md §8).  Choice and cost (docs/physics.md §8):
``compute pair/local`` gives each contact's branch vector but evaluates the force again through the pair
style's ``single()`` with end-of-step velocities (measured: its normal + tangential force differs from the force
LAMMPS applied by ~0.3 %), and it would have to be read from Python at every step; the per-atom route above
costs one binned reduction per step inside LAMMPS.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from shearstudy.dem.deck import STRESS_COLUMNS, band_stress_bins, stress_bins
from shearstudy.dem.measurements.protocol import Frame, Measurement
from shearstudy.profiles import flow_fields
from shearstudy.runfolder import STRESS_BAND_PROFILES, STRESS_PROFILES

COLL = STRESS_COLUMNS  # per-bin columns of the deck's fix ave/chunk stress
LMP_STYLE_ATOM, LMP_TYPE_VECTOR = 1, 1  # a per-atom vector compute, for extract_compute
#: raw kinetic moments per slab and frame
KIN = ("n", "vx", "vy", "vxx", "vyy", "vxy", "v2vy", "v2", "w", "ww", "wvy", "wwvy")

#: what the file holds: name -> (unit, meaning)
FIELDS = {
    "nu": ("1", "area fraction"),
    "ux": ("U/2", "mean flow velocity, x"), "uy": ("U/2", "mean flow velocity, y"),
    "theta": ("U^2/8", "granular temperature of Eq. (11), from the same disks as the kinetic stress"),
    "Pxy_k": ("rho_p U^2/4", "kinetic P_xy"), "Pyy_k": ("rho_p U^2/4", "kinetic P_yy"),
    "Pxx_k": ("rho_p U^2/4", "kinetic P_xx"),
    "Pxy_c": ("rho_p U^2/4", "collisional P_xy (exact slab form)"),
    "Pyy_c": ("rho_p U^2/4", "collisional P_yy (exact slab form)"),
    "Pxx_c": ("rho_p U^2/4", "collisional P_xx (per-atom virial, half split)"),
    "Pxy": ("rho_p U^2/4", "total P_xy"), "Pyy": ("rho_p U^2/4", "total P_yy"), "Pxx": ("rho_p U^2/4", "total P_xx"),
    "qy_k": ("rho_p U^3/8", "kinetic heat flux"), "qy_rot": ("rho_p U^3/8", "flux of spin energy"),
    "qy_c": ("rho_p U^3/8", "collisional heat flux in the slab's flow frame (per-atom virial x (v - u), half split)"),
    "qy": ("rho_p U^3/8", "total heat flux"),
    "Jy_k": ("rho_p U^3/8", "kinetic energy flux in the channel frame, translational + spin: sum (m|v|^2 + I w^2) v_y / 2"),
    "Jy_c": ("rho_p U^3/8", "collisional energy flux in the channel frame (per-atom virial x v, half split)"),
    "Jy": ("rho_p U^3/8", "total energy flux in the channel frame, Jy_k + Jy_c (= qy + P_xy u_x + P_yy u_y)"),
    "e": ("rho_p U^2/4", "kinetic energy per area, translational + spin, of the slab's disks"),
}
#: what the band-frame file holds besides FIELDS: the momentum balance across the moving curves (docs/physics.md §8)
CURVE_FIELDS = {
    "Fxy_curve": ("rho_p U^2/4", "x-momentum flux across the curves y~ = const per unit x-length: collisional Pxy_c + "
                                 "kinetic sum m v_x dy~/dt/(L h) - the momentum the curves' moves relabel below them"),
    "Fyy_curve": ("rho_p U^2/4", "the same for y-momentum"),
    "Rxy": ("rho_p U^2/4", "x-momentum relabelled below the curves per unit time and x-length (the frame's moves)"),
    "Ryy": ("rho_p U^2/4", "the same for y-momentum"),
    "Mx_split": ("rho_p (U/2) sigma", "x-momentum per unit x-length below the curve minus above it (slab-averaged)"),
    "My_split": ("rho_p (U/2) sigma", "the same for y-momentum"),
}
#: raw per-frame moments of the band frame's curve balance (:func:`curve_moments`), appended to KIN's
CURVE = ("mvx_ydot", "mvy_ydot", "mvx_below", "mvy_below", "mvx_relabel", "mvy_relabel", "mvx_all", "mvy_all")


def collisional_slabs(C: dict, geo: dict, L: float) -> tuple[dict, dict]:
    """The collisional P_xy, P_yy (keys "x", "y") of every deck bin from its per-bin force sums, LAMMPS units.

    ``C`` maps ``fx, fy, fxy, fyy`` to the step-averaged Σ f_a and Σ f_a y of each bin (``geo``'s ``y0``, ``h``,
    ``bins``; σ); ``L`` the box length (σ).  Returns (slab averages, method of planes at every bin edge): by the
    method of planes P^c_ay(Y) = −(1/L) Σ_{y_i < Y} f_ia, and its slab average is
    −[h Σ_{y_i < Y_k} f_ia + Σ_{i ∈ k} f_ia (Y_{k+1} − y_i)] / (L h) (module docstring, docs/physics.md §8)."""
    h = geo["h"]
    below = {a: np.concatenate([[0.0], np.cumsum(C["f" + a])]) for a in ("x", "y")}  # Σ f over bins below edge
    plane = {a: -below[a] / L for a in ("x", "y")}
    top = geo["y0"] + h * np.arange(1, geo["bins"] + 1)  # upper edge of every bin
    # Σ_{i∈k} f_i (Y_{k+1} − y_i) = Y_{k+1} Σ f − Σ f y
    slab = {a: -(h * below[a][:-1] + top * C["f" + a] - C[f"f{a}y"]) / (L * h) for a in ("x", "y")}
    return slab, plane


def _below(yt: np.ndarray, w: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Σ_i w_i · |[Y_k, Y_{k+1}] ∩ (ỹ_i, ∞)| / h per slab k: the slab average over Y of Σ_{ỹ_i < Y} w_i."""
    h = np.diff(edges)
    n = h.size
    inside = (yt >= edges[0]) & (yt < edges[-1])
    idx = np.clip(np.searchsorted(edges, yt[inside], side="right") - 1, 0, n - 1)
    own = np.bincount(idx, weights=w[inside], minlength=n)
    part = np.bincount(idx, weights=w[inside] * (edges[idx + 1] - yt[inside]), minlength=n) / h
    return w[yt < edges[0]].sum() + np.concatenate([[0.0], np.cumsum(own)[:-1]]) + part


def curve_moments(yt_old, yt_new, slope, vx, vy, mass: float, edges) -> np.ndarray:
    """Raw moments (len(:data:`CURVE`), slabs) of one frame for the momentum balance across the moving curves
    ỹ = const of the band frame (docs/physics.md §8), LAMMPS units.

    ``yt_old`` (σ): each disk's ỹ in the frame its interval was binned in; ``yt_new``: in the frame the next interval
    is binned in (the frame moves only at samples); ``slope``: y_c′ of the old frame at each disk; ``edges``: ỹ slab
    edges (σ).  Between samples a disk's ỹ changes at ẏ = (v_y − y_c′ v_x)/√(1 + y_c′²) (the curve is continued
    along its tangent, fixed in space), so the kinetic momentum flux across the curves, slab-averaged, is
    Σ_{i∈k} m v ẏ_i/h; at a sample the frame jumps and Σ_{ỹ_i < Y} m v changes by the momentum relabelled
    below Y.  Rows: Σ m v_x ẏ, Σ m v_y ẏ per slab (own slab only); the content below Y slab-averaged, x and y;
    the relabelled momentum (below in the new frame minus below in the old), x and y; the total Σ m v, x and y
    (the same in every slab)."""
    edges = np.asarray(edges, float)
    n = edges.size - 1
    yt_old, yt_new = np.asarray(yt_old, float), np.asarray(yt_new, float)
    ydot = (np.asarray(vy) - slope * np.asarray(vx)) / np.sqrt(1.0 + np.asarray(slope) ** 2)
    inside = (yt_old >= edges[0]) & (yt_old < edges[-1])
    idx = np.clip(np.searchsorted(edges, yt_old[inside], side="right") - 1, 0, n - 1)
    out = np.empty((len(CURVE), n))
    h = np.diff(edges)
    for k, v in enumerate((vx, vy)):
        mv = mass * np.asarray(v, float)
        out[k] = np.bincount(idx, weights=(mv * ydot)[inside], minlength=n) / h
        old = _below(yt_old, mv, edges)
        out[2 + k] = old
        out[4 + k] = _below(yt_new, mv, edges) - old
        out[6 + k] = mv.sum()
    return out


class Stress(Measurement):
    """Stress and heat flux per slab of the channel, x-averaged (``stress.npz``)."""

    path = STRESS_PROFILES
    prefix = "stcol"  # the deck's vector variables of the per-bin sums
    frame_name = "x-averaged"

    def geometry(self) -> tuple[dict, np.ndarray]:
        """The deck's bins (σ) and the edges of the slabs written (the profile slabs)."""
        s = self.scene
        return stress_bins(s), np.linspace(-s.box.height / 2, s.box.height / 2, s.n_bins + 1)

    def prepare(self, resume_step):
        s = self.scene
        self.geo, self.edges = self.geometry()
        self.frames_kin: list[np.ndarray] = []
        self.frames_coll: list[np.ndarray] = []
        self.frames_area: list[np.ndarray] = []
        self.frames_inside: list[np.ndarray] = []
        if not self.ctx.root:
            return
        fields = {**FIELDS, **(CURVE_FIELDS if self.frame_name == "band" else {})}
        meta = {"units": {k: u for k, (u, _) in fields.items()}, "meaning": {k: w for k, (_, w) in fields.items()},
                "L": s.length, "height": s.box.height, "y": "sigma", "t": "2 sigma/U",
                "blocks": s.measure.blocks, "frame": self.frame_name}
        if resume_step is None:
            self.ctx.folder.file(self.path).unlink(missing_ok=True)
        self.store = self.open_store(self.ctx.folder.file(self.path), meta, resume_step, static={"y_edges": self.edges})

    def _collisional(self) -> np.ndarray:
        """The deck's per-bin averages since the last sample: (len(COLL), bins), LAMMPS units."""
        lmp, n = self.ctx.lmp, self.geo["bins"]
        return np.array([np.ctypeslib.as_array(lmp.extract_variable(f"{self.prefix}{c}", None, 2), shape=(n,))
                         for c in COLL])

    def _kinetic(self, frame: Frame, coordinate: np.ndarray) -> np.ndarray:
        """Raw kinetic moments of the mobile disks binned by ``coordinate`` (their y, or ỹ; σ)."""
        m = frame.mobile
        vx, vy = frame.v[m, 0], frame.v[m, 1]
        w = frame.omega[m, 2] if frame.omega is not None else np.zeros_like(vx)
        n = self.edges.size - 1
        idx = np.clip(np.searchsorted(self.edges, coordinate, side="right") - 1, 0, n - 1)
        v2 = vx * vx + vy * vy
        weights = (None, vx, vy, vx * vx, vy * vy, vx * vy, v2 * vy, v2, w, w * w, w * vy, w * w * vy)
        return np.array([np.bincount(idx, weights=q, minlength=n) for q in weights])

    def sample(self, frame: Frame) -> dict:
        coll = self._collisional()  # every rank may read the fix; only rank 0 keeps it
        if self.ctx.root:
            self.frames_coll.append(coll)
            self.frames_kin.append(self._kinetic(frame, frame.x[frame.mobile, 1]))
        return {}

    def fields(self, kin: np.ndarray, coll: np.ndarray, n_frames: int, area: np.ndarray | None = None) -> dict:
        """Slab fields (paper units) from kinetic moments summed over ``n_frames`` frames and collisional
        step averages summed over the same samples.

        ``area`` is the slab area (σ²) summed over the frames, L h per frame by default; the collisional parts
        are forces across the bin edges per unit x-length (L), slab-averaged (module docstring)."""
        s, g = self.scene, self.geo
        L, h, mass = s.length, g["h"], s.particles.mass
        inertia = mass * s.particles.diameter**2 / 8
        slab_area = L * h
        K = dict(zip(KIN, kin))
        C = {k: v / n_frames for k, v in zip(COLL, coll)}
        with np.errstate(invalid="ignore", divide="ignore"):
            N = K["n"]
            ux, uy, om = K["vx"] / N, K["vy"] / N, K["w"] / N
            norm = slab_area * n_frames if area is None else np.where(area > 0, area, np.nan)
            Pxy_k = mass * (K["vxy"] - N * ux * uy) / norm
            Pyy_k = mass * (K["vyy"] - N * uy * uy) / norm
            Pxx_k = mass * (K["vxx"] - N * ux * ux) / norm
            u2 = ux * ux + uy * uy
            # Σ |c|² c_y with c = v − u, expanded in the raw moments
            c2cy = (K["v2vy"] - uy * K["v2"] - 2 * ux * K["vxy"] - 2 * uy * K["vyy"]
                    + 2 * uy * (ux * K["vx"] + uy * K["vy"]) + u2 * K["vy"] - N * u2 * uy)
            qy_k = 0.5 * mass * c2cy / norm
            # Σ (ω − Ω)² c_y
            wwcy = (K["wwvy"] - uy * K["ww"] - 2 * om * (K["wvy"] - uy * K["w"]) + om * om * (K["vy"] - N * uy))
            qy_rot = 0.5 * inertia * wwcy / norm
        p = g.get("pad", 0)
        inner = slice(p, p + self.edges.size - 1)
        slab, plane = collisional_slabs(C, g, L)
        u = s.units
        # the per-atom virial's energy flux uses each disk's own velocity: in the slab's flow frame it loses the
        # work of the collisional stress on the mean flow, u_x Σ(−S_xy) + u_y Σ(−S_yy) (the half-split sums)
        qc_lab = C["qc"][inner]
        qc_flow = qc_lab + np.nan_to_num(ux) * C["sxy"][inner] + np.nan_to_num(uy) * C["syy"][inner]
        out = {
            "nu": N * math.pi * s.particles.diameter**2 / 4 / norm,
            **flow_fields(N, K["vx"], K["vy"], K["vxx"], K["vyy"], s.walls.U),
            "Pxy_k": Pxy_k / u.stress, "Pyy_k": Pyy_k / u.stress, "Pxx_k": Pxx_k / u.stress,
            "Pxy_c": slab["x"][inner] / u.stress, "Pyy_c": slab["y"][inner] / u.stress,
            "Pxx_c": -C["sxx"][inner] / slab_area / u.stress,
            "qy_k": qy_k / u.heat_flux, "qy_rot": qy_rot / u.heat_flux,
            "qy_c": qc_flow / slab_area / u.heat_flux,
            "Jy_k": 0.5 * (mass * K["v2vy"] + inertia * K["wwvy"]) / norm / u.heat_flux,
            "Jy_c": qc_lab / slab_area / u.heat_flux,
            "e": 0.5 * (mass * K["v2"] + inertia * K["ww"]) / norm / u.stress,
            "Pxy_plane": plane["x"][p:p + self.edges.size] / u.stress,
            "Pyy_plane": plane["y"][p:p + self.edges.size] / u.stress,
        }
        for a in ("xy", "yy", "xx"):
            out[f"P{a}"] = out[f"P{a}_k"] + out[f"P{a}_c"]
        out["qy"] = out["qy_k"] + out["qy_rot"] + out["qy_c"]
        out["Jy"] = out["Jy_k"] + out["Jy_c"]
        return out

    def _fields_of(self, kin, coll, area) -> dict:
        return self.fields(kin.sum(axis=0), coll.sum(axis=0), len(kin), None if area is None else area.sum(axis=0))

    def close_window(self, t0, t1):
        if not self.ctx.root or not self.frames_kin:
            return
        kin, coll = np.array(self.frames_kin), np.array(self.frames_coll)
        area = np.array(self.frames_area) if self.frames_area else None
        nb = min(self.scene.measure.blocks, len(kin))
        areas = [None] * nb if area is None else np.array_split(area, nb)
        parts = list(zip(np.array_split(kin, nb), np.array_split(coll, nb), areas))
        mean = self._fields_of(kin, coll, area)
        arrays = dict(mean)
        if nb >= 2:
            blocks = [self._fields_of(*p) for p in parts]
            for k in mean:
                b = np.array([x[k] for x in blocks])
                with np.errstate(invalid="ignore"), warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # slabs empty in all but one block
                    arrays[k + "_err"] = np.nanstd(b, axis=0, ddof=1) / math.sqrt(nb)
        if self.frames_inside:  # band frame: keep only slabs whose edges stayed inside the channel all window
            edge = np.all(self.frames_inside, axis=0)
            slab = edge[:-1] & edge[1:]
            for k, a in arrays.items():
                a = np.array(a, float)
                a[~(edge if a.size == edge.size else slab)] = np.nan
                arrays[k] = a
        self.store.append(t0, t1, arrays)
        self.frames_kin, self.frames_coll, self.frames_area, self.frames_inside = [], [], [], []


class StressBand(Stress):
    """The same tensor and flux against the distance ỹ from the band centreline (``stress-band.npz``).

    Each interval between two samples is binned, inside LAMMPS, in the band's frame at the sample that opens it:
    the fitted centreline (:func:`~shearstudy.dem.measurements.band.frame_centreline`) averaged over the last
    ``measure.band_frame_time`` (:class:`~shearstudy.dem.band.CentrelineSmoother`), stored in the atoms and
    continued along its tangent as they move (the deck's ``_stress_band_lines``),
    and its kinetic moments are those of the sample that closes it, binned in the same centreline.  The
    collisional P_ay are forces across the curves ỹ = const per unit x-length (exact by the method of planes,
    as in the x-averaged frame: the curves never cross); the kinetic parts and ν divide by the slab's
    accessible area.  A slab whose edges left the channel (−Δ/2 ≤ y ≤ Δ/2) at any x in any sample of a window
    is NaN in that window; an interval opened without a band (or the first after a resume) is skipped.
    """

    path = STRESS_BAND_PROFILES
    prefix = "sbcol"
    frame_name = "band"

    def geometry(self):
        g = band_stress_bins(self.scene)
        return g, g["y0"] + g["h"] * np.arange(g["bins"] + 1)

    def prepare(self, resume_step):
        super().prepare(resume_step)
        from shearstudy.dem import band as band_mod

        s = self.scene
        self.frame_acc = band_mod.BandFrameAccumulator(s.box.height, s.length, bin=self.geo["h"],
                                                       span=self.geo["y1"], diameter=s.particles.diameter)
        assert np.allclose(self.frame_acc.y_edges, self.edges)
        self.smoother = band_mod.CentrelineSmoother(s.measure.band_frame_time)
        self.active = None  # the centreline the running interval is binned in

    def _inside(self, cl) -> np.ndarray:
        """Whether each ỹ edge's curve y = y_c + ỹ √(1 + y_c′²) stays inside the channel at every x."""
        return cl.edges_inside(self.edges, self.frame_acc.x_grid)

    def _set_frame(self, cl) -> None:
        """Store the centreline in this rank's atoms for the next interval: its height, slope and 1/√(1 + slope²)
        at each atom's x and the atom's unwrapped x (the deck's ``fix sbframe``); a flat one before any band."""
        lmp = self.ctx.lmp
        n = lmp.extract_global("nlocal")
        x = np.array(lmp.numpy.extract_atom("x")[:n, 0])
        xu = np.array(lmp.numpy.extract_compute("sbxu", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:n])
        if cl is not None:
            yc, dy = cl.evaluate_with_slope(np.mod(x, self.scene.length))
        else:
            yc, dy = np.zeros(n), np.zeros(n)
        for name, values in (("d_sbyc", yc), ("d_sbsl", dy), ("d_sbis", 1.0 / np.sqrt(1.0 + dy**2)), ("d_sbx0", xu)):
            lmp.numpy.extract_atom(name)[:n] = values

    def sample(self, frame: Frame) -> dict:
        from shearstudy.dem.measurements.band import frame_centreline

        coll = self._collisional()
        # every rank fits and smooths the same centreline from the same frame
        cl = self.smoother.update(frame.t, frame_centreline(frame, self.scene))
        if self.ctx.root and self.active is not None:
            m = frame.mobile
            x, y = np.mod(frame.x[m, 0], self.scene.length), frame.x[m, 1]
            yt, slope = self.active.ytilde_with_slope(x, y)
            yt_new = self.frame_acc.ytilde(x, y, cl) if cl is not None else y  # no band: the flat frame y~ = y
            curve = curve_moments(yt, yt_new, slope, frame.v[m, 0], frame.v[m, 1], self.scene.particles.mass,
                                  self.edges)
            self.frames_coll.append(coll)
            self.frames_kin.append(np.vstack([self._kinetic(frame, yt), curve]))
            self.frames_area.append(self.frame_acc.accessible_area(self.active))
            self.frames_inside.append(self._inside(self.active))
        self._set_frame(cl)
        self.active = cl
        return {}

    def fields(self, kin, coll, n_frames, area=None) -> dict:
        """:meth:`Stress.fields` of the kinetic moments (the first ``len(KIN)`` rows of ``kin``) plus the momentum
        balance across the moving curves (:data:`CURVE_FIELDS`) from the :func:`curve_moments` rows after them:
        F_curve = P^c + Σ m v ẏ/(L h) − (momentum relabelled below per unit time)/L, and the content below minus
        above per unit x-length, each frame's, averaged over the frames (docs/physics.md §8)."""
        out = super().fields(kin[:len(KIN)], coll, n_frames, area)
        s, u = self.scene, self.scene.units
        L = s.length
        C = dict(zip(CURVE, np.asarray(kin)[len(KIN):] / n_frames))  # per-frame means
        dt_sample = s.measure.sample_every * s.dt_lammps  # LAMMPS time between frame moves
        for a in ("x", "y"):
            relabel = C[f"mv{a}_relabel"] / (L * dt_sample) / u.stress
            out[f"R{a}y"] = relabel
            out[f"F{a}y_curve"] = out[f"P{a}y_c"] + C[f"mv{a}_ydot"] / L / u.stress - relabel
            out[f"M{a}_split"] = (2 * C[f"mv{a}_below"] - C[f"mv{a}_all"]) / L / (u.stress * u.time)
        return out
