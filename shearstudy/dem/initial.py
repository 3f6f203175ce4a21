"""Warm starts (``initial.profile``): the mobile disks placed and moving as a given steady profile says.

A cold start (the paper's, Sec. II C) puts the disks at random in the channel with a Maxwellian at
``initial.theta`` and no mean flow; the dense band then forms, merges and straightens over thousands of time
units.  A warm start samples the state from a profile ν(y), u_x(y), θ(y) instead:

* **where the profile comes from** (:func:`profile_for`): a shipped name (``paper-nonrotational``,
  ``paper-rotational``: the committed study's steady band-frame profile on the channel's slabs,
  ``shearstudy/data/steady/<name>.npz``), a profiles file (``shearstudy-profiles`` format; several windows are
  averaged, u and θ weighted by ν), or a run folder (its windows from its steady onset, or its last tenth);
* **positions** (:func:`place`): rows of disks across the channel, each row a slab of the target density:
  the row spacing is max(1.001σ, √(πσ²/(4ν))) (a square lattice of the local ν, never closer than one diameter
  in y), the disks of a row evenly spaced in x with a random phase and a jitter that keeps them a diameter
  apart; the count per row follows the cumulative target N(y) = N ∫ν dy/∫ν dy with the rounding carried
  over (so the total is exactly N), and each disk is moved up or down within its row's share of the gaps to
  its neighbours so the rows smear into the profile.  The densest rows (ν up to π/4 ≈ 0.785, the square lattice) fit; the
  profile is mapped onto the scene's channel by the fraction of its height, so it also seeds other heights;
* **velocities** (:func:`velocities`): c ~ Maxwellian of the local θ (per component variance T/m, T = θU²/8,
  Eq. 19) about u_x(y)·U/2 (Eq. 19's velocity unit); with rotation, spins about −½ ∂u_x/∂y (half the vorticity,
  the rolling of a frictional shear flow) with rotational variance T/I, I = mσ²/8.  The profile's flow is
  scaled to the scene's U.

A warm start from a steady **configuration** (``initial.state``, :func:`shearstudy.states.load_state`) keeps the disks where a
steady run had them: a shipped name (``shearstudy/data/states/<name>.npz``), a snapshots file (its last frame)
or a run folder (its last snapshot).  Each disk keeps its mean flow, the slab mean of u_x, u_y (and ω_z) about
its 1σ slab, and the slab's velocity fluctuations are handed out to its disks in a new, seeded order
(:func:`shearstudy.dem.refresh.permute_fluctuations`): every slab keeps its density, flow, temperature and
velocity distribution exactly, and the collisions that follow are new.  The band, its shape and its position
are those of the configuration; contact history (the tangential springs) starts from zero.

The state is written to ``initial.data`` in the run folder and read by the deck (``read_data ... add
append``).  Deterministic: the scene's ``time.seed`` seeds the generator.  docs/physics.md §9 says how soon a
warm start reaches the cold start's steady state and how the two compare.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shearstudy.errors import SceneError
from shearstudy.profiles import SHIPPED_STEADY, Profiles, check_source, shipped_steady_path

#: the closest two rows of disks come, in diameters (a row is a horizontal line of disk centres)
ROW_GAP = 1.001


def _mean(prof: Profiles) -> dict:
    """ν plain, u_x and θ ν-weighted over the windows of ``prof``; empty slabs ν = 0."""
    nu = np.where(np.isfinite(prof.nu), prof.nu, 0.0)
    w = nu.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(w > 0, np.nansum(nu * np.nan_to_num(prof.ux), axis=0) / w, np.nan)
        theta = np.where(w > 0, np.nansum(nu * np.nan_to_num(prof.theta), axis=0) / w, np.nan)
    return {"y_edges": np.asarray(prof.y_edges, float), "nu": nu.mean(axis=0), "ux": ux, "theta": theta}


def profile_for(spec: str) -> dict:
    """The profile ``initial.profile = spec`` names, as ``y_edges`` [σ] and per slab ``nu`` [1], ``ux`` [U/2] and
    ``theta`` [U²/8] (:func:`_mean` over its windows)."""
    problem = check_source(spec)
    if problem or not spec:
        raise SceneError([f"initial.profile = {spec!r}: {problem or 'a cold start has no profile'}"], "scene")
    if spec in SHIPPED_STEADY:
        return _mean(Profiles.load(shipped_steady_path(spec)))
    path = Path(spec)
    if path.is_file():
        return _mean(Profiles.load(path))
    from shearstudy.runfolder import RunFolder

    folder = RunFolder(path)
    prof = folder.profiles()
    t_steady = (folder.summary() or {}).get("t_steady")
    start = t_steady if t_steady is not None else prof.t_start[int(0.9 * prof.n_windows)]
    return _mean(prof.select(prof.t_start >= start - 1e-9))


def _on_channel(profile: dict, height: float) -> tuple[np.ndarray, np.ndarray]:
    """The profile's slab edges mapped onto the channel [−Δ/2, Δ/2] by the fraction of its own height, and its ν."""
    e = profile["y_edges"]
    frac = (e - e[0]) / (e[-1] - e[0])
    return -height / 2 + height * frac, np.clip(np.nan_to_num(profile["nu"]), 0.0, None)


