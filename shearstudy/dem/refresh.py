"""Fresh velocities for a branch: a new microstate with the same hydrodynamic fields.

A branch from a steady restart keeps the positions (the band, its shape) and, with ``fresh = true``,
draws the velocity *fluctuations* anew: the mobile disks are sorted into slabs of height ``slab`` (σ) across
the channel, and within each slab the deviations of v_x, v_y (and ω_z with friction) from the slab mean
are handed out to the slab's disks in a random order (seeded).  Every slab keeps its number of disks, its
mean velocity u_x(y), u_y(y), its granular temperature and its whole velocity distribution exactly; what
changes is which disk carries which fluctuation, so the collisions that follow are new.  The energy and
momentum of the system are unchanged to round-off.

How long the branches take to forget each other (their decorrelation time) is measured in
``analysis/benchmarks/transients.py``, not assumed here.
"""

from __future__ import annotations

import numpy as np

from shearstudy.dem.sampling import gather

#: σ: the slabs within which fresh velocity fluctuations are handed out, for a fresh branch of a running state
#: (:func:`refresh_velocities`) and for a start from a steady configuration (:mod:`shearstudy.dem.initial`)
SLAB = 1.0


def permute_fluctuations(y: np.ndarray, values: np.ndarray, slab: float, rng: np.random.Generator) -> np.ndarray:
    """``values`` (n × k) with each slab's deviations from its mean handed out in a random order.

    ``y`` (n,) the heights (σ) that sort rows into slabs of ``slab`` (σ).  Returns a new array; every slab's
    mean and every slab's multiset of deviations are those of ``values``.
    """
    y = np.asarray(y, float)
    values = np.asarray(values, float)
    if values.ndim == 1:
        values = values[:, None]
    if slab <= 0:
        raise ValueError(f"slab must be > 0, got {slab}")
    out = values.copy()
    index = np.floor((y - y.min()) / slab).astype(int)
    for s in np.unique(index):
        rows = np.flatnonzero(index == s)
        if rows.size < 2:
            continue
        mean = values[rows].mean(axis=0)
        dev = values[rows] - mean
        out[rows] = mean + dev[rng.permutation(rows.size)]
    return out


def refresh_velocities(lmp, seed: int, slab: float, spin: bool, mobile_type: int) -> dict:
    """Draw fresh velocity fluctuations of the mobile disks in a running LAMMPS (module docstring).

    ``seed``: the permutation's seed; ``slab`` in σ (LAMMPS length units, d = 1); ``spin``: ω_z too.
    Returns Σ v²/2 of the mobile disks before and after (per unit mass, LAMMPS units): equal to round-off.
    """
    rng = np.random.default_rng(seed)
    kind = gather(lmp, "type", 0, 1)
    mob = kind == mobile_type
    x = gather(lmp, "x", 1, 3)
    v = gather(lmp, "v", 1, 3)
    before = float(0.5 * np.sum(v[mob, :2] ** 2))
    v_new = v.copy()
    v_new[mob, :2] = permute_fluctuations(x[mob, 1], v[mob, :2], slab, rng)
    _scatter(lmp, "v", v_new)
    if spin:
        w = gather(lmp, "omega", 1, 3)
        w_new = w.copy()
        w_new[mob, 2] = permute_fluctuations(x[mob, 1], w[mob, 2], slab, rng)[:, 0]
        _scatter(lmp, "omega", w_new)
    return {"ke_before": before, "ke_after": float(0.5 * np.sum(v_new[mob, :2] ** 2))}


def _scatter(lmp, name: str, values: np.ndarray) -> None:
    """Set the per-atom ``name`` (3 floats per atom, by atom ID) of every atom."""
    flat = np.ascontiguousarray(values, dtype=np.float64).ravel()
    lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(flat))
