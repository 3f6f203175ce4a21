"""Steady configurations a run can start from (``initial.state``): where they are kept and how they are read.

A configuration is every mobile disk's position [σ], velocity [U/2] and spin [LAMMPS units] at one instant of a
steady run, with the channel it was taken in: the last frame of a run's ``snapshots.npz`` (``measure.snapshots``;
every run writes its last frame), or a compact file of one frame shipped in ``shearstudy/data/states/`` for the
paper scenes.  :mod:`shearstudy.dem.initial` turns one into a start with fresh velocity fluctuations.  This
module reads files only, so that the scene can check a configuration before anything runs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

#: a run folder's snapshots file (shearstudy.runfolder.SNAPSHOTS, which cannot be imported here: the run folder
#: imports the scene, which checks a configuration through this module)
SNAPSHOTS = "snapshots.npz"

#: steady configurations shipped for warm starts (``initial.state``), ``shearstudy/data/states/<name>.npz``: the
#: last frame of a steady run of the paper scenes, written by ``analysis/warm/ship_states.py``: the final frames of
#: the committed study's four cold seeds per case
SHIPPED_STATES: tuple[str, ...] = tuple(sorted(
    p.stem for p in Path(__file__).resolve().parent.joinpath("data", "states").glob("*.npz")))

#: how a study's seeds start (``shearstudy study --warm``): "none", the paper's cold start; "states", seed k of a
#: case from the shipped configuration :func:`study_state` names
WARM_STARTS = ("none", "states")


def study_state(case: str, seed: int) -> str:
    """The shipped steady configuration seed ``seed`` of the paper case ``case`` starts from with ``--warm
    states``: the final frame of the committed study's seed ``seed`` of that case."""
    return f"paper-{case}-seed{seed}"


def shipped_state_path(name: str) -> Path:
    """The file of the shipped steady configuration ``name`` (:data:`SHIPPED_STATES`)."""
    from importlib import resources

    return Path(str(resources.files("shearstudy").joinpath(f"data/states/{name}.npz")))


def check_state_source(spec: str, scene=None) -> str | None:
    """None if ``spec`` names a steady configuration a warm start can begin from (or is '', none), else why not:
    a shipped name (:data:`SHIPPED_STATES`), a snapshots ``.npz`` or a run folder with ``snapshots.npz``.  With
    ``scene``, the configuration must also hold ``particles.n`` disks in a channel of the scene's length and
    height (to 1e-6 σ)."""
    if spec == "":
        return None
    try:
        st = load_state(spec)
    except (OSError, ValueError, KeyError) as exc:
        return str(exc)
    if scene is None:
        return None
    if st["x"].size != scene.particles.n:
        return (f"holds {st['x'].size} disks; particles.n = {scene.particles.n} must equal it "
                "(a configuration starts the run it was taken from, with its own N)")
    for key, have, want in (("box length", st["L"], scene.length), ("box.height", st["height"], scene.box.height)):
        if not abs(float(have) - float(want)) <= 1e-6:
            return (f"was taken in a channel of {key} {float(have):.6g} σ, this scene's is {float(want):.6g} σ "
                    "(box.nubar and box.height set it); they must be equal")
    half = scene.box.height / 2
    if float(abs(st["y"]).max()) > half:
        return (f"holds disks outside the channel (|y| up to {float(abs(st['y']).max()):.6g} σ; "
                f"box.height / 2 = {half:.6g} σ)")
    return None


def load_state(spec: str) -> dict:
    """The steady configuration ``initial.state = spec`` names: ``x``, ``y`` [σ], ``ux``, ``uy`` [U/2] and
    ``omega`` [LAMMPS units, U0/σ] of every mobile disk, the channel's length ``L`` and ``height`` [σ], its wall
    speed ``U`` [U0] (NaN where the file does not say), the time ``t`` [2σ/U] it was taken at and ``source``
    (module docstring).  Raises ValueError naming what is missing."""
    import numpy as np

    if spec in SHIPPED_STATES:
        path = shipped_state_path(spec)
    else:
        path = Path(spec)
        if path.is_dir():
            path = path / SNAPSHOTS
            if not path.is_file():
                raise ValueError(f"run folder {spec!r} has no {SNAPSHOTS} (measure.snapshots) to start from")
        elif not path.is_file():
            raise ValueError("no such configuration: give a shipped name "
                             f"({', '.join(SHIPPED_STATES) or 'none shipped'}), a snapshots .npz or a run folder")
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:  # noqa: BLE001 (any unreadable file is the same refusal)
        raise ValueError(f"{str(path)!r} is not a snapshots or state .npz ({type(exc).__name__})") from None
    missing = [k for k in ("meta", "x", "y", "ux", "uy") if k not in data]
    if missing:
        raise ValueError(f"{str(path)!r} lacks {', '.join(missing)}: not a snapshots or state file")
    try:
        meta = json.loads(str(data["meta"]))
        L, height = float(meta["L"]), float(meta["height"])
        U = float(meta["U"]) if meta.get("U") is not None else math.nan  # older snapshots do not record it
        frames = np.ndim(data["x"]) == 2
        last = (lambda a: np.asarray(a[-1], float)) if frames else (lambda a: np.asarray(a, float))  # noqa: E731
        arrays = {k: last(data[k]) for k in ("x", "y", "ux", "uy")}
        arrays["omega"] = last(data["omega"]) if "omega" in data else np.zeros(arrays["x"].shape)
        t = float(np.ravel(data["t"])[-1]) if "t" in data and np.size(data["t"]) else float(meta.get("t", math.nan))
    except (TypeError, KeyError, IndexError, ValueError):
        raise ValueError(f"{str(path)!r} is not a snapshots or state file (its meta or arrays cannot be read)") from None
    n = arrays["x"].size
    if n == 0 or any(a.ndim != 1 or a.size != n for a in arrays.values()):
        raise ValueError(f"{str(path)!r} holds no frame of disks (x, y, ux, uy, omega of one length)")
    if not all(np.all(np.isfinite(a)) for a in arrays.values()) or not (L > 0 and height > 0):
        raise ValueError(f"{str(path)!r} holds non-finite positions, velocities or box sizes")
    return {**arrays, "L": L, "height": height, "t": t, "source": str(spec), "U": U}