def place(scene, profile: dict, rng: np.random.Generator) -> np.ndarray:
    """Positions (N, 2) [σ] of the mobile disks: rows of the profile's local density (module docstring)."""
    n, d, L, H = scene.particles.n, scene.particles.diameter, scene.length, scene.box.height
    edges, nu = _on_channel(profile, H)
    if nu.sum() <= 0:
        raise SceneError([f"initial.profile = {scene.initial.profile!r}: the profile holds no disks (ν = 0)"], scene.name)
    lo, hi = -H / 2 + d / 2, H / 2 - d / 2  # centres inside the wall crests, as the cold start
    cum = np.concatenate([[0.0], np.cumsum(nu * np.diff(edges))])
    target = lambda y: n * np.interp(y, edges, cum) / cum[-1]  # noqa: E731 (disks below height y)
    local_nu = lambda y: float(np.interp(y, 0.5 * (edges[1:] + edges[:-1]), nu))  # noqa: E731
    per_row_max = int(math.floor(L / (ROW_GAP * d)))
    rows, y, placed = [], -H / 2, 0  # y: the bottom of the next row's band of the channel
    while y < H / 2 - 1e-9 and placed < n:
        gap = max(ROW_GAP * d, math.sqrt(math.pi * d * d / 4 / max(local_nu(y + ROW_GAP * d / 2), 1e-6)))
        y_row = min(max(y + gap / 2, lo if not rows else rows[-1][0] + ROW_GAP * d), hi)
        if rows and y_row - rows[-1][0] < ROW_GAP * d - 1e-12:
            break  # no room for another row below the top crest
        top = y + gap if y + gap < H / 2 - ROW_GAP * d else H / 2
        k = min(per_row_max, max(0, int(round(target(top) - placed))), n - placed)
        if k:
            rows.append((y_row, k))
            placed += k
        y = top
    if placed < n:  # the last rows take what rounding left, where there is room
        for i in range(len(rows) - 1, -1, -1):
            extra = min(per_row_max - rows[i][1], n - placed)
            rows[i] = (rows[i][0], rows[i][1] + extra)
            placed += extra
    if placed < n:
        raise SceneError([f"initial.profile = {scene.initial.profile!r}: {n} disks do not fit in rows of this "
                          f"profile (room for {placed}); the profile is denser than a square lattice allows"],
                         scene.name)
    xy = []
    heights = [y_row for y_row, _ in rows]
    for i, (y_row, k) in enumerate(rows):
        a = L / k
        jitter = max(0.0, (a - ROW_GAP * d) / 2) * 0.9
        x = (rng.uniform(0, a) + a * np.arange(k) + rng.uniform(-jitter, jitter, k)) % L
        # each disk also moves up or down inside its row's share of the gaps, so that the rows smear into the
        # profile: neighbouring rows stay at least ROW_GAP·σ apart, and none leaves the crests
        below = y_row - heights[i - 1] if i > 0 else 2 * (y_row - lo) + ROW_GAP * d
        above = heights[i + 1] - y_row if i + 1 < len(rows) else 2 * (hi - y_row) + ROW_GAP * d
        dy = 0.45 * max(0.0, min(below, above) - ROW_GAP * d)
        xy.append(np.column_stack([x, y_row + rng.uniform(-dy, dy, k)]))
    return np.vstack(xy)


