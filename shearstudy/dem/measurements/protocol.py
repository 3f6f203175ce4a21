"""The protocol every measurement of a DEM run follows (in the spirit of MDAnalysis's ``AnalysisBase``):

* ``prepare(ctx, resume_step)``: open its files; on resume (``resume_step`` not None) drop whatever it wrote
  after that step, so a resumed run neither loses nor duplicates a sample;
* ``sample(frame) -> dict``: one sample (every ``measure.sample_every`` steps); returns the time-series
  columns it contributes (``timeseries.csv``);
* ``close_window(t0, t1)``: a profile window [t0, t1] (units 2σ/U) closed: reduce the window's results;
* ``save()``: write every closed window's results to the run folder.  The worker calls it at every checkpoint
  and once the run ends (for any reason), so the files hold at least every window up to the last checkpoint,
  the windows a resume keeps;
* ``conclude() -> dict``: the run ended (for any reason): close files, return entries for ``summary.json``.

The worker gathers each frame once (positions, velocities and spins of every atom by ID, collective over MPI
ranks) and hands it to every measurement; only rank 0 writes files.

Units: a frame holds LAMMPS units (σ = m = U₀ = 1); measurements convert with ``scene.units`` and write the
paper's units (lengths σ, time 2σ/U, velocity U/2, temperature U²/8, stresses ρ_pU²/4, heat flux ρ_pU³/8).

The measurement modules import :class:`Frame`, :class:`RunContext` and :class:`Measurement` from here, never
from the package's face, whose registry imports them (that was an import circle).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shearstudy.dem.measurements.windows import WindowStore
from shearstudy.runfolder import RunFolder
from shearstudy.scene import Scene


@dataclass
class Frame:
    """One sample of the running system (LAMMPS units; arrays over every atom, ordered by atom ID)."""

    step: int
    t: float  # 2σ/U
    x: np.ndarray  # (n_atoms, 3)
    v: np.ndarray  # (n_atoms, 3)
    omega: np.ndarray | None  # (n_atoms, 3), None without rotation
    mobile: np.ndarray  # bool mask of the mobile disks
    derived: dict = field(default_factory=dict)  # what one measurement derived for the others (the centreline)

    @property
    def mobile_xy(self) -> np.ndarray:
        return self.x[self.mobile, :2]


@dataclass
class RunContext:
    """What a measurement may use: the LAMMPS instance, the scene, the run folder, whether this rank writes."""

    lmp: object
    scene: Scene
    folder: RunFolder
    root: bool


class Measurement:
    """Base class: every hook does nothing (see the module docstring for the protocol)."""

    #: time-series columns this measurement fills (for documentation; the CSV's columns are fixed)
    columns: tuple[str, ...] = ()

    def __init__(self, ctx: RunContext):
        self.ctx = ctx
        self.scene = ctx.scene
        self._stores: list[WindowStore] = []  # the window files :meth:`save` writes

    def open_store(self, path, meta: dict, resume_step: int | None, static: dict | None = None) -> WindowStore:
        """A per-window file of this measurement, holding on resume the windows up to ``resume_step`` (None:
        a fresh run), written by :meth:`save`."""
        store = WindowStore(path, meta, static=static)
        store.resume(None if resume_step is None else resume_step * self.scene.time.dt)
        self._stores.append(store)
        return store

    def prepare(self, resume_step: int | None) -> None:
        pass

    def sample(self, frame: Frame) -> dict:
        return {}

    def close_window(self, t0: float, t1: float) -> None:
        pass

    def save(self) -> None:
        for store in self._stores:
            store.save()

    def conclude(self) -> dict:
        return {}
