"""Two routes to one collisional stress (:mod:`shearstudy.study.local`, check 6): the per-atom force sums of
``measure.stress`` (``stress.npz``, every ``stress_every`` steps inside LAMMPS) against every contact's force and
branch vector (``measure.stress_pairs``, ``stress-pairs.npz``, every sample; docs/physics.md §8).

On the same steps the two routes are two ways of writing one force balance (the force across a plane as the
sum over the contacts that cross it, or over every atom below it), so they must agree to round-off wherever the
contacts' forces are the applied ones, and the contact file holds both.  ``stress.npz`` samples other steps
(every ``stress_every``), so against it the contacts agree within the error of the difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from shearstudy.errors import InputError
from shearstudy.study.local.slabs import N_BATCHES, window_average
from shearstudy.study.local.steady import _match, combine_slabs

COMPONENTS = ("Pxy_c", "Pyy_c")


@dataclass(frozen=True)
class StressMethods:
    """Per slab (``y`` [σ]) and component (:data:`COMPONENTS`, ρ_pU²/4):

    * ``pairs[c]``, ``atoms[c]`` (± ``*_err``): the contact route and the per-atom route on the same steps (both
      from ``stress-pairs.npz``), means over the windows of every run given (seeds combined as the other local
      tests); ``z[c]`` = (pairs − atoms)/err(atoms), how far the choice of route moves the stress in units of
      the stress's own error, and ``rms_over_err`` the RMS of both components' z (≤ 2: the routes agree at the
      precision the study quotes; ≈ 0 where the forces are reconstructed exactly);
    * ``lammps[c]`` (± err): ``stress.npz``'s collisional part over the same windows, LAMMPS's own sums every
      ``stress_every`` steps; ``z_lammps[c]`` the window-by-window difference contacts − LAMMPS averaged, over its
      batch-means error (both see one state, so that error is far smaller than either's), and
      ``lammps_rms_over_err`` its RMS (≈ 1 when the two samplings estimate one time average; NaN where the two
      files sample the same steps, ``stress_every`` = ``sample_every``, and differ by round-off only);
    * ``same_step_max_rel``: the largest |contacts − per-atom| on the same steps over the largest |per-atom|;
      ``couple_rms`` the RMS over slabs of the contacts' P_xy − P_yx (the couple stress; 0 for central forces).

    ``seeds``, ``t0``, ``t1``: what was compared."""

    label: str
    seeds: tuple
    t0: float
    t1: float
    y: np.ndarray
    pairs: dict
    pairs_err: dict
    atoms: dict
    atoms_err: dict
    lammps: dict
    lammps_err: dict
    z: dict
    rms_over_err: float
    z_lammps: dict
    lammps_rms_over_err: float
    same_step_max_rel: float
    couple_rms: float


def _one(run, t0: float, t1: float | None, n_batches: int):
    from shearstudy.dem.deck import stress_every
    from shearstudy.dem.measurements import windows
    from shearstudy.runfolder import STRESS_PAIRS_PROFILES, STRESS_PROFILES, RunFolder

    folder = RunFolder(run)
    for name in (STRESS_PROFILES, STRESS_PAIRS_PROFILES):
        if not folder.has(name):
            raise InputError(f"run = {str(folder.path)!r} has no {name}: run it with measure.stress = true and "
                             "measure.stress_pairs = true")
    a, p = windows.load(folder.file(STRESS_PROFILES)), windows.load(folder.file(STRESS_PAIRS_PROFILES))
    t1 = float(p["t_end"][-1]) if t1 is None else t1
    ia, ip = _match(a["t_end"], p["t_end"])
    keep = (p["t_start"][ip] >= t0 - 1e-9) & (p["t_end"][ip] <= t1 + 1e-9)
    if not keep.any():
        raise InputError(f"t0, t1 = {t0:g}, {t1:g}: no window of {folder.path} holds both stress files")
    ia, ip = ia[keep], ip[keep]
    scene = folder.scene()
    out = {"y_edges": np.asarray(p["y_edges"], float), "seed": int(scene.time.seed),
           "same_steps": stress_every(scene) == scene.measure.sample_every}
    err = lambda d, k, idx: d[k + "_err"][idx] if k + "_err" in d else None  # noqa: E731
    for c in COMPONENTS:
        out["pairs", c] = window_average(p[c][ip], err(p, c, ip), n_batches=n_batches)
        out["atoms", c] = window_average(p[c + "_atoms"][ip], err(p, c + "_atoms", ip), n_batches=n_batches)
        out["lammps", c] = window_average(a[c][ia], err(a, c, ia), n_batches=n_batches)
        out["diff", c] = window_average(p[c][ip] - a[c][ia], n_batches=n_batches)
        scale = np.nanmax(np.abs(p[c + "_atoms"][ip]))
        out["same", c] = float(np.nanmax(np.abs(p[c][ip] - p[c + "_atoms"][ip])) / scale) if scale > 0 else math.nan
    out["couple"] = window_average(p["Pxy_c"][ip] - p["Pyx_c"][ip], n_batches=n_batches)[0]
    return out


def _rms(z: dict) -> float:
    allz = np.concatenate([v[np.isfinite(v)] for v in z.values()])
    return float(math.sqrt(np.mean(allz**2))) if allz.size else math.nan


def stress_methods(runs: Sequence, t0: float | None = None, t1: float | None = None, *, label: str = "",
                   windows: Sequence[tuple[float, float]] | None = None,
                   n_batches: int = N_BATCHES) -> StressMethods:
    """Compare the routes over the windows inside [t0, t1] of each run folder in ``runs`` (seeds of one case,
    one set of slabs), or inside each run's own (t0, t1) of ``windows``; returns a :class:`StressMethods`."""
    if isinstance(runs, (str, Path)):
        runs = [runs]
    if windows is None:
        if t0 is None:
            raise InputError("t0 (the start of the windows compared) or windows is required")
        windows = [(t0, t1)] * len(runs)
    elif len(windows) != len(runs):
        raise InputError(f"windows must give one (t0, t1) per run ({len(runs)}), got {len(windows)}")
    if not runs:
        raise InputError("runs must name at least one run folder")
    per = [_one(r, a, b, n_batches) for r, (a, b) in zip(runs, windows)]
    t0 = min(a for a, _ in windows)
    t1 = None if any(b is None for _, b in windows) else max(b for _, b in windows)
    edges = per[0]["y_edges"]
    if any(q["y_edges"].shape != edges.shape or not np.allclose(q["y_edges"], edges) for q in per):
        raise InputError("runs must share one set of slabs to be compared together")

    mean = {key: {} for key in ("pairs", "atoms", "lammps", "diff")}
    err = {key: {} for key in mean}
    for key in mean:
        for c in COMPONENTS:
            mean[key][c], err[key][c] = combine_slabs([q[key, c][0] for q in per], [q[key, c][1] for q in per])
    same_steps = all(q["same_steps"] for q in per)
    with np.errstate(invalid="ignore", divide="ignore"):  # slabs no disk reached: NaN, left out of the RMS
        z = {c: (mean["pairs"][c] - mean["atoms"][c]) / err["atoms"][c] for c in COMPONENTS}
        z_lammps = {c: (np.full(edges.size - 1, np.nan) if same_steps else mean["diff"][c] / err["diff"][c])
                    for c in COMPONENTS}
    couple = np.nanmean([q["couple"] for q in per], axis=0)  # round-off only without friction
    return StressMethods(label=label, seeds=tuple(q["seed"] for q in per), t0=t0,
                         t1=t1 if t1 is not None else math.nan, y=0.5 * (edges[1:] + edges[:-1]),
                         pairs=mean["pairs"], pairs_err=err["pairs"], atoms=mean["atoms"], atoms_err=err["atoms"],
                         lammps=mean["lammps"], lammps_err=err["lammps"], z=z, rms_over_err=_rms(z),
                         z_lammps=z_lammps, lammps_rms_over_err=_rms(z_lammps),
                         same_step_max_rel=float(max(q["same", c] for q in per for c in COMPONENTS)),
                         couple_rms=float(math.sqrt(np.nanmean(couple**2))))
