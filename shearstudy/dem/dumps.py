"""Profiles from LAMMPS dump files, read with MDAnalysis.

The dump a scene writes (``measure.dump_every > 0``) holds ``id type x y z vx
vy vz`` of the mobile disks.  MDAnalysis's LAMMPS dump reader stores float32
and shifts positions so the box starts at the origin; the box's lower y
bound (from the same geometry the deck uses) is added back.  Frames are fed
to the same :class:`~shearstudy.profiles.ProfileAccumulator` and the same
windows as the on-the-fly sampler, so both sources agree to float32 rounding
on the same frames.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from shearstudy.dem.deck import y_bounds
from shearstudy.profiles import Profiles
from shearstudy.dem.measurements.profiles import profile_accumulator
from shearstudy.scene import Scene


def profiles_from_dump(dump: str | Path, scene: Scene, meta: dict | None = None) -> Profiles:
    """Profiles of the frames in ``dump`` that fall on sample steps, windowed as the run was.

    ``scene`` must be the scene that wrote the dump (its run folder's ``scene.toml``).
    """
    import MDAnalysis as mda

    S, W = scene.measure.sample_every, scene.window_steps
    ylo = y_bounds(scene)[0]
    acc = profile_accumulator(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MDAnalysis warns about missing masses, units and dt
        u = mda.Universe(str(dump), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                         lammps_coordinate_convention="unscaled")
        for ts in u.trajectory:
            step = int(ts.data["step"])
            if step == 0 or step % S:
                continue
            y = ts.positions[:, 1].astype(float) + ylo
            v = ts.velocities.astype(float)
            acc.add(step * scene.time.dt, y, v[:, 0], v[:, 1])
            if step % W == 0:
                acc.close_window((step - W) * scene.time.dt, step * scene.time.dt)
    out = dict(meta or {})
    out.update(source="dem-dump", scene=scene.name, nubar=scene.box.nubar, height=scene.box.height)
    return acc.profiles(out)


def profiles_from_run_dump(run_dir: str | Path) -> Profiles:
    """:func:`profiles_from_dump` for a run folder's ``dump.lammpstrj`` and ``scene.toml``."""
    from shearstudy import scene as scene_mod

    run_dir = Path(run_dir)
    return profiles_from_dump(run_dir / "dump.lammpstrj", scene_mod.load(run_dir / "scene.toml", recorded=True))
