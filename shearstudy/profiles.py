"""Hydrodynamic profiles across the channel: accumulation, derived fields, file format.

Everything here is in the paper's dimensionless units (Eq. 19):
lengths σ, time 2σ/U, velocity U/2 (u = 2v/U), temperature U²/8 (θ = 8T/U²).

Two pieces:

* :class:`ProfileAccumulator` collects *raw moments* per slab (count, momentum,
  kinetic energy) frame by frame, in blocks, and derives ν, u_x, u_y, θ after
  (velocity = momentum / count, temperature = kinetic energy minus the
  energy of the slab's mean flow), as MercuryCG does.  Both the on-the-fly
  sampler (``sampling.py``) and the dump reader (``dumps.py``) feed it, so the
  two sources give the same numbers by construction of the arithmetic.
* :class:`Profiles`, the one file format shared by DEM and hydrodynamics:
  arrays of shape (n_windows, n_bins) with their standard errors and a JSON
  metadata block (units, bin edges, provenance), stored in a single ``.npz``.
  npz is numpy's own container (no extra dependency, memory-maps, readable
  from any numpy); the metadata rides inside it as a JSON string so the file
  describes itself.

Definitions (Saitoh & Hayakawa 2007, Sec. II C):

* ν(y) = Σ_{i∈C} (π d²/4) / (L h): area fraction of the slab C of height h.
* u(y) = 2 ⟨c⟩_C / U: the slab's mean velocity, units U/2.
* θ(y) = 8 T / U², T = (1/2n) Σ_{i∈C} (c_i − v)² (Eq. 11), with v the slab's
  mean velocity over the same frames.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shearstudy.stats import nansem

#: the most slabs (or cells) one profile may have: a finer grid is a typo, and its windows would not fit in memory
MAX_SLABS = 1_000_000

FIELDS = ("nu", "ux", "uy", "theta")

UNITS = {
    "y": "sigma",
    "t": "2 sigma / U",
    "nu": "1 (area fraction)",
    "ux": "U/2",
    "uy": "U/2",
    "theta": "U^2/8",
}

FORMAT_VERSION = 1


@dataclass
class Profiles:
    """Profiles of ν, u_x, u_y, θ on slabs across the channel, per time window.

    Attributes
    ----------
    y_edges : (n_bins+1,) slab edges, units σ, from −Δ/2 to Δ/2.
    t_start, t_end : (n_windows,) window bounds, units 2σ/U.
    nu, ux, uy, theta : (n_windows, n_bins) fields, units as in :data:`UNITS`.
    nu_err, ux_err, uy_err, theta_err : standard errors (same shape); NaN where
        not estimable (a single block, or a hydrodynamic solution).
    meta : free-form JSON-serialisable provenance (source, scene, nubar, e, ...).
    """

    y_edges: np.ndarray
    t_start: np.ndarray
    t_end: np.ndarray
    nu: np.ndarray
    ux: np.ndarray
    uy: np.ndarray
    theta: np.ndarray
    nu_err: np.ndarray | None = None
    ux_err: np.ndarray | None = None
    uy_err: np.ndarray | None = None
    theta_err: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.y_edges = np.asarray(self.y_edges, float)
        self.t_start = np.atleast_1d(np.asarray(self.t_start, float))
        self.t_end = np.atleast_1d(np.asarray(self.t_end, float))
        shape = (self.t_start.size, self.y_edges.size - 1)
        for name in FIELDS:
            arr = np.asarray(getattr(self, name), float).reshape(shape)
            setattr(self, name, arr)
            err = getattr(self, name + "_err")
            err = np.full(shape, np.nan) if err is None else np.asarray(err, float).reshape(shape)
            setattr(self, name + "_err", err)

    # -- geometry -----------------------------------------------------------
    @property
    def y(self) -> np.ndarray:
        """Slab centres, units σ."""
        return 0.5 * (self.y_edges[1:] + self.y_edges[:-1])

    @property
    def h(self) -> np.ndarray:
        """Slab widths, units σ."""
        return np.diff(self.y_edges)

    @property
    def t(self) -> np.ndarray:
        """Window centres, units 2σ/U."""
        return 0.5 * (self.t_start + self.t_end)

    @property
    def n_windows(self) -> int:
        return self.t_start.size

    def window_index(self, t: float) -> int:
        """Index of the window whose end time is closest to ``t`` (units 2σ/U)."""
        return int(np.argmin(np.abs(self.t_end - t)))

    def at(self, t: float) -> dict:
        """Fields of the window ending closest to ``t``: dict of 1D arrays plus ``y``, ``t_start``, ``t_end``."""
        i = self.window_index(t)
        out = {"y": self.y, "t_start": self.t_start[i], "t_end": self.t_end[i]}
        for name in FIELDS:
            out[name] = getattr(self, name)[i]
            out[name + "_err"] = getattr(self, name + "_err")[i]
        return out

    def mean_nu(self, i: int = -1) -> float:
        """Channel mean of ν in window ``i``: (1/Δ) Σ ν h."""
        return float(np.sum(self.nu[i] * self.h) / np.sum(self.h))

    def select(self, keep) -> "Profiles":
        """The windows picked by index array or boolean mask ``keep``."""
        kw = {name: getattr(self, name)[keep] for name in FIELDS}
        kw.update({name + "_err": getattr(self, name + "_err")[keep] for name in FIELDS})
        return Profiles(y_edges=self.y_edges, t_start=self.t_start[keep], t_end=self.t_end[keep],
                        meta=dict(self.meta), **kw)

    def concat(self, later: "Profiles") -> "Profiles":
        """These windows followed by those of ``later`` (same slabs; metadata of ``later``)."""
        if not np.allclose(self.y_edges, later.y_edges):
            raise ValueError("cannot join profiles on different slabs")
        kw = {name: np.concatenate([getattr(self, name), getattr(later, name)])
              for name in FIELDS + tuple(f + "_err" for f in FIELDS)}
        return Profiles(y_edges=self.y_edges, t_start=np.concatenate([self.t_start, later.t_start]),
                        t_end=np.concatenate([self.t_end, later.t_end]), meta=dict(later.meta), **kw)

    # -- file format --------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        meta = dict(self.meta)
        meta.update(format="shearstudy-profiles", format_version=FORMAT_VERSION, units=UNITS)
        arrays = {name: getattr(self, name) for name in FIELDS}
        arrays.update({name + "_err": getattr(self, name + "_err") for name in FIELDS})
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, y_edges=self.y_edges, t_start=self.t_start, t_end=self.t_end,
                 meta=np.array(json.dumps(meta)), **arrays)
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Profiles":
        path = Path(path)
        if path.is_dir():
            path = path / "profiles.npz"
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            if meta.get("format") != "shearstudy-profiles":
                raise ValueError(f"{path} is not a shearstudy profile file")
            kw = {k: f[k] for k in f.files if k != "meta"}
        return cls(meta=meta, **kw)


#: steady profiles shipped for warm starts (``initial.profile``): the committed study's steady band-frame
#: profile of each paper case on the channel's slabs (``analysis/study/profiles/<case>-steady-band-channel.npz``)
SHIPPED_STEADY = ("paper-nonrotational", "paper-rotational")


def shipped_steady_path(name: str) -> Path:
    """The file of the shipped steady profile ``name`` (:data:`SHIPPED_STEADY`)."""
    from importlib import resources

    return Path(str(resources.files("shearstudy").joinpath(f"data/steady/{name}.npz")))


def check_source(spec: str) -> str | None:
    """None if ``spec`` names a usable source of a profile for a warm start (or is '', a cold start), else why
    not: a shipped name (:data:`SHIPPED_STEADY`), a profiles ``.npz`` file or a run folder with ``profiles.npz``."""
    if spec == "" or spec in SHIPPED_STEADY:
        return None
    path = Path(spec)
    if path.is_dir():
        return None if (path / "profiles.npz").exists() else f"run folder {spec!r} has no profiles.npz"
    if path.is_file():
        try:
            Profiles.load(path)
        except Exception as exc:  # noqa: BLE001 (any unreadable file is the same refusal)
            return f"{spec!r} is not a profiles file ({type(exc).__name__})"
        return None
    return (f"no such profile: give '' (a cold start), a shipped name ({', '.join(SHIPPED_STEADY)}), a profiles "
            ".npz file or a run folder")


def momentum_content(nu, u, h) -> np.ndarray:
    """M(y) = ∫_{bottom}^{y} ν u dy' at every slab edge, per window (windows × slabs + 1, M = 0 at the bottom
    edge): the momentum content per unit length below each edge, whose change over an interval enters the
    momentum balance as its storage term (docs/physics.md §8).  ``nu`` [1] and ``u`` [U/2] (one velocity
    component), windows × slabs; ``h`` the slab widths [σ].  Units ρ_p (U/2) σ (ρ = ν ρ_p).  Empty slabs (NaN)
    hold no momentum; with ``nu`` an energy per area and ``u`` = 1 it is the energy content."""
    nu, u = np.atleast_2d(np.asarray(nu, float)), np.atleast_2d(np.asarray(u, float))
    piece = np.where(np.isfinite(nu) & np.isfinite(u), nu * u, 0.0) * np.asarray(h, float)
    return np.concatenate([np.zeros((piece.shape[0], 1)), np.cumsum(piece, axis=1)], axis=1)


def momentum_split(nu, u, h) -> np.ndarray:
    """D(y) = M_below(y) − M_above(y) at every slab's centre, per window (:func:`momentum_content`; M linear
    inside a slab, so its own content counts half to each side).  Units ρ_p (U/2) σ."""
    M = momentum_content(nu, u, h)
    below = 0.5 * (M[:, :-1] + M[:, 1:])
    return 2.0 * below - M[:, -1:]


def flow_fields(n, jx, jy, kxx, kyy, U: float) -> dict:
    """Mean flow and temperature of the disks in each slab from their raw moments, in paper units.

    ``n`` count, ``jx``, ``jy`` Σv, ``kxx``, ``kyy`` Σv² (velocities in the simulation's unit, summed over the
    same frames; unit mass); ``U`` the wall speed in that unit.  Returns ``ux``, ``uy`` [U/2] and ``theta``
    [U²/8] from Eq. (11): T = (1/2n) Σ (c − v)², half the peculiar kinetic energy per particle (NaN in empty
    slabs)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        vx = jx / n
        vy = jy / n
        T = 0.5 * ((kxx - n * vx * vx) + (kyy - n * vy * vy)) / n
    return {"ux": 2 * vx / U, "uy": 2 * vy / U, "theta": 8 * T / U**2}


