"""Checkpoints of a run folder: LAMMPS restart files and what was sampled up to them.

The worker writes ``restart.<step>`` files (LAMMPS ``restart`` command, which
stores the contact history consistently; docs/lammps.md) every
``scene.checkpoint_steps`` steps, a whole number of profile windows, so that a
checkpoint never falls inside a window.  To resume, :func:`latest` picks the
newest restart whose step is covered by both the time series and the closed
profile windows; samples after it are dropped and taken again.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shearstudy.errors import ShearstudyError
from shearstudy.profiles import Profiles
from shearstudy.dem.sampling import read_timeseries
from shearstudy.runfolder import RunFolder
from shearstudy.scene import Scene

def restart_files(run_dir: Path) -> dict[int, Path]:
    """Restart files in ``run_dir`` by step (:meth:`RunFolder.restarts`)."""
    return RunFolder(run_dir).restarts()


@dataclass
class Checkpoint:
    step: int
    restart: Path
    profiles: Profiles | None  # windows closed up to ``step``
    wall_v: list[float] | None  # Eq. (8) wall velocities at ``step``


def latest(run_dir: Path, scene: Scene) -> Checkpoint:
    """The newest usable checkpoint of ``run_dir``; raises if there is none."""
    run_dir = Path(run_dir)
    files = restart_files(run_dir)
    if not files:
        raise ShearstudyError(f"{run_dir} has no restart checkpoint to resume from (restart.<step> files)")
    dt = scene.time.dt
    covered = 0
    prof = None
    if (run_dir / "profiles.npz").exists():
        prof = Profiles.load(run_dir / "profiles.npz")
        covered = int(round(prof.t_end[-1] / dt))
    series_last = 0
    wall = None
    ts = None
    if (run_dir / "timeseries.csv").exists():
        ts = read_timeseries(run_dir)
        if ts["step"].size:
            series_last = int(ts["step"][-1])
    usable = [s for s in files if s <= min(covered, series_last)]
    if not usable:
        raise ShearstudyError(f"{run_dir}: no restart file is covered by the samples written "
                              f"(restarts at steps {list(files)}, samples up to step {min(covered, series_last)})")
    step = usable[-1]
    if prof is not None:
        keep = np.round(prof.t_end / dt).astype(int) <= step
        prof = prof.select(keep) if keep.any() else None
    if scene.walls.dynamics == "eq8":
        i = int(np.flatnonzero(ts["step"] == step)[0])
        wall = [float(ts["vwall_top"][i]), float(ts["vwall_bot"][i])]
    return Checkpoint(step=step, restart=files[step], profiles=prof, wall_v=wall)


def prune(run_dir: Path, upto_step: int, keep: int = 2) -> None:
    """Delete all but the ``keep`` newest restart files at or before ``upto_step``."""
    files = restart_files(run_dir)
    old = [s for s in files if s <= upto_step][:-keep]
    for s in old:
        files[s].unlink(missing_ok=True)


def truncate_dump(path: Path, step: int) -> None:
    """Cut a LAMMPS text dump after the frame of ``step`` (frames of a killed run past it go)."""
    path = Path(path)
    if not path.exists():
        return
    with open(path, "rb+") as fh:
        offset = 0
        cut = None
        lines = iter(fh.readline, b"")
        for line in lines:
            if line.startswith(b"ITEM: TIMESTEP"):
                frame_start = offset
                nxt = next(lines, b"")
                offset += len(line) + len(nxt)
                if nxt.strip() and int(nxt) > step:
                    cut = frame_start
                    break
                continue
            offset += len(line)
        if cut is not None:
            fh.truncate(cut)


def history_left_behind(log_text: str) -> bool:
    """Whether LAMMPS, reading a restart, left its contact history unused (``log.lammps`` text).

    The granular pair styles keep each contact's tangential displacement in a fix whose ID counts the pair styles
    made in the process (``NEIGH_HISTORY_HH0``, ``HH1``, ...), and a restart restores fix data by ID.  A restart read
    by a later LAMMPS instance of the same process than the one that wrote it therefore starts every contact with
    a relaxed tangential spring, and LAMMPS only lists the fix under "Unused restart file ... fix info"
    (docs/lammps.md)."""
    lines = log_text.splitlines()
    for k, line in enumerate(lines):
        if line.startswith("Unused restart file") and "fix info" in line:
            for follow in lines[k + 1:]:
                if not follow.startswith("  fix style:"):
                    break
                if "NEIGH_HISTORY" in follow:
                    return True
    return False
