"""Parameter sweeps: the Cartesian product of scene keys × seeds, one run folder per state point.

Keys given with ``zipped`` (``--zip`` on the command line) vary together, value i of each, as one
axis of the product: ``walls.diameter=0.5,2`` zipped with ``walls.spacing=0.5,2`` keeps the wall
disks touching while their diameter changes.

A state point is a base scene with dotted-key overrides (``walls.spacing = 1.5``) and a seed.  Its
folder, ``OUT/<hash>/``, is named by a hash of what its scene sets beyond the defaults (so the same
physics always lands in the same folder, as in signac, and a new scene key with a default renames
nothing) and holds ``statepoint.json`` (the overrides, the seed and the full scene) beside the usual
run-folder files.  Finished points are skipped, interrupted ones
resumed from their checkpoint; points run concurrently in ``jobs`` worker processes with one
progress bar.  :func:`summarize` gathers the points and groups them over seeds.
"""

from __future__ import annotations

import fcntl
import hashlib
import itertools
import json
import math
import tomllib
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shearstudy.errors import RunAborted, SceneError, ShearstudyError
from shearstudy.runfolder import STATEPOINT, Claimed, RunFolder, write_json
from shearstudy.dem.run import resume_run, run_scene
from shearstudy.scene import INT_MAX, Scene

#: order parameters of ``order.py`` tabulated per point and averaged over seeds
ORDER_KEYS = ["nu_peak", "y_peak", "nu_centre", "cluster_width", "t_reach"]