class ProfileAccumulator:
    """Accumulate raw per-slab moments frame by frame, and derive profiles per window.

    Parameters
    ----------
    y_edges : slab edges, units σ (particle centres outside the range are
        counted in the outermost slab, so that mass is conserved).
    length : box length L along x, units σ.
    diameter : particle diameter d, units σ (area πd²/4 per particle).
    U : relative wall speed in the simulation's velocity unit (u = 2v/U).
    blocks : number of blocks per window for the standard errors.

    Feed frames with :meth:`add` (positions and velocities in simulation
    units), close a window with :meth:`close_window` and collect all windows
    with :meth:`profiles`.
    """

    def __init__(self, y_edges, length: float, diameter: float = 1.0, U: float = 1.0, blocks: int = 5):
        self.y_edges = np.asarray(y_edges, float)
        self.nbins = self.y_edges.size - 1
        self.length = float(length)
        self.area = np.pi * diameter**2 / 4.0
        self.U = float(U)
        self.blocks = int(blocks)
        self._frames: list[np.ndarray] = []  # raw moments of each frame in the open window
        self._windows: list[tuple] = []  # (t0, t1, block sums (nb, 5, n_bins), frames per block)
        self._t0: float | None = None

    def moments(self, y, vx, vy) -> np.ndarray:
        """Raw moments of one frame: (5, n_bins) = count, Σvx, Σvy, Σvx², Σvy²."""
        y = np.asarray(y, float)
        idx = np.clip(np.searchsorted(self.y_edges, y, side="right") - 1, 0, self.nbins - 1)
        vx = np.asarray(vx, float)
        vy = np.asarray(vy, float)
        out = np.empty((5, self.nbins))
        for k, w in enumerate((None, vx, vy, vx * vx, vy * vy)):
            out[k] = np.bincount(idx, weights=w, minlength=self.nbins)
        return out

    def add(self, t: float, y, vx, vy) -> None:
        """Add one frame at time ``t`` (units 2σ/U)."""
        if self._t0 is None:
            self._t0 = t
        self._frames.append(self.moments(y, vx, vy))

    def add_moments(self, t: float, m: np.ndarray) -> None:
        if self._t0 is None:
            self._t0 = t
        self._frames.append(np.asarray(m, float))

    @property
    def n_frames(self) -> int:
        return len(self._frames)

    def close_window(self, t_start: float, t_end: float) -> None:
        """Close the open window [t_start, t_end] (units 2σ/U).

        Only per-block sums of the raw moments are kept, so memory does not
        grow with the number of frames.
        """
        if not self._frames:
            return
        frames = np.array(self._frames)
        nb = min(self.blocks, frames.shape[0])
        chunks = np.array_split(frames, nb, axis=0)
        sums = np.array([c.sum(axis=0) for c in chunks])
        counts = np.array([c.shape[0] for c in chunks])
        self._windows.append((t_start, t_end, sums, counts))
        self._frames = []
        self._t0 = None

    def fields(self, sums: np.ndarray, n_frames: int) -> dict:
        """Fields from raw moments ``sums`` (5, n_bins) summed over ``n_frames`` frames."""
        n, jx, jy, kxx, kyy = sums
        h = np.diff(self.y_edges)
        with np.errstate(invalid="ignore", divide="ignore"):
            nu = n * self.area / (self.length * h * n_frames)
        return {"nu": nu, **flow_fields(n, jx, jy, kxx, kyy, self.U)}

    def window_profile(self, sums: np.ndarray, counts: np.ndarray) -> tuple[dict, dict]:
        """Fields of a window (from all its blocks) and standard errors from the block scatter."""
        vals = self.fields(sums.sum(axis=0), int(counts.sum()))
        errs = {k: np.full(self.nbins, np.nan) for k in FIELDS}
        if len(counts) >= 2:
            blk = [self.fields(s, int(c)) for s, c in zip(sums, counts)]
            for k in FIELDS:
                errs[k] = nansem(np.array([x[k] for x in blk]))  # slabs may be empty in some blocks
        return vals, errs

    def profiles(self, meta: dict | None = None) -> Profiles:
        """All closed windows as a :class:`Profiles`."""
        if not self._windows:
            raise ValueError("no closed profile window: nothing was sampled")
        rows = [self.window_profile(s, c) for (_, _, s, c) in self._windows]
        kw = {k: np.array([r[0][k] for r in rows]) for k in FIELDS}
        kw.update({k + "_err": np.array([r[1][k] for r in rows]) for k in FIELDS})
        return Profiles(y_edges=self.y_edges,
                        t_start=[w[0] for w in self._windows],
                        t_end=[w[1] for w in self._windows],
                        meta=dict(meta or {}), **kw)
