"""The one owner of a DEM run folder: its file names, its status, and loaders for what it holds.

A run folder is written by ``shearstudy run`` (``shearstudy.dem.run`` prepares it, the worker fills
it) and read by resume, sweeps, the study, ``hydro --from`` and ``steady --fit``.  Nothing else in the
package spells a file name of it.

Files (all small but the optional dump and the restart checkpoints):

===================  =============================================================================
``scene.toml``       the validated scene, every default written out
``initial.data``     a warm start's mobile disks, read by the deck (``initial.profile``)
``deck.lmp``         the generated LAMMPS deck (runs standalone under ``lmp -in``)
``run.json``         provenance: exact command, package and LAMMPS versions, git commit, ranks, start
``log.lammps``       the LAMMPS log
``timeseries.csv``   one row per sample (``shearstudy.dem.sampling``)
``profiles.npz``     x-averaged profile windows (``shearstudy.profiles``)
``order.json``       clustering order parameters per window (``shearstudy.dem.order``)
``snapshots.npz``    particle snapshots (``measure.snapshots``)
``dissipation.*``    the direct dissipation measurement (``measure.dissipation``)
``stress.npz``       local pressure tensor and heat flux per slab (``measure.stress``)
``stress-pairs.npz`` the same collisional parts from every contact, a check (``measure.stress_pairs``)
``band.npz``         profiles in the dense band's own frame; ``band_line.npz`` its centreline (``measure.band``)
``summary.json``     written last: ``status`` (:data:`STATUSES`), ``reason``, steps, times, ``theory``
``statepoint.json``  a sweep point's parameters (sweeps only)
``restart.<step>``   LAMMPS checkpoints (the two newest are kept)
===================  =============================================================================

Statuses: ``finished`` (ran to its end), ``stopped`` (a monitor or LAMMPS stopped it; the reason says
why), ``interrupted`` (a signal stopped it), ``running`` (no summary yet, but sampling has begun),
``new`` (prepared, nothing sampled).  Every stopped or interrupted run resumes with
``shearstudy run --resume DIR`` from its newest checkpoint.
"""

from __future__ import annotations

import json
import os
import platform
import re
import shutil
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shearstudy.errors import ShearstudyError

SCENE = "scene.toml"
INITIAL = "initial.data"  # a warm start's disks (initial.profile)
DECK = "deck.lmp"
RUN_INFO = "run.json"
LOG = "log.lammps"
SERIES = "timeseries.csv"
PROFILES = "profiles.npz"
ORDER = "order.json"
SNAPSHOTS = "snapshots.npz"
DISSIPATION_SERIES = "dissipation.csv"
DISSIPATION_PROFILES = "dissipation.npz"
STRESS_PROFILES = "stress.npz"
STRESS_BAND_PROFILES = "stress-band.npz"
STRESS_PAIRS_PROFILES = "stress-pairs.npz"
DISSIPATION_BAND_PROFILES = "dissipation-band.npz"
BAND_PROFILES = "band.npz"
BAND_LINE = "band_line.npz"
HOMOGENEOUS_SERIES = "homogeneous.csv"  # a Lees-Edwards box's stress, energy and shear power per sample
PAIR_DISTRIBUTION = "pairs-rdf.npz"  # its g(r) near contact per window
SUMMARY = "summary.json"
STATEPOINT = "statepoint.json"
DUMP = "dump.lammpstrj"
RESTART_PATTERN = "restart.*"
_RESTART = re.compile(r"^restart\.(\d+)$")

#: files a run writes while sampling: a fresh run clears any it finds, resume keeps them
SAMPLED = (SUMMARY, PROFILES, SERIES, LOG, DUMP, ORDER, SNAPSHOTS, DISSIPATION_SERIES, DISSIPATION_PROFILES,
           STRESS_PROFILES, BAND_PROFILES, BAND_LINE, STRESS_BAND_PROFILES, DISSIPATION_BAND_PROFILES,
           STRESS_PAIRS_PROFILES, HOMOGENEOUS_SERIES, PAIR_DISTRIBUTION)

STATUSES = ("finished", "stopped", "interrupted", "running", "new")

CLAIM = ".claim"  # a directory: made atomically by whoever runs the folder, holding claim.json