def parse_value(text: str):
    """A TOML scalar (number, bool, quoted string) or, failing that, the bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_vary(items: list[str], flag: str = "--vary") -> dict[str, list]:
    """``["walls.spacing=1.0,1.5", ...]`` -> ``{"walls.spacing": [1.0, 1.5], ...}`` (``flag`` names the option in messages)."""
    vary: dict[str, list] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or "." not in key or not values:
            raise ShearstudyError(f"{flag} {item!r}: expected SECTION.KEY=V1,V2,... (e.g. walls.spacing=1.0,1.5)")
        if key in vary:
            raise ShearstudyError(f"{flag} {key} given twice")
        vary[key] = [parse_value(v.strip()) for v in values.split(",")]
    return vary


@dataclass(frozen=True)
class Point:
    overrides: dict
    seed: int
    scene: Scene
    #: the scene the run starts from when it is not the point's own cold start: a warm start from a neighbouring
    #: point (:mod:`shearstudy.dem.sweep_warm`); the folder stays named by the point's physics, ``scene``
    start: Scene | None = None
    warm_from: str | None = None  # the neighbouring point's key it starts from

    @property
    def key(self) -> str:
        """The folder name: a hash of what the point's scene gives beyond the defaults (seed included).

        The base scene's content plus the overrides, as :meth:`Scene.identity` (values equal to their key's
        default are left out), so adding a scene key with a default renames no existing point.
        """
        return identity_hash(self.scene)

    def statepoint(self) -> dict:
        sp = {"overrides": self.overrides, "seed": self.seed, "hash": self.key, "scene": self.scene.to_dict()}
        if self.warm_from is not None:
            sp["warm_from"] = self.warm_from
        return sp


def identity_hash(scene: Scene) -> str:
    """12 hex digits of the SHA-1 of the canonical JSON of ``scene.identity()``."""
    text = json.dumps(scene.identity(), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _axes(vary: dict[str, list], zipped: dict[str, list] | None) -> list[list[dict]]:
    """Each --vary key one axis; all --zip keys together one axis (equal lengths required)."""
    axes = [[{k: v} for v in values] for k, values in vary.items()]
    if zipped:
        lengths = {k: len(v) for k, v in zipped.items()}
        if len(set(lengths.values())) != 1:
            raise ShearstudyError(f"--zip keys must have equal numbers of values, got {lengths}")
        if set(zipped) & set(vary):
            raise ShearstudyError(f"{sorted(set(zipped) & set(vary))} given with both --vary and --zip")
        n = next(iter(lengths.values()))
        axes.append([{k: zipped[k][i] for k in zipped} for i in range(n)])
    return axes


SEED = "time.seed"
#: more points than this in one sweep is a typo, not a plan (each point is a run folder)
MAX_POINTS = 100_000


def points(base: Scene, vary: dict[str, list], seeds: int | None = None,
           zipped: dict[str, list] | None = None) -> list[Point]:
    """Every state point, validated before anything runs (one message per bad point).

    Seeds come one of two ways, never both: ``seeds = N`` runs time.seed = s, s+1, …, s+N−1 for every
    parameter set, s the base scene's seed (1 unless it sets one); or ``time.seed`` is a ``--vary``/``--zip``
    key like any other, validated and run as given (then ``seeds`` must be None).  Two points that give the
    same scene (e.g. ``time.seed=1,1.0``) are refused rather than run once under two names.
    """
    seed_axis = SEED in vary or SEED in (zipped or {})
    if seed_axis and seeds is not None:
        raise ShearstudyError(f"--seeds {seeds} and {SEED} as a --vary/--zip key: give the seeds one way "
                              f"(--seeds N runs {SEED} = s..s+N-1 from the scene's seed s)")
    seeds = 1 if seeds is None else seeds
    most = INT_MAX + 1 - base.time.seed
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= most:
        raise ShearstudyError(f"--seeds = {seeds!r}: allowed range is [1, {most}] "
                              f"(seeds {base.time.seed}..{base.time.seed}+N-1 must stay within {SEED}'s [1, {INT_MAX}])")
    axes = _axes(vary, zipped)
    n_points = math.prod(len(a) for a in axes) * seeds
    if n_points > MAX_POINTS:
        raise ShearstudyError(f"the sweep has {n_points} points: at most {MAX_POINTS} in one sweep (split it)")
    out, problems, seen = [], [], {}
    for combo in itertools.product(*axes):
        overrides = {k: v for part in combo for k, v in part.items()}
        for offset in range(1 if seed_axis else seeds):
            given = overrides if seed_axis else {**overrides, SEED: base.time.seed + offset}
            try:
                scene = base.with_values(given)
            except SceneError as exc:
                problems.extend(f"{overrides}: {p}" for p in exc.problems)
                break
            point = Point(overrides, scene.time.seed, scene)
            if point.key in seen:
                problems.append(f"{overrides} gives the same scene as {seen[point.key]} (point {point.key}): "
                                "give each value once")
                continue
            seen[point.key] = overrides if seed_axis else {**overrides, SEED: scene.time.seed}
            out.append(point)
    if problems:
        raise SceneError(problems, f"sweep of {base.name!r}")
    return out


def _finished(folder: Path) -> dict | None:
    path = folder / "summary.json"
    if path.exists():
        summary = json.loads(path.read_text())
        if summary.get("status") == "finished":
            return summary
    return None


def run_point(point: Point, out: Path, np_ranks: int = 1, command: list[str] | None = None) -> dict:
    """Run (or skip, or resume) one state point; returns its summary with ``skipped`` set.

    The point is claimed first (:meth:`RunFolder.claim`), so two sweeps whose points overlap never run one
    twice: a point another live process runs is skipped with ``claimed_by`` set.  ``command`` is what run.json
    records as the command that made the point."""
    folder = RunFolder(Path(out) / point.key)
    done = _finished(folder.path)
    if done is not None:
        return {**done, "skipped": True}
    try:
        with folder.claim():
            done = _finished(folder.path)  # finished by someone else between the check and the claim
            if done is not None:
                return {**done, "skipped": True}
            write_json(folder.file(STATEPOINT), point.statepoint())
            if folder.restarts() and folder.is_run:
                summary = resume_run(folder.path, np=np_ranks, progress=False)
            else:
                summary = run_scene(point.start or point.scene, folder.path, np=np_ranks, force=True, progress=False,
                                    command=[*(command or ["shearstudy", "sweep"]), f"(point {point.key})"])
    except Claimed as exc:
        return {"status": "claimed", "skipped": True, "claimed_by": exc.holder, "run_dir": str(folder.path),
                "reason": str(exc)}
    return {**summary, "skipped": False}


def write_manifest(base: Scene, vary: dict[str, list], seeds: int | None, out: str | Path,
                   zipped: dict[str, list] | None = None) -> list[Point]:
    """Validate every point of one sweep and record it in ``out/sweep.json``; returns the points.

    Sweeps of one base scene into one folder (e.g. the tasks of a scheduler array, each with its own
    ``--vary time.seed=ID``) add their points to the manifest instead of replacing it; a manifest of
    another base scene is replaced.  The read-and-write is serialised with an exclusive lock.
    """
    pts = points(base, vary, seeds, zipped)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sweep.json"
    with open(out / ".sweep.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            old = json.loads(path.read_text()) if path.exists() else {}
        except json.JSONDecodeError:
            old = {}
        keys = [p.key for p in pts]
        if old.get("base") == base.to_dict():
            keys = list(dict.fromkeys([*old.get("points", []), *keys]))
            runs = [*old.get("runs", [{"vary": old.get("vary", {}), "zip": old.get("zip", {}),
                                       "seeds": old.get("seeds")}])]
        else:
            runs = []
        runs.append({"vary": vary, "zip": zipped or {}, "seeds": seeds})
        write_json(path, {"base": base.to_dict(), "vary": vary, "zip": zipped or {}, "seeds": seeds,
                          "runs": runs, "points": keys})
    return pts


def run_points(work: list[tuple[Point, Path]], jobs: int = 1, progress: bool = True,
               desc: str = "sweep", command: list[str] | None = None, after: list[int | None] | None = None,
               start=None) -> list[dict]:
    """Run (point, sweep folder) pairs ``jobs`` at a time in the order given (so several sweeps can
    share one pool); returns one result per pair, in order.  A stopped run is reported, not raised.

    ``after``: for every pair the index of the pair it waits for (None: it starts at once), and ``start(i,
    result)`` the point pair i runs once that pair has ended with ``result`` (a warm sweep,
    :mod:`shearstudy.dem.sweep_warm`); without them every pair is submitted at once.

    SIGINT and SIGTERM (Ctrl-C, ``kill``, a scheduler's time limit or its warning signal) go to every running
    worker, which stops at its next sample keeping what it sampled; points not yet started are not started,
    and every claim is released, so a rerun of the same sweep resumes them on any host.  Then
    :class:`RunInterrupted` says which points stopped and how to continue."""
    from shearstudy.dem.run import SignalForwarding
    from shearstudy.errors import RunInterrupted

    after = after or [None] * len(work)
    waiting: dict[int, list[int]] = {}
    for j, i in enumerate(after):
        if i is not None:
            waiting.setdefault(i, []).append(j)
    results: list[dict | None] = [None] * len(work)
    stopped: list[RunInterrupted] = []
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(work), unit="point", desc=desc)
    with SignalForwarding(), ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {}

        def launch(i: int) -> None:
            p, out = work[i]
            if after[i] is not None and start is not None:
                p = start(i, results[after[i]])
            futures[pool.submit(run_point, p, out, 1, command)] = i

        for i, a in enumerate(after):
            if a is None:
                launch(i)
        while futures:
            done, _ = wait(futures, return_when=FIRST_COMPLETED)
            for fut in done:
                i = futures.pop(fut)
                try:
                    results[i] = fut.result()
                except RunAborted as exc:
                    results[i] = {"status": "aborted", "reason": str(exc), "run_dir": str(work[i][1] / work[i][0].key)}
                except RunInterrupted as exc:
                    stopped.append(exc)
                    results[i] = {"status": "interrupted", "reason": str(exc),
                                  "run_dir": str(work[i][1] / work[i][0].key)}
                if bar is not None:
                    bar.update(1)
                for j in waiting.get(i, []):
                    launch(j)
    if bar is not None:
        bar.close()
    if stopped:
        ran = [str(e) for e in stopped if not str(e).startswith("not started")]
        waiting_n = len(stopped) - len(ran)
        lines = [f"sweep interrupted: {len(ran)} point(s) stopped, {waiting_n} not started; rerun the same sweep to "
                 "continue (finished points are skipped, stopped ones resumed from their checkpoints)", *ran]
        raise RunInterrupted("\n".join(lines), signum=stopped[0].signum)
    return results


#: how a sweep's points start (``--warm``): "none", each its own cold start (:func:`run_sweep`); "neighbour",
#: each from the steady state of its nearest finished point (:func:`shearstudy.dem.sweep_warm.run_warm_sweep`)
WARM = ("none", "neighbour")


def run_sweep(base: Scene, vary: dict[str, list], seeds: int | None, out: str | Path, jobs: int = 1,
              progress: bool = True, zipped: dict[str, list] | None = None,
              command: list[str] | None = None) -> list[dict]:
    """Run every state point (``jobs`` at a time); returns one result per point, in point order."""
    pts = write_manifest(base, vary, seeds, out, zipped)
    return run_points([(p, Path(out)) for p in pts], jobs, progress, desc=f"sweep {base.name}", command=command)


def mean_sem(values) -> tuple[float, float]:
    """Mean and standard error over seeds of the finite values (None and NaN skipped);
    NaN for the mean of none, and for the error of fewer than two."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], float)
    mean = float(v.mean()) if v.size else float("nan")
    sem = float(np.std(v, ddof=1) / np.sqrt(v.size)) if v.size >= 2 else float("nan")
    return mean, sem


def summarize(out: str | Path) -> dict:
    """Every point of the sweep in ``out`` (parameters, seed, order parameters, run time) and the
    groups over seeds with means and standard errors."""
    out = Path(out)
    rows = []
    for sp_path in sorted(out.glob("*/statepoint.json")):
        sp = json.loads(sp_path.read_text())
        summary = _finished(sp_path.parent)
        # the seed is what a group averages over, also when it was given as --vary time.seed=N (an array task)
        given = {k: v for k, v in sp["overrides"].items() if k != SEED}
        row = {"hash": sp["hash"], **given, "seed": sp["seed"],
               "status": "finished" if summary else "unfinished"}
        order = (summary or {}).get("order") or {}
        row.update({k: order.get(k) for k in ORDER_KEYS})
        row["wall_s"] = (summary or {}).get("wall_s")
        rows.append(row)
    if not rows:
        raise ShearstudyError(f"{out} holds no sweep points (no */statepoint.json)")
    params = [k for k in rows[0] if k not in {"hash", "seed", "status", "wall_s", *ORDER_KEYS}]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in params), []).append(r)
    table = []
    for combo, members in groups.items():
        done = [m for m in members if m["status"] == "finished"]
        g = dict(zip(params, combo))
        g["n_seeds"] = len(done)
        for k in ORDER_KEYS + ["wall_s"]:
            vals = [m[k] for m in done]
            g[k], g[k + "_sem"] = mean_sem(vals)
        g["n_reached"] = sum(1 for m in done if m["t_reach"] is not None and math.isfinite(m["t_reach"]))
        table.append(g)
    return {"params": params, "points": rows, "groups": table}
