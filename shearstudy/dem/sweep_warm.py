"""Sweeps that continue in parameter space (``shearstudy sweep --warm neighbour``).

A sweep of, say, the wall speed or the restitution spends most of each point's time on the same transient: the
band forming from a uniform start.  With ``--warm neighbour`` only one point per seed starts cold; every other
point starts from the steady state of the nearest point already finished, so it begins with a band and only has
to follow the change of one parameter step.

* **Distance** between two points of one seed (:func:`distance`): over every key the sweep varies, a number's
  difference in units of that key's range in the sweep (so every axis spans 0 … 1), any other value 0 when equal
  and 1 when not; Euclidean over the keys.
* **Who starts from whom** (:func:`parents`), per seed: the root is the medoid (the point with the least summed
  distance to the others: the middle of a 1D sweep, so two chains run at once); the others, taken in order of
  their distance from the root, each continue the nearest point taken before them.  Seeds never mix: each seed's
  chain is a sample of its own, as the cold sweep's seeds are.
* **The start** (:func:`warm_point`): with the parent's N and channel (length and height) and a last frame
  (``snapshots.npz``: a run with ``measure.snapshots`` or ``time.stop = "steady"`` writes one), that frame with
  fresh velocity fluctuations (``initial.state``); else the parent's steady profile mapped onto the channel
  (``initial.profile``).  The point's folder stays named by its own physics, and ``statepoint.json`` records
  ``warm_from``; a parent that did not finish leaves its children to start cold.

Whether a warm point reaches the state its cold start would is a property of the physics, not of this module:
check it on one point run both ways (``analysis/warm/compare_warm.py``).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from shearstudy.dem.sweep import SEED, Point, run_points, write_manifest
from shearstudy.scene import Scene


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _scales(points: list[Point]) -> dict:
    """Each varied key's range over the sweep (1 where it does not vary or is not a number)."""
    keys = {k for p in points for k in p.overrides if k != SEED}
    out = {}
    for k in keys:
        vals = [p.overrides.get(k) for p in points]
        nums = [v for v in vals if _is_number(v)]
        out[k] = (max(nums) - min(nums)) if len(nums) == len(vals) and max(nums) > min(nums) else 1.0
    return out


def distance(a: Point, b: Point, scales: dict) -> float:
    """Distance of two points in the sweep's scaled parameters (module docstring)."""
    total = 0.0
    for k, scale in scales.items():
        x, y = a.overrides.get(k), b.overrides.get(k)
        if _is_number(x) and _is_number(y):
            total += ((float(x) - float(y)) / scale) ** 2
        else:
            total += 0.0 if x == y else 1.0
    return math.sqrt(total)


def parents(points: list[Point]) -> list[int | None]:
    """For every point the index of the point it continues, None for each seed's root (module docstring)."""
    scales = _scales(points)
    out: list[int | None] = [None] * len(points)
    for seed in sorted({p.seed for p in points}):
        idx = [i for i, p in enumerate(points) if p.seed == seed]
        d = {(i, j): distance(points[i], points[j], scales) for i in idx for j in idx}
        root = min(idx, key=lambda i: (sum(d[i, j] for j in idx), i))
        taken = [root]
        for i in sorted((i for i in idx if i != root), key=lambda i: (d[root, i], i)):
            out[i] = min(taken, key=lambda j: (d[i, j], j))
            taken.append(i)
    return out


def warm_point(point: Point, parent: Point, out: Path) -> Point:
    """``point`` starting from the finished point ``parent`` of the sweep in ``out`` (module docstring)."""
    s, q = point.scene, parent.scene
    folder = str(Path(out) / parent.key)
    from shearstudy.states import SNAPSHOTS

    same = s.particles.n == q.particles.n and math.isclose(s.length, q.length, abs_tol=1e-6) \
        and math.isclose(s.box.height, q.box.height, abs_tol=1e-6) and (Path(folder) / SNAPSHOTS).is_file()
    start = s.with_values({"initial.state": folder} if same else {"initial.profile": folder})
    return replace(point, start=start, warm_from=parent.key)


def run_warm(points: list[Point], out: Path, jobs: int = 1, progress: bool = True, desc: str = "sweep",
             command: list[str] | None = None) -> list[dict]:
    """Run the points, each once its parent has finished (:func:`parents`), ``jobs`` at a time, through
    :func:`shearstudy.dem.sweep.run_points` (its results, signals and messages); a point whose parent did not
    finish starts cold."""
    par = parents(points)

    def start(i: int, parent_result: dict | None) -> Point:
        finished = (parent_result or {}).get("status") == "finished"
        return warm_point(points[i], points[par[i]], out) if finished else points[i]

    return run_points([(p, Path(out)) for p in points], jobs, progress, desc=desc, command=command, after=par,
                      start=start)


def run_warm_sweep(base: Scene, vary: dict[str, list], seeds: int | None, out: str | Path, jobs: int = 1,
                   progress: bool = True, zipped: dict[str, list] | None = None,
                   command: list[str] | None = None) -> list[dict]:
    """:func:`shearstudy.dem.sweep.run_sweep` with every point but each seed's root started warm (module
    docstring); the same manifest, folders and results."""
    pts = write_manifest(base, vary, seeds, out, zipped)
    return run_warm(pts, Path(out), jobs, progress, desc=f"sweep {base.name}", command=command)