class Claimed(ShearstudyError):
    """Another live process runs this folder (``holder`` says who)."""

    def __init__(self, folder, holder: dict):
        self.holder = holder
        if holder.get("pid") is not None:
            text = (f"{folder} is being run by process {holder.get('pid')} on {holder.get('host')} "
                    f"since {holder.get('started')}")
        else:  # the claim's folder exists but its claim.json is not written yet (or was lost)
            text = (f"{folder} was claimed by another process a moment ago (its claim does not name it yet; "
                    "a claim that stays unnamed for a minute is taken over as stale)")
        super().__init__(text)


def _is_pid(pid) -> bool:
    """Only a positive int names a process: kill(0, 0) and kill(-1, 0) ask about whole process groups and
    succeed, so a claim naming pid 0 or -1 was taken for a live one."""
    return isinstance(pid, int) and not isinstance(pid, bool) and pid > 0


def _pid_alive(pid) -> bool:
    if not _is_pid(pid):
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # OverflowError: a pid no C pid_t holds
        return False
    except PermissionError:
        return True
    return True


def read_json(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (a reader never sees half a file)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    tmp.replace(path)


@dataclass(frozen=True)
class RunFolder:
    """A run folder on disk (it need not exist yet).  Paths are attributes; loaders read on demand."""

    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    # -- paths ---------------------------------------------------------------------------------
    def file(self, name: str) -> Path:
        return self.path / name

    @property
    def scene_file(self) -> Path:
        return self.path / SCENE

    @property
    def summary_file(self) -> Path:
        return self.path / SUMMARY

    @property
    def profiles_file(self) -> Path:
        return self.path / PROFILES

    @property
    def series_file(self) -> Path:
        return self.path / SERIES

    @property
    def dump_file(self) -> Path:
        return self.path / DUMP

    @property
    def restart_pattern(self) -> str:
        """The LAMMPS file pattern of the checkpoints (``restart.*``: LAMMPS puts the step at the star)."""
        return str(self.path / RESTART_PATTERN)

    def restarts(self) -> dict[int, Path]:
        """Restart checkpoints by step, oldest first."""
        out = {}
        if self.path.is_dir():
            for p in self.path.glob(RESTART_PATTERN):
                m = _RESTART.match(p.name)
                if m:
                    out[int(m.group(1))] = p
        return dict(sorted(out.items()))

    # -- what kind of folder -------------------------------------------------------------------
    @property
    def is_run(self) -> bool:
        """Whether this is a run folder (it holds a ``scene.toml``)."""
        return self.scene_file.is_file()

    def require(self, what: str = "a DEM run folder") -> "RunFolder":
        """This folder, or a one-line :class:`ShearstudyError` saying why it is not a run folder."""
        if not self.path.exists():
            raise ShearstudyError(f"{self.path} does not exist ({what} is expected)")
        if not self.path.is_dir():
            raise ShearstudyError(f"{self.path} is a file, not a folder ({what} is expected)")
        if not self.is_run:
            hint = " (it looks like a study folder)" if (self.path / "results.json").exists() else ""
            raise ShearstudyError(f"{self.path} is not a run folder: it has no {SCENE}{hint}")
        return self

    # -- status --------------------------------------------------------------------------------
    def summary(self) -> dict | None:
        """The run summary, or None if the run has not written one."""
        if not self.summary_file.exists():
            return None
        try:
            return read_json(self.summary_file)
        except json.JSONDecodeError:
            return None

    @property
    def status(self) -> str:
        """One of :data:`STATUSES` (see the module docstring); an old ``aborted`` reads as ``stopped``."""
        s = self.summary()
        if s is not None:
            st = s.get("status", "finished")
            return "stopped" if st == "aborted" else st
        if self.series_file.exists() or self.profiles_file.exists():
            return "running"
        return "new"

    @property
    def finished(self) -> bool:
        return self.status == "finished"

    @property
    def resumable(self) -> bool:
        """Not finished, with a scene and at least one checkpoint to continue from."""
        return self.is_run and not self.finished and bool(self.restarts())

    # -- who runs it ---------------------------------------------------------------------------
    def claim_holder(self) -> dict | None:
        """The claim of the process running this folder, or None."""
        f = self.path / CLAIM / "claim.json"
        try:
            holder = json.loads(f.read_text())
        except OSError:  # not written yet (or no claim at all)
            return {} if (self.path / CLAIM).is_dir() else None
        except ValueError:  # written whole (write_json is atomic) yet no JSON: not a claim
            holder = None
        return holder if isinstance(holder, dict) else {"pid": None, "host": None, "unreadable": True}

    def claim_is_stale(self, holder: dict) -> bool:
        """A claim whose process is gone (same host, PID not alive), one that names no process (no positive
        whole PID, or not a JSON object), or one never completed for a minute."""
        if not holder:
            try:
                return time.time() - (self.path / CLAIM).stat().st_mtime > 60
            except OSError:
                return True
        pid = holder.get("pid")
        if not _is_pid(pid) or holder.get("unreadable"):
            return True
        return holder.get("host") == platform.node() and not _pid_alive(pid)

    @contextmanager
    def claim(self):
        """Run this folder exclusively: an atomic ``mkdir`` of ``.claim`` recording host, PID and start time.

        A stale claim (its process is gone) is taken over; a live one raises :class:`Claimed`.  Released
        on exit, however the block ends.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        lock = self.path / CLAIM
        for _ in range(2):
            try:
                lock.mkdir()
                break
            except FileExistsError:
                holder = self.claim_holder()
                if holder is not None and not self.claim_is_stale(holder):
                    raise Claimed(self.path, holder) from None
                shutil.rmtree(lock, ignore_errors=True)  # stale: take it over
        else:
            raise Claimed(self.path, self.claim_holder() or {})
        write_json(lock / "claim.json", {"host": platform.node(), "pid": os.getpid(),
                                         "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")})
        try:
            yield self
        finally:
            shutil.rmtree(lock, ignore_errors=True)

    # -- loaders -------------------------------------------------------------------------------
    def scene(self):
        from shearstudy import scene as scene_mod

        return scene_mod.load(self.require().scene_file, recorded=True)

    def run_info(self) -> dict:
        p = self.path / RUN_INFO
        return read_json(p) if p.exists() else {}

    def profiles(self):
        """The x-averaged profile windows (:class:`~shearstudy.profiles.Profiles`)."""
        from shearstudy.profiles import Profiles

        if not self.profiles_file.exists():
            raise ShearstudyError(f"{self.path} has no {PROFILES}: the run has not closed a profile window yet")
        return Profiles.load(self.profiles_file)

    def has(self, name: str) -> bool:
        return (self.path / name).exists()

    def timeseries(self, name: str = SERIES) -> dict[str, np.ndarray]:
        """A CSV of the folder (default the time series) as a dict of float arrays."""
        path = self.path / name
        if not path.exists():
            raise ShearstudyError(f"{self.path} has no {name}")
        data = np.atleast_1d(np.genfromtxt(path, delimiter=",", names=True, dtype=float))
        return {k: np.asarray(data[k], float) for k in data.dtype.names}

    def snapshots(self) -> dict | None:
        """Particle snapshots (arrays per snapshot plus ``meta``), or None when the run recorded none."""
        return _npz_with_meta(self.path / SNAPSHOTS)

    def dissipation_series(self) -> dict | None:
        p = self.path / DISSIPATION_SERIES
        return self.timeseries(DISSIPATION_SERIES) if p.exists() else None

    def dissipation_profiles(self) -> dict | None:
        return _npz_with_meta(self.path / DISSIPATION_PROFILES)

    def npz(self, name: str) -> dict | None:
        """Any npz file of the folder with a JSON ``meta`` entry, or None if absent."""
        return _npz_with_meta(self.path / name)

    def theory(self) -> dict:
        """What the theory needs from this run: the restitution e (closed-form ē, Eq. 12 with friction), μ.

        Read from the summary when the run recorded it, else computed from the scene (so folders written
        before runs recorded it, the committed ensemble among them, work too).
        """
        s = self.summary() or {}
        if "theory" in s:
            return s["theory"]
        from shearstudy.contact import theory_restitution

        return theory_restitution(self.scene().contact_law)


def _npz_with_meta(path: Path) -> dict | None:
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as f:
        out = {k: f[k] for k in f.files if k != "meta"}
        out["meta"] = json.loads(str(f["meta"])) if "meta" in f.files else {}
    return out


def is_run_folder(path) -> bool:
    return RunFolder(path).is_run
