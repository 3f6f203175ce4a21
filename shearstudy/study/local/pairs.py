"""Pairs at contact in DEM snapshots (:mod:`shearstudy.study.local`): the contact value of the pair
distribution g(σ⁺) and the normal speeds of the pairs about to collide, slab by slab of the band frame.

The collisional pressure of hard disks is P^c = ½(1+ē)ν²θ · g(σ⁺) · R₂ (docs/physics.md §8): the pairs at
contact, g(σ⁺), times the mean square normal speed of those approaching, in units of its value 2T for
uncorrelated Gaussian velocities, R₂ = ⟨g_n²⟩_approaching/(2T).  Enskog theory assumes R₂ = 1 (molecular
chaos) and gives g(σ⁺) as a function of ν (Eq. 24).  The stress measurement gives only the product
g_eff = g(σ⁺)R₂ (the constitutive test's ``contact`` element); the snapshots give both factors separately, so
they tell whether a pressure that misses is the structure (g) or correlated velocities (R₂ < 1; Mitarai &
Nakanishi 2007).  The same for the loss, whose rate is g(σ⁺) times ⟨|g_n|³⟩ in units of its Gaussian value
2√(2/π)(2T)^{3/2}, R₃.

How, per snapshot (positions x, y in σ, velocities in the simulation's unit):

- the band centreline is fitted to the snapshot itself (:func:`shearstudy.dem.band.centreline`) and every
  disk gets its normal distance ỹ; disks are binned in 1σ ỹ-slabs for their local mean flow u(ỹ) and
  temperature T(ỹ) = ½⟨|c|²⟩ (c = v − u(ỹ), unit mass, the same T as Eq. 11);
- every pair closer than (1 + ``R_MAX``)σ (x periodic, the walls excluded) is assigned to the ``slab``-wide
  ỹ-slab of its midpoint, and counted in radial bins of width ``DR``σ;
- g(r) of a slab = pairs in the bin / (½ N n A_bin), N the disks of the slab and n = N/(L h) their number
  density, A_bin the bin's annulus area; g(σ⁺) is the log-linear extrapolation to r = σ of the first
  ``FIT_BINS`` bins outside contact (g(r) falls by a third within 0.02σ in the dense band, so the first bin
  alone would understate it);
- the approaching pairs (g_n = (v_i − v_j)·r̂_ij < 0, r̂ from j to i) with σ ≤ r < (1 + ``SHELL``)σ give R₂ and
  R₃, each pair's speed in units of the Gaussian value for the mean T of its two disks.

Slabs are kept where their curves stay inside the channel in every snapshot used.  Errors: counting (g, ν)
and the pairs' own scatter (R₂, R₃), but not less than the standard error over snapshots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shearstudy.checks import number
from shearstudy.errors import InputError

#: radial bin width [σ]
DR = 0.01
#: pairs are counted out to (1 + R_MAX)σ
R_MAX = 0.05
#: bins outside contact that the extrapolation to g(σ⁺) uses
FIT_BINS = 3
#: the shell σ ≤ r < (1 + SHELL)σ whose approaching pairs give R₂, R₃
SHELL = 0.02
#: default ỹ-slab width of the pair statistics [σ]
SLAB = 2.0
#: fewer pairs than this (approaching in the shell for R₂, R₃; in the fitted bins for g(σ⁺)) give no value
MIN_PAIRS = 20
_GAUSS3 = 2.0 * math.sqrt(2.0 / math.pi)  # E|X|³/s³ of a centred Gaussian X of variance s²


@dataclass(frozen=True)
class SnapshotSums:
    """Raw per-slab sums of one snapshot (:func:`snapshot_sums`); every array over the slabs of ``y_edges``.

    ``n_disks`` disks of the slab, ``area`` its area L·h [σ²] (NaN where its curve leaves the channel),
    ``counts`` (slabs × radial bins) pairs by midpoint slab and distance, ``n_app`` approaching pairs in the
    shell, ``s2``, ``s3`` the sums of their g_n²/(2T̄) and |g_n|³/[2√(2/π)(2T̄)^{3/2}], ``q2``, ``q3`` the sums
    of those values squared (for the pair-to-pair scatter), ``counts_in`` (slabs × radial bins) the approaching
    pairs among ``counts``."""

    y_edges: np.ndarray
    r_edges: np.ndarray
    n_disks: np.ndarray
    area: np.ndarray
    counts: np.ndarray
    n_app: np.ndarray
    s2: np.ndarray
    s3: np.ndarray
    q2: np.ndarray
    q3: np.ndarray
    counts_in: np.ndarray


def _local_flow(yt, vx, vy, height: float):
    """Each disk's velocity relative to the mean of its 1σ ỹ-slab, and that slab's T (unit mass, sim. units)."""
    edges = np.arange(-height, height + 1.0, 1.0)
    k = np.clip(np.searchsorted(edges, yt, side="right") - 1, 0, edges.size - 2)
    nb = edges.size - 1
    n = np.bincount(k, minlength=nb).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.bincount(k, vx, nb) / n
        uy = np.bincount(k, vy, nb) / n
        cx, cy = vx - ux[k], vy - uy[k]
        # E Σ ½|c|² = (n − 1)T about the slab's own mean: the unbiased T; a disk alone has none
        T = np.bincount(k, 0.5 * (cx * cx + cy * cy), nb) / (n - 1)
    return cx, cy, np.where(n[k] > 1, T[k], np.nan)


def radial_edges(diameter: float = 1.0) -> np.ndarray:
    """The radial bins [σ]: from contact r = d out to (1 + :data:`R_MAX`)d in steps of :data:`DR`·d."""
    return diameter * (1.0 + np.arange(0.0, R_MAX + 0.5 * DR, DR))


def pair_sums(dx, dy, dvx, dvy, var, slab, n_slabs: int, r_edges):
    """The per-slab pair sums of :class:`SnapshotSums` (counts, n_app, s2, s3, q2, q3) from a list of pairs, the
    part the channel and the Lees–Edwards box share: each pair's branch (``dx``, ``dy``) [σ] from j to i, the
    relative velocity (``dvx``, ``dvy``) of i to j in the frame the caller chose (the channel: about the disks'
    slab flows; the sheared box: the image's true relative velocity) [any unit], ``var`` the Gaussian variance 2T̄
    of its normal component [that unit squared], and ``slab`` the index of the slab it is counted in (pairs with an
    index outside 0 … ``n_slabs`` − 1 or a distance outside ``r_edges`` are left out).  The approaching pairs
    (g_n = (dv·r)/r < 0) with r < ``r_edges[0]``(1 + :data:`SHELL`) give R₂, R₃, and all approaching pairs are
    counted again by distance (``counts_in``, for the pre-collisional contact value; module docstring).  Returns
    (counts, n_app, s2, s3, q2, q3, counts_in)."""
    dx, dy, dvx, dvy, var = (np.asarray(a, float) for a in (dx, dy, dvx, dvy, var))
    km = np.asarray(slab, int)
    counts = np.zeros((n_slabs, r_edges.size - 1))
    if dx.size == 0:
        return (counts,) + tuple(np.zeros(n_slabs) for _ in range(5)) + (counts.copy(),)
    r = np.hypot(dx, dy)
    gn = (dvx * dx + dvy * dy) / r  # relative normal speed, < 0 approaching
    kr = np.searchsorted(r_edges, r, side="right") - 1
    use = (km >= 0) & (km < n_slabs) & (kr >= 0) & (kr < r_edges.size - 1)
    np.add.at(counts, (km[use], kr[use]), 1.0)
    counts_in = np.zeros_like(counts)
    np.add.at(counts_in, (km[use & (gn < 0)], kr[use & (gn < 0)]), 1.0)
    with np.errstate(invalid="ignore"):
        app = use & (r < r_edges[0] * (1.0 + SHELL)) & (gn < 0) & np.isfinite(var) & (var > 0)
    n_app = np.bincount(km[app], minlength=n_slabs).astype(float)
    v2 = gn[app] ** 2 / var[app]
    v3 = np.abs(gn[app]) ** 3 / (_GAUSS3 * var[app] ** 1.5)
    s2, s3 = np.bincount(km[app], v2, n_slabs), np.bincount(km[app], v3, n_slabs)
    q2, q3 = np.bincount(km[app], v2 * v2, n_slabs), np.bincount(km[app], v3 * v3, n_slabs)
    return counts, n_app, s2, s3, q2, q3, counts_in


def add_sums(sums: list[SnapshotSums]) -> SnapshotSums:
    """One :class:`SnapshotSums` holding the totals of several on one set of slabs (a batch of snapshots); its
    area is the sum of theirs (NaN where any left the channel), so g and ν of the total are those of the batch."""
    if not sums:
        raise InputError("snapshots: no snapshot to add")
    edges = sums[0].y_edges
    for s in sums[1:]:
        if s.y_edges.shape != edges.shape or not np.allclose(s.y_edges, edges):
            raise InputError("snapshots must be binned on one set of slabs to be combined")
    tot = {a: sum(getattr(s, a) for s in sums)
           for a in ("n_disks", "area", "counts", "n_app", "s2", "s3", "q2", "q3", "counts_in")}
    return SnapshotSums(edges, sums[0].r_edges, **tot)


def snapshot_sums(x, y, vx, vy, L: float, height: float, centreline, y_edges, diameter: float = 1.0) -> SnapshotSums:
    """The pair sums of one snapshot (module docstring): mobile disks at (x, y) [σ, y ∈ [−Δ/2, Δ/2]] with
    velocities (vx, vy) [any unit: R₂, R₃ are ratios], box length ``L`` and channel height ``height`` [σ], the
    band ``centreline`` (:class:`shearstudy.dem.band.Centreline`) and ỹ-slab edges ``y_edges`` [σ]."""
    from scipy.spatial import cKDTree

    L = number(L, "L", 0.0, lo_open=True)
    height = number(height, "height", 0.0, lo_open=True)
    d = number(diameter, "diameter", 0.0, lo_open=True)
    x = np.mod(np.asarray(x, float), L)
    y, vx, vy = (np.asarray(a, float) for a in (y, vx, vy))
    if not (y.shape == x.shape == vx.shape == vy.shape):
        raise InputError("x, y, vx and vy must have one value per disk")
    edges = np.asarray(y_edges, float)
    nb = edges.size - 1
    yt = centreline.ytilde(x, y)
    cx, cy, T = _local_flow(yt, vx, vy, height)
    # a slab is usable where its curves stay inside the channel (the band frame's rule, docs/physics.md §8);
    # its area is h ∫√(1 + y_c′²) dx (a vertical strip of height h√(1 + y_c′²) at each x)
    xs = np.linspace(0.0, L, 256, endpoint=False)
    edge_in = centreline.edges_inside(edges, xs)
    inside = edge_in[:-1] & edge_in[1:]
    stretch = np.sqrt(1.0 + centreline.slope(xs) ** 2)
    area = np.where(inside, np.diff(edges) * L * float(np.mean(stretch)), np.nan)
    ks = np.searchsorted(edges, yt, side="right") - 1
    ok = (ks >= 0) & (ks < nb)
    n_disks = np.bincount(ks[ok], minlength=nb).astype(float)

    r_edges = radial_edges(d)
    # x periodic; a y period of ten channel heights keeps y effectively open
    tree = cKDTree(np.c_[x, y + height], boxsize=[L, 10.0 * height + 10.0 * d])
    pairs = tree.query_pairs(float(r_edges[-1]), output_type="ndarray")
    i, j = (pairs[:, 0], pairs[:, 1]) if pairs.size else (np.zeros(0, int), np.zeros(0, int))
    dx = x[i] - x[j]
    dx -= L * np.round(dx / L)
    dy = y[i] - y[j]
    # the velocities about each disk's 1σ-slab flow (docs/physics.md §8)
    km = np.searchsorted(edges, 0.5 * (yt[i] + yt[j]), side="right") - 1
    sums = pair_sums(dx, dy, cx[i] - cx[j], cy[i] - cy[j], T[i] + T[j], km, nb, r_edges)
    return SnapshotSums(edges, r_edges, n_disks, area, *sums)


def _sheared_pairs(x, y, L: float, H: float, tilt: float, rmax: float):
    """Index pairs (i, j) of the disks closer than ``rmax`` in a Lees–Edwards box (x periodic, y periodic with the
    images shifted by ``tilt`` in x): those inside the box, and those across its y boundary found against the
    images, one box down, of the disks near its top (each such pair once)."""
    from scipy.spatial import cKDTree

    yb = y - np.min(y) + H  # the tree's y from H, so the images below stay positive; x periodic, y open
    box = [L, 10.0 * H + 10.0 * rmax]
    tree = cKDTree(np.c_[x, yb], boxsize=box)
    inside = tree.query_pairs(rmax, output_type="ndarray").reshape(-1, 2)
    # a disk whose image one box down (y − L_y) can be within rmax of a disk: y > min(y) + L_y − rmax
    top = np.flatnonzero(y > np.min(y) + H - rmax - 1e-12)
    if top.size == 0:
        return inside[:, 0], inside[:, 1]
    # the images one box down of the top disks: at (x − tilt, y − L_y) (shearstudy.lees_edwards.image_separation)
    ghost = cKDTree(np.c_[np.mod(x[top] - tilt, L), yb[top] - H], boxsize=box)
    across = [(i, top[g]) for i, gs in enumerate(tree.query_ball_tree(ghost, rmax)) for g in gs]
    across = np.array(across, int).reshape(-1, 2)
    both = np.concatenate([inside, across])
    return both[:, 0], both[:, 1]


def box_snapshot_sums(x, y, vx, vy, L: float, height: float, tilt: float, rate: float,
                      diameter: float = 1.0, mean_shear: bool = True) -> SnapshotSums:
    """The pair sums of one snapshot of a Lees–Edwards box (docs/physics.md §10), as one slab, the whole box: disks
    at (x, y) [σ] with velocities (vx, vy) [any unit, e.g. U/2], box ``L`` × ``height`` [σ] with xy tilt ``tilt``
    [σ] at the snapshot and shear rate ``rate`` = ∂_y u_x [velocity unit per σ, e.g. U/(2σ)].

    Each pair is taken on the nearest image (:func:`shearstudy.lees_edwards.image_separation`: branch and relative
    velocity of the sheared image), and its g_n is the true approaching speed, the mean shear's γ̇ r_x r_y/r
    included: the speed the collision's impulse is made of (docs/physics.md §8).  2T̄ = 2T of the box, T = ½⟨|c|²⟩
    with c = v − γ̇y e_x − ⟨v − γ̇y e_x⟩ (the temperature the homogeneous measurement reports, about the imposed
    shear and the box's drift, §10).  ``mean_shear = False``: g_n of the velocities c about the imposed shear
    instead (the mean shear's part γ̇ r_x r_y/r left out), the channel's convention with its flow taken out
    (there about each disk's 1σ-slab flow), for comparing the two; which pairs approach is still decided by the
    true g_n."""
    from shearstudy.lees_edwards import image_separation

    L = number(L, "L", 0.0, lo_open=True)
    height = number(height, "height", 0.0, lo_open=True)
    d = number(diameter, "diameter", 0.0, lo_open=True)
    tilt, rate = number(tilt, "tilt"), number(rate, "rate")
    x = np.mod(np.asarray(x, float), L)
    y, vx, vy = (np.asarray(a, float) for a in (y, vx, vy))
    if not (y.shape == x.shape == vx.shape == vy.shape) or x.size < 2:
        raise InputError("x, y, vx and vy must have one value per disk, for at least two disks")
    if height <= 2.0 * d * (1.0 + R_MAX):
        raise InputError(f"height = {height:g}: must be > {2.0 * d * (1.0 + R_MAX):g} σ, twice the pair range")
    cx = vx - rate * y
    cx, cy = cx - cx.mean(), vy - vy.mean()
    T = 0.5 * float(np.mean(cx * cx + cy * cy))
    r_edges = radial_edges(d)
    i, j = _sheared_pairs(x, y, L, height, tilt, float(r_edges[-1]))
    dx, dy, dvx = image_separation(x[i] - x[j], y[i] - y[j], vx[i] - vx[j], L, height, tilt, rate)
    dvy = vy[i] - vy[j]
    sums = pair_sums(dx, dy, dvx, dvy, np.full(i.size, 2.0 * T), np.zeros(i.size, int), 1, r_edges)
    if not mean_shear:  # R₂, R₃ of c_i − c_j = g − γ̇ dy e_x, over the same (truly approaching) shell pairs
        r = np.hypot(dx, dy)
        app = ((dvx * dx + dvy * dy) < 0) & (r >= r_edges[0]) & (r < r_edges[0] * (1.0 + SHELL))
        gn = ((dvx - rate * dy) * dx + dvy * dy)[app] / r[app]
        v2, v3 = gn**2 / (2.0 * T), np.abs(gn) ** 3 / (_GAUSS3 * (2.0 * T) ** 1.5)
        sums = (sums[0], np.array([float(app.sum())]), np.array([v2.sum()]), np.array([v3.sum()]),
                np.array([(v2 * v2).sum()]), np.array([(v3 * v3).sum()]), sums[6])
    return SnapshotSums(np.array([-0.5 * height, 0.5 * height]), r_edges, np.array([float(x.size)]),
                        np.array([L * height]), *sums)


def _contact_value(counts, n_disks, area, r_edges):
    """(g(r) per bin, g(σ⁺), its Poisson error) of one slab's summed counts (module docstring)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        shell = math.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)
        norm = 0.5 * n_disks * (n_disks / area) * shell
        g = counts / norm
        r_mid = 0.5 * (r_edges[1:] + r_edges[:-1]) - r_edges[0]
        k = slice(0, FIT_BINS)
        c = counts[k]
        if not (np.all(c > 0) and c.sum() >= MIN_PAIRS and np.isfinite(norm[k]).all()):
            return g, math.nan, math.nan
        # weighted least squares of ln g on r − σ (weights: counts, the inverse variance of ln of a count)
        coef, cov = np.polyfit(r_mid[k], np.log(g[k]), 1, w=np.sqrt(c), cov="unscaled")
        g0 = math.exp(coef[1])
        return g, g0, g0 * math.sqrt(cov[1, 1])


@dataclass(frozen=True)
class ContactPairs:
    """The pair statistics at contact over snapshots of steady runs, per ỹ-slab of width ``slab``.

    ``y`` slab centres [σ]; ``nu`` [1] the area fraction of the slab's disks (πd²/4 per disk over L·h);
    ``g_contact`` [1] g(σ⁺); ``R2``, ``R3`` [1] the approaching pairs' ⟨g_n²⟩ and ⟨|g_n|³⟩ over their Gaussian
    values (1 for molecular chaos); ``n_pairs`` the approaching shell pairs behind R₂, R₃; each with ``*_err``
    (standard error over snapshots).  ``g_r`` (slabs × bins) g(r) on ``r_edges`` [σ].  ``times`` [2σ/U] and
    ``seeds`` the snapshots used.  ``g_contact_in`` [1] the pre-collisional contact value, twice the contact value
    of the approaching pairs alone (Enskog's χ: the density of pairs about to collide over its uncorrelated value;
    the receding pairs at contact have left a collision at e times their speed, so with e < 1 they are 1/e as
    dense and g(σ⁺) = χ(1 + 1/e)/2 under molecular chaos, docs/physics.md §8).
    """

    seeds: tuple
    times: tuple
    slab: float
    y_edges: np.ndarray
    r_edges: np.ndarray
    nu: np.ndarray
    nu_err: np.ndarray
    g_contact: np.ndarray
    g_contact_err: np.ndarray
    R2: np.ndarray
    R2_err: np.ndarray
    R3: np.ndarray
    R3_err: np.ndarray
    n_pairs: np.ndarray
    g_r: np.ndarray = field(repr=False)
    g_contact_in: np.ndarray | None = None
    g_contact_in_err: np.ndarray | None = None

    @property
    def y(self) -> np.ndarray:
        return 0.5 * (self.y_edges[1:] + self.y_edges[:-1])


def _sem(per_snapshot: np.ndarray) -> np.ndarray:
    """Standard error over snapshots (axis 0), NaN with fewer than two finite values."""
    a = np.asarray(per_snapshot, float)
    n = np.isfinite(a).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.array([np.std(a[np.isfinite(a[:, k]), k], ddof=1) if n[k] >= 2 else np.nan for k in range(a.shape[1])])
        return sd / np.sqrt(np.maximum(n, 1))


def combine_sums(sums: list[SnapshotSums], seeds=(), times=(), slab: float = SLAB, diameter: float = 1.0) -> ContactPairs:
    """The :class:`ContactPairs` of several snapshots' :class:`SnapshotSums` on one set of slabs: counts and
    sums added over snapshots (slabs that left the channel in any snapshot dropped); errors as the module
    docstring says.  Slabs with fewer than :data:`MIN_PAIRS` pairs have no g(σ⁺), R₂, R₃ (NaN)."""
    if not sums:
        raise InputError("snapshots: no snapshot in the steady window to count pairs in")
    edges, r_edges = sums[0].y_edges, sums[0].r_edges
    for s in sums[1:]:
        if s.y_edges.shape != edges.shape or not np.allclose(s.y_edges, edges):
            raise InputError("snapshots must be binned on one set of slabs to be combined")
    inside = np.all([np.isfinite(s.area) for s in sums], axis=0)
    counts = sum(s.counts for s in sums)
    n_disks = sum(s.n_disks for s in sums)
    area = sum(np.where(inside, s.area, np.nan) for s in sums)
    n_app, s2, s3, q2, q3 = (sum(getattr(s, a) for s in sums) for a in ("n_app", "s2", "s3", "q2", "q3"))
    nb = edges.size - 1
    g_r = np.full(counts.shape, np.nan)
    counts_in = sum(s.counts_in for s in sums)
    g0, g0_err, gin, gin_err = (np.full(nb, np.nan) for _ in range(4))
    per_g0, per_gin = np.full((len(sums), nb), np.nan), np.full((len(sums), nb), np.nan)
    for k in range(nb):
        if not inside[k]:
            continue
        # counts summed over snapshots; the density n = N/area the same sum over snapshots (N ∝ area each)
        g_r[k], g0[k], g0_err[k] = _contact_value(counts[k], n_disks[k], area[k], r_edges)
        _, gin[k], gin_err[k] = _contact_value(counts_in[k], n_disks[k], area[k], r_edges)
        for m, s in enumerate(sums):
            per_g0[m, k] = _contact_value(s.counts[k], s.n_disks[k], s.area[k], r_edges)[1]
            per_gin[m, k] = _contact_value(s.counts_in[k], s.n_disks[k], s.area[k], r_edges)[1]
    gin, gin_err, per_gin = 2.0 * gin, 2.0 * gin_err, 2.0 * per_gin  # approaching: half the pairs without collisions
    disk_area = math.pi * diameter**2 / 4
    with np.errstate(invalid="ignore", divide="ignore"):
        nu = np.where(inside, n_disks * disk_area / area, np.nan)
        enough = inside & (n_app >= MIN_PAIRS)
        R2 = np.where(enough, s2 / n_app, np.nan)
        R3 = np.where(enough, s3 / n_app, np.nan)
        per = {name: np.array([np.where(s.n_app > 0, getattr(s, name) / s.n_app, np.nan) for s in sums])
               for name in ("s2", "s3")}
        per_nu = np.array([s.n_disks * disk_area / s.area for s in sums])
        # the pairs' own scatter: the standard error of a mean of n_app values
        R2_err = np.sqrt(np.maximum(q2 / n_app - R2**2, 0.0) / n_app)
        R3_err = np.sqrt(np.maximum(q3 / n_app - R3**2, 0.0) / n_app)
        nu_err = nu / np.sqrt(np.maximum(n_disks, 1))  # counting
    if len(sums) >= 2:  # and never less than the scatter between snapshots
        nu_err = np.fmax(nu_err, _sem(per_nu))
        R2_err, R3_err = np.fmax(R2_err, _sem(per["s2"])), np.fmax(R3_err, _sem(per["s3"]))
        g0_err, gin_err = np.fmax(g0_err, _sem(per_g0)), np.fmax(gin_err, _sem(per_gin))
    return ContactPairs(tuple(seeds), tuple(times), float(slab), edges, r_edges, nu, np.where(inside, nu_err, np.nan),
                        g0, g0_err, R2, np.where(inside, R2_err, np.nan), R3, np.where(inside, R3_err, np.nan),
                        np.where(inside, n_app, np.nan), g_r, gin, gin_err)


def contact_pairs(runs, windows, slab: float = SLAB) -> ContactPairs:
    """The pair statistics of the snapshots of ``runs`` (loaded :class:`~shearstudy.study.measurements.Run` s,
    one case) taken inside each run's steady window ``windows[i] = (t0, t1)`` [2σ/U], on ỹ-slabs ``slab`` σ
    wide centred on the band centreline, each snapshot in the frame of its own fitted centreline."""
    from shearstudy.dem import band as band_mod

    slab = number(slab, "slab", 0.0, lo_open=True)
    if len(runs) != len(windows):
        raise InputError("windows must give one (t0, t1) per run")
    sums, seeds, times = [], [], []
    height = float(runs[0].scene.box.height)
    half = slab * math.ceil(0.5 * height / slab)
    edges = np.arange(-half, half + 0.5 * slab, slab)
    for r, (t0, t1) in zip(runs, windows):
        snap = r.snapshots
        if snap is None:
            continue
        L, d = float(r.scene.length), float(r.scene.particles.diameter)
        for k, t in enumerate(np.asarray(snap["t"], float)):
            if not (t0 - 1e-6 <= t <= t1 + 1e-6):
                continue
            x, y = np.mod(snap["x"][k], L), snap["y"][k]
            cl = band_mod.centreline(x, y, L, height, diameter=d, modes=band_mod.resolvable_modes(L))
            if not cl.has_band:
                continue
            sums.append(snapshot_sums(x, y, snap["ux"][k], snap["uy"][k], L, height, cl, edges, diameter=d))
            seeds.append(int(r.seed))
            times.append(float(t))
    return combine_sums(sums, seeds=tuple(sorted(set(seeds))), times=tuple(times), slab=slab,
                        diameter=float(runs[0].scene.particles.diameter))


def stress_contact_value(cp: ContactPairs, run) -> tuple[np.ndarray, np.ndarray]:
    """The stress measurement's g_eff = P^c_yy/[½(1+ē)ν²θ] (the constitutive test's ``contact`` element) on the
    pair slabs of ``cp``, from a band-frame :class:`~shearstudy.study.local.SteadyRun` ``run`` whose ỹ-slabs
    tile them: P^c_yy and ½(1+ē)ν²θ each summed over the slabs inside a pair slab.  NaN where they do not."""
    g, err = np.full(cp.y.size, np.nan), np.full(cp.y.size, np.nan)
    if run is None:
        return g, err
    from shearstudy.study.local.slabs import contact_scale

    base = contact_scale(run.nu, run.theta, run.ebar)
    for k in range(cp.y.size):
        inside = (run.y > cp.y_edges[k]) & (run.y < cp.y_edges[k + 1])
        if inside.sum() != int(round(cp.slab / float(run.h[0]))) or not np.all(np.isfinite(run.Pyy_c[inside])):
            continue
        den = float(np.sum(base[inside]))
        g[k] = float(np.sum(run.Pyy_c[inside])) / den
        err[k] = math.sqrt(float(np.sum(run.Pyy_c_err[inside] ** 2))) / den
    return g, err


def region_summary(cp: ContactPairs, e: float, nu_min: float, g_eff=None, g_eff_err=None) -> dict:
    """Statistics over the pair slabs with ν ≥ ``nu_min`` (:func:`~shearstudy.study.local.region_stat`, each a
    ratio tested against 1): ``g_over_eq24`` g(σ⁺)/g(ν) of Eq. (24) at the closures' ``e``, ``g_over_henderson``
    g(σ⁺)/g_c(ν), ``R2``, ``R3`` (1 for molecular chaos) and, with the stress's ``g_eff``, ``identity`` =
    g_eff/(χR₂) with χ the pre-collisional contact value (``g_contact_in``), which is 1 where the DEM's collisions
    are those of hard disks, and ``identity_all`` = g_eff/(g(σ⁺)R₂) with the contact value of all pairs, which
    molecular chaos puts (1 + 1/ē)/2 below it (docs/physics.md §8)."""
    from shearstudy.study.local.slabs import region_stat
    from shearstudy.theory import kinetic

    use = np.isfinite(cp.nu) & (cp.nu >= nu_min) & (cp.nu < kinetic.NU_C)
    nu = np.where(use, cp.nu, 0.3)
    g24, gh = kinetic.g(nu, e), kinetic.g_henderson(nu)
    out = {"nu_min": float(nu_min), "n": int(use.sum()),
           "g_over_eq24": region_stat((cp.g_contact / g24)[use], (cp.g_contact_err / g24)[use]),
           "g_over_henderson": region_stat((cp.g_contact / gh)[use], (cp.g_contact_err / gh)[use]),
           "R2": region_stat(cp.R2[use], cp.R2_err[use]), "R3": region_stat(cp.R3[use], cp.R3_err[use])}
    if g_eff is not None:
        contact = [("identity_all", cp.g_contact, cp.g_contact_err)]
        if cp.g_contact_in is not None:
            contact.insert(0, ("identity", cp.g_contact_in, cp.g_contact_in_err))
        for name, g0, g0_err in contact:
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.asarray(g_eff, float) / (g0 * cp.R2)
                rel = np.sqrt((np.asarray(g_eff_err, float) / np.asarray(g_eff, float)) ** 2
                              + (g0_err / g0) ** 2 + (cp.R2_err / cp.R2) ** 2)
            out[name] = region_stat(ratio[use], (np.abs(ratio) * rel)[use])
    return out
