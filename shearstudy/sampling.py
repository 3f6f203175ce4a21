"""What is measured while LAMMPS runs: profiles, kinetic energy, wall forces, contacts.

A :class:`Sampler` is attached to a running LAMMPS instance.  At each sample
step it gathers positions and velocities of all atoms by ID (collective over
MPI ranks; rank 0 keeps them), feeds the mobile disks to a
:class:`~shearstudy.profiles.ProfileAccumulator` and records one row of the
time series:

* ``E``: kinetic energy of Eq. (9), E = ½ Σ (m c² + I ω²) with I = m d²/8,
  in units m U²/2 (mobile disks only);
* ``fx_top, fy_top, fx_bot, fy_bot``: forces exerted by the gas on each wall,
  averaged over every step since the previous sample (``fix ave/time``), in
  units of m U²/σ (so a stress is force / L);
* ``contact_frac``: fraction of mobile disks touching another mobile disk;
  ``multibody_frac``: fraction of those touching two or more (Sec. V);
  ``contacts_per_disk``: mean contacts per mobile disk;
* ``vwall_top, vwall_bot``: wall velocities (units U₀) with Eq. (8) walls;
* ``max_overlap``: the largest overlap of two mobile disks (units σ), at window ends.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .deck import MOBILE
from .profiles import ProfileAccumulator
from .scene import Scene

LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR = 0, 1

TIMESERIES_COLUMNS = ["step", "t", "E", "fx_top", "fy_top", "fx_bot", "fy_bot",
                      "contact_frac", "multibody_frac", "contacts_per_disk", "vwall_top", "vwall_bot",
                      "max_overlap"]


def profile_accumulator(scene: Scene) -> ProfileAccumulator:
    """The accumulator for a scene's slabs: σ-wide (``measure.bin``) from −Δ/2 to Δ/2."""
    H = scene.box.height
    edges = np.linspace(-H / 2, H / 2, scene.n_bins + 1)
    return ProfileAccumulator(edges, length=scene.length, diameter=scene.particles.diameter,
                              U=scene.walls.U, blocks=scene.measure.blocks)


class TimeSeries:
    """Append-only CSV of per-sample scalars, flushed at every row so a killed run keeps it.

    With ``keep_until`` (resume), rows after that step are dropped and new rows appended.
    """

    def __init__(self, path: Path, keep_until: int | None = None):
        self.path = Path(path)
        new = keep_until is None or not self.path.exists()
        if not new:
            lines = self.path.read_text().splitlines(keepends=True)
            kept = [lines[0]] + [ln for ln in lines[1:] if ln.strip() and _complete_row(ln, keep_until)]
            self.path.write_text("".join(kept))
        self._fh = open(self.path, "w" if new else "a", newline="")
        self._w = csv.writer(self._fh)
        if new:
            self._w.writerow(TIMESERIES_COLUMNS)
            self._fh.flush()

    def write(self, row: dict) -> None:
        self._w.writerow([row.get(c, "") for c in TIMESERIES_COLUMNS])
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def _complete_row(line: str, keep_until: int) -> bool:
    """A full CSV row whose step is at most ``keep_until`` (a torn last line is dropped)."""
    fields = line.rstrip("\n").split(",")
    if len(fields) != len(TIMESERIES_COLUMNS) or not line.endswith("\n"):
        return False
    try:
        return int(fields[0]) <= keep_until
    except ValueError:
        return False


def read_timeseries(path: str | Path) -> dict[str, np.ndarray]:
    """The time series of a run folder (or file) as a dict of arrays."""
    path = Path(path)
    if path.is_dir():
        path = path / "timeseries.csv"
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    data = np.atleast_1d(data)
    return {name: np.asarray(data[name], float) for name in data.dtype.names}


class Sampler:
    """Samples a running LAMMPS instance built from ``shear_deck(scene)``."""

    def __init__(self, lmp, scene: Scene):
        self.lmp = lmp
        self.scene = scene
        self.root = lmp.extract_setting("world_rank") == 0
        self.rotation = scene.contact.tangential
        types = self._gather("type", 0, 1)
        self.mobile = types == MOBILE
        self.accumulator = profile_accumulator(scene) if self.root else None
        self.n_samples = 0
        self.positions = None  # mobile (x, y) of the last sample, LAMMPS units

    def _gather(self, name: str, dtype: int, count: int) -> np.ndarray:
        data = np.ctypeslib.as_array(self.lmp.gather_atoms(name, dtype, count))
        return data.reshape(-1, count) if count > 1 else data

    def _global_vector(self, kind: str, ident: str, n: int) -> list[float]:
        if kind == "fix":
            return [self.lmp.extract_fix(ident, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, i) for i in range(n)]
        ptr = self.lmp.extract_compute(ident, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
        return [ptr[i] for i in range(n)]

    def wall_forces(self) -> list[float]:
        """[fx_top, fy_top, fx_bot, fy_bot], averaged over the last sample interval (units m U₀²/σ)."""
        return self._global_vector("fix", "wallforce", 4)

    def sample(self, step: int) -> dict | None:
        """Take one sample at ``step`` (collective); return the time-series row (on every rank)."""
        s = self.scene
        x = self._gather("x", 1, 3)
        v = self._gather("v", 1, 3)
        omega = self._gather("omega", 1, 3) if self.rotation else None
        forces = self.wall_forces() if (s.measure.wall_forces or s.walls.dynamics == "eq8") else None
        contacts = self._global_vector("compute", "contacts", 3) if s.measure.contacts else None
        # every rank holds the gathered arrays, so every rank can judge finiteness (collective stop)
        t = step * s.time.dt
        m = self.mobile
        U = s.walls.U
        # Eq. (9) in units m U²/2: Σ (c² + (I/m) ω²) / U², I/m = d²/8 for a disc
        e_rot = 0.0
        if omega is not None:
            e_rot = (s.particles.diameter**2 / 8) * float(np.sum(omega[m, 2] ** 2))
        E = (float(np.sum(v[m, 0] ** 2 + v[m, 1] ** 2)) + e_rot) / U**2
        row = {"step": step, "t": round(t, 12), "E": E,
               "finite": math.isfinite(E) and bool(np.all(np.isfinite(x[m])))}
        self.positions = x[m, :2]  # for the run monitors
        if forces is not None:
            row.update(zip(["fx_top", "fy_top", "fx_bot", "fy_bot"], forces))
        if contacts is not None:
            n = s.particles.n
            row.update(contact_frac=contacts[0] / n,
                       multibody_frac=(contacts[1] / contacts[0]) if contacts[0] else 0.0,
                       contacts_per_disk=contacts[2] / n)
        if self.root and row["finite"]:
            self.accumulator.add(t, x[m, 1], v[m, 0], v[m, 1])
            self.n_samples += 1
        return row
