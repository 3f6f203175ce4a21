"""One steady run, or several seeds, as slab means in either frame (:mod:`shearstudy.study.local`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from shearstudy.checks import integer, number
from shearstudy.errors import InputError
from shearstudy.profiles import momentum_content, momentum_split
from shearstudy.study.local.slabs import N_BATCHES, window_average

# -- one steady run ----------------------------------------------------------------------------------------
_SLAB_FIELDS = ("nu", "ux", "theta", "Pxy", "Pyy", "qy", "chi", "Pyy_c", "Sxy", "Syy", "Fxy", "Fyy", "Jy",
                "Jy_pairs", "Se")


@dataclass(frozen=True)
class SteadyRun:
    """The steady means over [t0, t1] of one run, or of several seeds (:func:`combine_runs`).

    Per slab (arrays over the slabs, bottom to top; each with ``*_err``): ``nu`` [1], ``ux`` [U/2], ``theta``
    [U²/8] (``profiles.npz``); ``Pxy``, ``Pyy`` [ρ_pU²/4] (kinetic + collisional), ``qy`` [ρ_pU³/8] (kinetic +
    spin + collisional; ``stress.npz``); ``chi`` [ρ_pU³/(8σ)], the measured loss rate of mobile pairs π D/(2Lh)
    (``dissipation.npz``; NaN without that measurement).

    Walls: ``u_top``, ``u_bot`` [U/2] the mean wall velocities; ``tau_top``, ``tau_bot``, ``p_top``, ``p_bot``
    [ρ_pU²/4] the shear and normal stress of the gas on each wall (:func:`~shearstudy.study.measurements.
    wall_stresses`: τ_top = πf_x,top/(LU²), τ_bot = −πf_x,bot/(LU²), p likewise); ``gamma_wall`` [ρ_pU³/8] the
    loss of the mobile–wall contacts per wall and unit wall length, ½·π(D_pw + Dt_pw)/(2L) (``dissipation.csv``;
    the file holds both walls together, so this is their mean); ``wall_power`` [ρ_pU³/8] the power both walls put
    in per unit length (= 2|τ|u_w) and ``dEdt`` the energy drift per unit length.  Each with ``*_err``.

    ``frame``: ``"x-averaged"`` (slabs of y, the channel from wall crest to wall crest) or ``"band"`` (slabs of
    the distance ỹ from the band centreline, only those inside the channel; :func:`steady_run`).

    ``Sxy``, ``Syy`` [ρ_pU²/4] the storage terms of the momentum balance (:func:`momentum_storage`): what the x-
    and y-momentum content of the channel on either side of each slab gained over [t0, t1], per unit time,
    which the slab stress minus the wall stress must cancel (docs/physics.md §8); in the band frame the same
    from the content below and above each moving curve ỹ = const, measured frame by frame (NaN in files
    written before that measurement).
    ``Fxy``, ``Fyy`` [ρ_pU²/4] the whole momentum flux across the slab: the stress plus what the mean flow
    carries, P_xy + ν u_x u_y and P_yy + ν u_y², window by window (the stresses are taken about each window's
    mean flow, so a band that moves carries momentum across the channel outside them; docs/physics.md §8), with
    the batch error of the sum (the two parts' fluctuations largely cancel); in the band frame the flux across
    the moving curves, with what their moves relabel (``Fxy_curve``; NaN in older files).
    ``dMx_dt``, ``dMy_dt`` [ρ_pU²/4] the rate at which the whole channel's x- and y-momentum per unit length changed
    over [t0, t1] (first and last windows; error from the window-to-window scatter), which the walls' stresses
    must differ by: τ_top − τ_bot = −dM_x/dt.
    ``Jy`` [ρ_pU³/8] the energy flux in the channel frame (kinetic with spin + collisional, ``stress.npz``),
    ``Jy_pairs`` the same with the collisional part from the contacts (``stress-pairs.npz``, which carries the
    couple part with friction; NaN without it), and ``Se`` [ρ_pU³/8] the storage term of the energy balance,
    ½[ΔE_below − ΔE_above]/T of the kinetic energy content (translational + spin; NaN in the band frame).

    ``Pyy_c`` [ρ_pU²/4] the collisional part of ``Pyy`` (``stress.npz``; NaN where not given), and ``ebar`` the
    particle–particle normal restitution ē of the contact law, which sets the normal impulse of a collision
    with or without friction (``e`` is the one the closures use, Eq. (12) with friction): together they give
    the measured contact value of the pair distribution (docs/physics.md §8).
    """

    label: str
    seeds: tuple
    e: float
    tangential: bool
    nubar: float
    L: float
    y_edges: np.ndarray
    t0: float
    t1: float
    n_windows: int
    nu: np.ndarray
    nu_err: np.ndarray
    ux: np.ndarray
    ux_err: np.ndarray
    theta: np.ndarray
    theta_err: np.ndarray
    Pxy: np.ndarray
    Pxy_err: np.ndarray
    Pyy: np.ndarray
    Pyy_err: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    chi: np.ndarray
    chi_err: np.ndarray
    u_top: float = 1.0
    u_bot: float = -1.0
    tau_top: float = math.nan
    tau_top_err: float = math.nan
    tau_bot: float = math.nan
    tau_bot_err: float = math.nan
    p_top: float = math.nan
    p_top_err: float = math.nan
    p_bot: float = math.nan
    p_bot_err: float = math.nan
    gamma_wall: float = math.nan
    gamma_wall_err: float = math.nan
    wall_power: float = math.nan
    wall_power_err: float = math.nan
    dEdt: float = math.nan
    dEdt_err: float = math.nan
    frame: str = "x-averaged"
    Pyy_c: np.ndarray | None = None
    Pyy_c_err: np.ndarray | None = None
    ebar: float = math.nan
    dMx_dt: float = math.nan
    dMx_dt_err: float = math.nan
    dMy_dt: float = math.nan
    dMy_dt_err: float = math.nan
    Sxy: np.ndarray | None = None
    Sxy_err: np.ndarray | None = None
    Fxy: np.ndarray | None = None
    Fxy_err: np.ndarray | None = None
    Fyy: np.ndarray | None = None
    Fyy_err: np.ndarray | None = None
    Syy: np.ndarray | None = None
    Syy_err: np.ndarray | None = None
    Jy: np.ndarray | None = None
    Jy_err: np.ndarray | None = None
    Jy_pairs: np.ndarray | None = None
    Jy_pairs_err: np.ndarray | None = None
    Se: np.ndarray | None = None
    Se_err: np.ndarray | None = None

    def __post_init__(self):
        edges = np.asarray(self.y_edges, float)
        object.__setattr__(self, "y_edges", edges)
        n = edges.size - 1
        for name in _SLAB_FIELDS:
            for key in (name, name + "_err"):
                value = getattr(self, key)
                arr = np.full(n, np.nan) if value is None else np.asarray(value, float)
                if arr.shape != (n,):
                    raise InputError(f"{key} must have one value per slab ({n}), got shape {arr.shape}")
                object.__setattr__(self, key, arr)

    @property
    def y(self) -> np.ndarray:
        """Slab centres [σ]."""
        return 0.5 * (self.y_edges[1:] + self.y_edges[:-1])

    @property
    def h(self) -> np.ndarray:
        """Slab widths [σ]."""
        return np.diff(self.y_edges)

    @property
    def height(self) -> float:
        """Channel width Δ between the wall crests [σ]."""
        return float(self.y_edges[-1] - self.y_edges[0])

    @property
    def channel_nu(self) -> float:
        """Channel mean of the steady ν, (1/Δ) Σ ν h (docs/physics.md §4, E16) [1]."""
        ok = np.isfinite(self.nu)
        return float(np.sum(self.nu[ok] * self.h[ok]) / np.sum(self.h[ok]))

    @property
    def bulk_loss(self) -> tuple[float, float]:
        """∫χ dy over the channel [ρ_pU³/8] and its error (slab sum Σ χ h)."""
        return float(np.sum(self.chi * self.h)), float(math.sqrt(np.sum((self.chi_err * self.h) ** 2)))


def _load_folder(path: Path):
    """The :class:`~shearstudy.study.measurements.Run` of a run folder, or a one-line InputError."""
    from shearstudy.runfolder import RunFolder
    from shearstudy.study import measurements as meas

    folder = RunFolder(path)
    if not folder.is_run or not folder.profiles_file.exists():
        raise InputError(f"run = {str(path)!r} is not a DEM run folder with profiles.npz")
    return meas.load_run(path)


def _match(t_end_a, t_end_b) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the windows two files share (same end time)."""
    a, b = np.round(np.asarray(t_end_a, float), 6), np.round(np.asarray(t_end_b, float), 6)
    common = np.intersect1d(a, b)
    return np.searchsorted(a, common), np.searchsorted(b, common)


FRAMES = ("x-averaged", "band")


def _on_edges(data: dict, source_edges, target_edges) -> dict:
    """The per-slab arrays (windows × slabs) of ``data`` moved from ``source_edges`` onto ``target_edges``, both
    on one lattice of whole slabs (the band frame's), NaN where the source has no slab."""
    src, tgt = np.asarray(source_edges, float), np.asarray(target_edges, float)
    h = float(tgt[1] - tgt[0])
    n_src, n_tgt = src.size - 1, tgt.size - 1
    shift = int(round((src[0] - tgt[0]) / h))
    if abs(src[0] - tgt[0] - shift * h) > 1e-6 * h or not np.allclose(np.diff(src), h):
        raise InputError("the band-frame files do not share one lattice of slabs (measure.bin)")
    lo, hi = max(shift, 0), min(shift + n_src, n_tgt)  # target slabs the source covers
    out = {}
    for k, v in data.items():
        v = np.asarray(v)
        if v.ndim == 2 and v.shape[1] == n_src and v.dtype.kind == "f":
            a = np.full((v.shape[0], n_tgt), np.nan)
            if hi > lo:
                a[:, lo:hi] = v[:, lo - shift:hi - shift]
            out[k] = a
        else:
            out[k] = v
    return out


def _frame_files(r, frame: str):
    """(profiles, stress windows, dissipation windows or None, slab areas of the dissipation [σ²] or None) of a
    loaded run in ``frame``, every per-slab array on the profiles' slabs."""
    from shearstudy.dem.measurements import windows
    from shearstudy.profiles import Profiles
    from shearstudy.profiles import FIELDS
    from shearstudy.runfolder import DISSIPATION_BAND_PROFILES, STRESS_BAND_PROFILES, STRESS_PROFILES

    path = Path(r.path)
    stress_name = STRESS_PROFILES if frame == "x-averaged" else STRESS_BAND_PROFILES
    if not (path / stress_name).exists():
        raise InputError(f"run = {str(path)!r} has no {stress_name}: run it with measure.stress = true"
                         + (" and measure.band = true (or it never formed a band)" if frame == "band" else ""))
    st = windows.load(path / stress_name)
    if frame == "x-averaged":
        d = r.dissipation_profiles
        area = None if d is None else float(r.scene.length) * np.diff(r.profiles.y_edges)
        return r.profiles, st, d, area
    # ν, u and θ from the stress file's own disks: the same frame (the smoothed centreline) as its stresses
    p = Profiles(y_edges=st["y_edges"], t_start=st["t_start"], t_end=st["t_end"], meta=dict(st["meta"]),
                 **{k: st[k] for f in FIELDS for k in (f, f + "_err")})
    d, area = None, None
    if (path / DISSIPATION_BAND_PROFILES).exists():
        d = windows.load(path / DISSIPATION_BAND_PROFILES)
        d = _on_edges(d, d["y_edges"], p.y_edges)
        area = d["area"]
    return p, st, d, area


def steady_run(run, t0: float, t1: float | None = None, *, label: str | None = None,
               n_batches: int = N_BATCHES, frame: str = "x-averaged") -> SteadyRun:
    """The steady means of run folder ``run`` (a path or a loaded :class:`~shearstudy.study.measurements.Run`)
    over the profile windows inside [``t0``, ``t1``] (``t1`` None: to the end), as a :class:`SteadyRun`.

    ``frame`` (:data:`FRAMES`): ``"x-averaged"`` uses ``profiles.npz``, ``stress.npz`` and ``dissipation.npz``
    (slabs of y); ``"band"`` the same quantities against the distance ỹ from the band centreline
    (``stress-band.npz``, which holds ν, u and θ of its own disks, and ``dissipation-band.npz``, both in the
    time-averaged centreline's frame; docs/physics.md §8–9), on the ỹ slabs whose curves stayed inside the
    channel, so there is no wall layer.  ``dissipation.*`` is optional (``chi``,
    ``gamma_wall`` NaN without it).  ``label`` names the case (default: the scene name).  The wall values are
    frame-free.  Averages and errors: module docstring.
    """
    from shearstudy.study import measurements as meas

    t0 = number(t0, "t0", 0.0, math.inf)
    if t1 is not None:
        t1 = number(t1, "t1", t0, math.inf, lo_open=True)
    n_batches = integer(n_batches, "n_batches", 2)
    if frame not in FRAMES:
        raise InputError(f"frame = {frame!r} must be one of {', '.join(FRAMES)}")
    from shearstudy.runfolder import RunFolder

    r = run if isinstance(run, meas.Run) else _load_folder(Path(run))
    restitution = RunFolder(r.path).theory()  # e of the closures and the contact law's ē
    e = float(restitution["e"])
    p, st, d, area = _frame_files(r, frame)
    t_last = float(p.t_end[-1])
    t1 = t_last if t1 is None else t1
    ip, is_ = _match(p.t_end, st["t_end"])
    keep = (p.t_start[ip] >= t0 - 1e-9) & (p.t_end[ip] <= t1 + 1e-9)
    if not keep.any():
        raise InputError(f"t0, t1 = {t0:g}, {t1:g}: no {frame} profile window of {r.path} lies inside; allowed: an "
                         f"interval covering windows of [{float(p.t_start[0]):g}, {t_last:g}]")
    ip, is_ = ip[keep], is_[keep]
    if not np.allclose(st["y_edges"], p.y_edges):
        raise InputError(f"run = {str(r.path)!r}: the stress and profile files use different slabs")
    out = {}
    out["nu"], out["nu_err"] = window_average(p.nu[ip], p.nu_err[ip], n_batches=n_batches)
    w = np.where(np.isfinite(p.nu[ip]), p.nu[ip], 0.0)
    for name in ("ux", "theta"):
        out[name], out[name + "_err"] = window_average(getattr(p, name)[ip], getattr(p, name + "_err")[ip],
                                                       weights=w, n_batches=n_batches)
    h = np.diff(p.y_edges)
    L = float(r.scene.length)
    nan_slabs = np.full(h.size, np.nan)
    for name in ("Pxy", "Pyy", "qy", "Pyy_c", "Jy"):  # Pyy_c: the collisional part; Jy in files written since
        if name not in st:
            out[name], out[name + "_err"] = nan_slabs, nan_slabs.copy()
            continue
        err = st[name + "_err"][is_] if name + "_err" in st else None
        out[name], out[name + "_err"] = window_average(st[name][is_], err, n_batches=n_batches)
    out["Jy_pairs"], out["Jy_pairs_err"] = _energy_flux_from_contacts(r, st, is_, frame, n_batches, nan_slabs)
    totals = {}
    for name, stress, carried in (("Fxy", "Pxy", p.nu[ip] * p.ux[ip] * p.uy[ip]), ("Fyy", "Pyy", p.nu[ip] * p.uy[ip] ** 2)):
        if frame == "x-averaged":
            flux = st[stress][is_] + np.where(np.isfinite(carried), carried, 0.0)
            out[name], out[name + "_err"] = window_average(flux, n_batches=n_batches)
        elif name + "_curve" in st:  # across the moving curves, with what their moves relabel (docs/physics.md §8)
            out[name], out[name + "_err"] = window_average(st[name + "_curve"][is_], n_batches=n_batches)
        else:
            out[name], out[name + "_err"] = nan_slabs, nan_slabs.copy()
    span = float(p.t_end[ip[-1]] - p.t_start[ip[0]])  # the interval the storage terms are taken over
    for a, name in (("ux", "Sxy"), ("uy", "Syy")):
        if frame == "x-averaged":
            out[name], out[name + "_err"] = momentum_storage(p.nu[ip], getattr(p, a)[ip], h, span)
            content = momentum_content(p.nu[ip], getattr(p, a)[ip], h)[:, -1]  # the whole channel's
            if content.size >= 3:
                totals["dM" + a[1] + "_dt"] = float((content[-1] - content[0]) / span)
                totals["dM" + a[1] + "_dt_err"] = float(np.std(np.diff(content), ddof=1) / span)
        elif f"M{a[1]}_split" in st:  # the content below minus above each moving curve, measured per frame
            out[name], out[name + "_err"] = split_storage(st[f"M{a[1]}_split"][is_], span)
        else:  # files before the curve balance: the curves move with the band and do not reach the walls
            out[name], out[name + "_err"] = nan_slabs, nan_slabs.copy()
    if frame == "band" and "Fxy_curve" in st:
        # the balance across a curve ỹ = const holds over an interval the curve spends inside the channel: its
        # flux averaged over every window and its content at both ends.  A curve that leaves the channel in some
        # window cuts the wall disks, and its flux and content are not measured there (NaN): window_average
        # would average its flux over the other windows only, so such slabs hold no balance (docs/physics.md §8)
        throughout = np.all(np.isfinite(st["Fxy_curve"][is_]) & np.isfinite(st["Fyy_curve"][is_]), axis=0)
        for a in ("x", "y"):
            if f"M{a}_split" in st:
                throughout &= np.all(np.isfinite(st[f"M{a}_split"][is_]), axis=0)
        for name in ("Fxy", "Fyy", "Sxy", "Syy"):
            for key in (name, name + "_err"):
                out[key] = np.where(throughout, out[key], np.nan)
    if frame == "x-averaged" and "e" in st:
        energy = st["e"][is_]
        out["Se"], out["Se_err"] = momentum_storage(energy, np.ones_like(energy), h, span)
    else:
        out["Se"], out["Se_err"] = nan_slabs, nan_slabs.copy()
    out["chi"], out["chi_err"] = nan_slabs, nan_slabs.copy()
    if d is not None:
        ia, ib = _match(p.t_end[ip], d["t_end"])
        if ia.size:
            a = np.asarray(area, float)
            a = a[ib] if a.ndim == 2 else a
            with np.errstate(invalid="ignore", divide="ignore"):
                to_chi = math.pi / (2.0 * np.where(a > 0, a, np.nan))  # slab power -> χ = π D/(2 × slab area)
            D_err = d["D_err"][ib] if "D_err" in d else None
            out["chi"], out["chi_err"] = window_average(to_chi * d["D"][ib],
                                                        None if D_err is None else to_chi * D_err,
                                                        n_batches=n_batches)


    edges = p.y_edges
    if frame == "band":  # keep the ỹ slabs that hold every field (curves inside the channel, band present)
        full = np.isfinite(out["nu"]) & np.isfinite(out["Pyy"]) & np.isfinite(out["theta"])
        if not full.any():
            raise InputError(f"run = {str(r.path)!r}: no band-frame slab holds both profiles and stresses "
                             f"in [{t0:g}, {t1:g}]")
        k0, k1 = int(np.flatnonzero(full)[0]), int(np.flatnonzero(full)[-1]) + 1
        out = {k: v[k0:k1] for k, v in out.items()}
        edges = edges[k0:k1 + 1]
    walls = _wall_values(r, t0, t1)
    return SteadyRun(label=label if label is not None else str(r.scene.name), seeds=(int(r.seed),), e=e,
                     tangential=bool(r.scene.contact.tangential), nubar=float(r.scene.box.nubar), L=L,
                     y_edges=edges, t0=t0, t1=t1, n_windows=int(ip.size), frame=frame,
                     ebar=float(restitution.get("ebar", e)), **out, **walls, **totals)


def _energy_flux_from_contacts(r, st, is_, frame: str, n_batches: int, nan_slabs) -> tuple[np.ndarray, np.ndarray]:
    """The channel-frame energy flux with its collisional part from the contacts (``stress-pairs.npz``) on the
    stress windows ``is_``: J_y = J^k_y (``stress.npz``) + J^c_y (contacts), window by window; NaN without the
    contact measurement, in the band frame, or in files that predate J_y."""
    from shearstudy.dem.measurements import windows
    from shearstudy.runfolder import STRESS_PAIRS_PROFILES

    path = Path(r.path) / STRESS_PAIRS_PROFILES
    if frame != "x-averaged" or not path.exists() or "Jy_k" not in st:
        return nan_slabs, nan_slabs.copy()
    pairs = windows.load(path)
    ia, ib = _match(st["t_end"][is_], pairs["t_end"])
    if ia.size != np.size(is_):
        return nan_slabs, nan_slabs.copy()
    return window_average(st["Jy_k"][is_][ia] + pairs["Jy_c"][ib], n_batches=n_batches)


def momentum_storage(nu, u, h, span: float) -> tuple[np.ndarray, np.ndarray]:
    """The storage term S(y) of the x-averaged momentum balance over one averaging interval, per slab.

    Momentum conservation averaged over x (periodic) and over an interval of length T (docs/physics.md §8) is
    exact in any state: the content below a plane y, M_below(y) = ∫_{−Δ/2}^y ν u dy', changes only by the wall
    stress and the stress across the plane, T [P(y) − P_bot] = −ΔM_below(y), and likewise from the top,
    T [P(y) − P_top] = +ΔM_above(y).  Their mean is  P(y) − ½(P_bot + P_top) + S(y) = 0  with
    S(y) = ½ [ΔM_below(y) − ΔM_above(y)] / T, which this returns (the steady balance drops it).

    ``nu`` [1], ``u`` [U/2] (one velocity component): the windows (axis 0) × slabs of the interval, in time
    order; ``h`` the slab widths [σ]; ``span`` = T [2σ/U], from the first window's start to the last one's end.
    ν u is the momentum density in units ρ_p U/2 (ρ = ν ρ_p), so S comes in ρ_pU²/4, the stresses' unit.  At a
    slab's centre its own content counts half to each side.  ΔM is estimated from the first and last windows'
    means (their centres lie one window inside the interval: a bias of the order of the window over T); its
    error is the window-to-window scatter of M, std(diff M)/√2 for each of the two, so err S = ½ std(diff D)/T
    with D = M_below − M_above.  Empty slabs (NaN) hold no momentum.  Fewer than two windows: NaN.  The same
    holds for any conserved density: with ``nu`` the energy per area and ``u`` = 1 it is the energy balance's
    storage term.
    """
    return split_storage(momentum_split(nu, u, h), span)


def split_storage(d, span: float) -> tuple[np.ndarray, np.ndarray]:
    """S = ½ [D(last window) − D(first window)] / ``span`` per slab, D = M_below − M_above the content split of
    each window (windows × slabs, time order), and its error ½ std(diff D)/span (:func:`momentum_storage`)."""
    d = np.asarray(d, float)
    n = d.shape[1]
    if d.shape[0] < 2:
        return np.full(n, np.nan), np.full(n, np.nan)
    storage = 0.5 * (d[-1] - d[0]) / span
    err = 0.5 * np.std(np.diff(d, axis=0), axis=0, ddof=1) / span if d.shape[0] > 2 else np.full(n, np.nan)
    return storage, err


def _wall_values(r, t0: float, t1: float) -> dict:
    """The frame-free wall values of :class:`SteadyRun` over (t0, t1] of a loaded run."""
    from shearstudy.study import measurements as meas

    L = float(r.scene.length)
    ts = r.ts
    k = (ts["t"] > t0) & (ts["t"] <= t1 + 1e-9)
    sliced = replace(r, ts={c: v[k] for c, v in ts.items()},
                     dissipation=None if r.dissipation is None else
                     {c: v[(r.dissipation["t"] > t0) & (r.dissipation["t"] <= t1 + 1e-9)]
                      for c, v in r.dissipation.items()})
    ws = meas.wall_stresses(sliced, t0)
    walls = {key: ws[key] for key in ("tau_top", "tau_top_err", "tau_bot", "tau_bot_err", "p_top", "p_top_err",
                                      "p_bot", "p_bot_err")}
    U = float(r.scene.walls.U)
    for c, name in (("vwall_top", "u_top"), ("vwall_bot", "u_bot")):
        v = ts[c][k] if c in ts else np.zeros(0)
        if np.isfinite(v).any():  # Eq. (8) walls move with the gas; prescribed walls (empty column) move at ±U/2
            walls[name] = float(np.nanmean(2.0 * v / U))
    eb = meas.energy_balance(sliced, t0)
    walls.update(wall_power=eb["wall_power"], wall_power_err=eb["wall_power_err"], dEdt=eb["dEdt"],
                 dEdt_err=eb["dEdt_err"])
    dis = sliced.dissipation
    if dis is not None and dis["t"].size >= 2:
        per_wall = 0.5 * math.pi / (2.0 * L)  # (mU²/2)/(2σ/U) of both walls -> ρ_pU³/8 per wall per length
        tang = dis["Dt_pw"] if "Dt_pw" in dis else np.zeros_like(dis["D_pw"])
        loss = per_wall * (dis["D_pw"] + np.where(np.isfinite(tang), tang, 0.0))
        walls["gamma_wall"], walls["gamma_wall_err"] = meas.block_mean(loss)
    return walls


_WALL_SCALARS = ("u_top", "u_bot", "tau_top", "tau_bot", "p_top", "p_bot", "gamma_wall", "wall_power", "dEdt",
                 "dMx_dt", "dMy_dt")


def combine_slabs(values, errors) -> tuple[np.ndarray, np.ndarray]:
    """Slab by slab over seeds (rows of ``values``, ``errors``: seeds × slabs), the seed mean ± the larger of the
    seed-to-seed standard error and the combined within-seed error (:func:`shearstudy.study.measurements.combine`)."""
    from shearstudy.study.measurements import combine

    v, e = np.asarray(values, float), np.asarray(errors, float)
    both = [combine(v[:, k], e[:, k]) for k in range(v.shape[1])]
    return np.array([m for m, _ in both]), np.array([b for _, b in both])


def combine_runs(runs: Sequence[SteadyRun], label: str | None = None) -> SteadyRun:
    """The seed mean of steady runs on the same slabs: every slab field and wall value as the mean over seeds ±
    the larger of the seed-to-seed standard error and the combined within-seed error
    (:func:`shearstudy.study.measurements.combine`).  One run is returned unchanged."""
    from shearstudy.study.measurements import combine

    runs = _steady_list(runs)
    if len(runs) == 1:
        return runs[0] if label is None else replace(runs[0], label=label)
    if len({r.frame for r in runs}) > 1:
        raise InputError("runs must share one frame to be combined (x-averaged or band), got "
                         + ", ".join(sorted({r.frame for r in runs})))
    if runs[0].frame == "band":  # each seed keeps the ỹ slabs inside its channel: combine on their union
        runs = _on_union(runs)
    ref = runs[0]
    for r in runs[1:]:
        if r.y_edges.shape != ref.y_edges.shape or not np.allclose(r.y_edges, ref.y_edges):
            raise InputError("runs must share one set of slabs (same box.height and measure.bin) to be combined")
        if abs(r.e - ref.e) > 1e-9:
            raise InputError(f"runs must share one restitution e to be combined (got {ref.e:g} and {r.e:g})")
    kw = {}
    for name in _SLAB_FIELDS:
        kw[name], kw[name + "_err"] = combine_slabs([getattr(r, name) for r in runs],
                                                    [getattr(r, name + "_err") for r in runs])
    for name in _WALL_SCALARS:
        vals = [getattr(r, name) for r in runs]
        errs = [getattr(r, name + "_err", 0.0) for r in runs]
        kw[name], err = combine(vals, errs)
        if hasattr(ref, name + "_err"):
            kw[name + "_err"] = err
    return replace(ref, label=label if label is not None else ref.label,
                   seeds=tuple(s for r in runs for s in r.seeds), n_windows=sum(r.n_windows for r in runs),
                   t0=min(r.t0 for r in runs), t1=max(r.t1 for r in runs), **kw)


def _on_union(runs: list[SteadyRun]) -> list[SteadyRun]:
    """Band-frame steady runs on the union of their ỹ slabs (one lattice; NaN where a seed has no slab)."""
    h = float(runs[0].h[0])
    lo, hi = min(r.y_edges[0] for r in runs), max(r.y_edges[-1] for r in runs)
    edges = lo + h * np.arange(int(round((hi - lo) / h)) + 1)
    out = []
    for r in runs:
        names = [n for f in _SLAB_FIELDS for n in (f, f + "_err")]
        moved = _on_edges({n: getattr(r, n)[None, :] for n in names}, r.y_edges, edges)
        out.append(replace(r, y_edges=edges, **{n: moved[n][0] for n in names}))
    return out


def _steady_list(runs, t0=None, t1=None, n_batches: int = N_BATCHES) -> list[SteadyRun]:
    """``runs`` (one or a sequence of SteadyRun, run folders or loaded runs) as a list of SteadyRun."""
    if isinstance(runs, Mapping):
        raise InputError("runs must be one run or a sequence of runs here (a mapping case -> runs only for wall_laws)")
    if isinstance(runs, (SteadyRun, str, Path)) or not isinstance(runs, Sequence):
        runs = [runs]
    out = []
    for r in runs:
        if isinstance(r, SteadyRun):
            out.append(r)
            continue
        if t0 is None:
            raise InputError("t0 is required when runs are given as run folders (the start of the steady windows)")
        out.append(steady_run(r, t0, t1, n_batches=n_batches))
    if not out:
        raise InputError("runs must name at least one run")
    return out