def velocities(scene, profile: dict, y: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Velocities (N, 2) and spins (N,) in LAMMPS units at heights ``y`` [σ] (module docstring)."""
    s = scene
    edges, _ = _on_channel(profile, s.box.height)
    centres = 0.5 * (edges[1:] + edges[:-1])
    ok_u, ok_t = np.isfinite(profile["ux"]), np.isfinite(profile["theta"]) & (profile["theta"] > 0)
    ux = np.interp(y, centres[ok_u], profile["ux"][ok_u]) * s.walls.U / 2
    T = np.interp(y, centres[ok_t], profile["theta"][ok_t]) * s.walls.U**2 / 8
    m = s.particles.mass
    v = np.column_stack([ux, np.zeros_like(ux)]) + rng.normal(size=(y.size, 2)) * np.sqrt(T / m)[:, None]
    v -= v.mean(axis=0) - np.array([ux.mean(), 0.0])  # no net momentum beyond the profile's own flow
    omega = np.zeros(y.size)
    if s.contact.tangential:
        inertia = m * s.particles.diameter**2 / 8
        dudy = np.gradient(np.interp(centres, centres[ok_u], profile["ux"][ok_u]) * s.walls.U / 2, centres)
        omega = -0.5 * np.interp(y, centres, dudy) + rng.normal(size=y.size) * np.sqrt(T / inertia)
    return v, omega


def state_start(scene, state: dict, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (N, 2) [σ], velocities (N, 2) and spins (N,) [LAMMPS units] of a start from ``state``: the
    configuration's positions, and in every slab of :data:`shearstudy.dem.refresh.SLAB` its velocity (and spin)
    fluctuations handed out anew (module docstring).  The configuration's velocities in U/2 become LAMMPS units at the
    scene's U (Eq. 19's velocity unit), and its spins are scaled by the ratio of the two wall speeds (unscaled
    where the configuration does not record its own)."""
    from shearstudy.dem.refresh import SLAB, permute_fluctuations

    xy = np.column_stack([state["x"] % scene.length, state["y"]])
    fresh = scene.initial.velocities == "fresh"  # 'kept': every disk moves on as the configuration stored it
    v = np.column_stack([state["ux"], state["uy"]]) * scene.walls.U / 2
    if fresh:
        v = permute_fluctuations(xy[:, 1], v, SLAB, rng)
    omega = np.zeros(xy.shape[0])
    if scene.contact.tangential:
        ratio = scene.walls.U / state["U"] if np.isfinite(state.get("U", math.nan)) else 1.0
        omega = np.asarray(state["omega"], float) * ratio
        if fresh:
            omega = permute_fluctuations(xy[:, 1], omega, SLAB, rng)[:, 0]
    return xy, v, omega


def write_data(path: Path, scene) -> Path:
    """The warm start of ``scene`` as a LAMMPS data file for ``read_data ... add append`` (atom style sphere)."""
    from shearstudy.dem.deck import MOBILE, y_bounds

    s = scene
    rng = np.random.default_rng(s.time.seed)
    if s.initial.state:
        from shearstudy.states import load_state

        xy, v, omega = state_start(s, load_state(s.initial.state), rng)
        what = (f"the steady configuration {s.initial.state!r}, with fresh velocity fluctuations"
                if s.initial.velocities == "fresh" else
                f"the steady configuration {s.initial.state!r}, every disk with its stored velocity")
    else:
        profile = profile_for(s.initial.profile)
        xy = place(s, profile, rng)
        v, omega = velocities(s, profile, xy[:, 1], rng)
        what = f"the profile {s.initial.profile!r}"
    ylo, yhi = y_bounds(s)
    d = s.particles.diameter
    density = s.particles.mass / (math.pi * d**3 / 6)  # LAMMPS's sphere density; the deck sets the mass again
    rows = [f"# warm start of {s.name!r} from {what} (shearstudy.dem.initial)", "",
            f"{xy.shape[0]} atoms", "2 atom types", "", f"0 {float(s.length)!r} xlo xhi", f"{float(ylo)!r} {float(yhi)!r} ylo yhi",
            "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    f = lambda x: repr(float(x))  # noqa: E731 (full precision, plain text)
    rows += [f"{i + 1} {MOBILE} {f(d)} {f(density)} {f(x)} {f(y)} 0.0" for i, (x, y) in enumerate(xy)]
    rows += ["", "Velocities", ""]
    rows += [f"{i + 1} {f(vx)} {f(vy)} 0.0 0.0 0.0 {f(w)}" for i, ((vx, vy), w) in enumerate(zip(v, omega))]
    path = Path(path)
    path.write_text("\n".join(rows) + "\n")
    return path
