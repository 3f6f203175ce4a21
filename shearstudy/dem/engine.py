"""Making LAMMPS loadable and creating instances.

The PyPI wheel ``lammps[mpi]`` links ``liblammps.so`` against ``libmpi.so.12``
from the ``mpich`` wheel, which lives in the environment's ``lib/`` and is
not on the dynamic loader's path.  :func:`load_mpi` preloads it with
``RTLD_GLOBAL`` (found through the ``mpich`` distribution's file list, with
``sys.prefix/lib`` as fallback), so ``lammps()`` works with no
``LD_LIBRARY_PATH`` set by the user.  :func:`new_lammps` does that, checks that
the styles this study needs exist, and returns an instance.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import os
import shutil
import sys
from functools import lru_cache
from pathlib import Path

from shearstudy.errors import LammpsUnavailable

#: styles every shear or collision deck relies on
REQUIRED_STYLES = [("pair", "gran/hooke/history"), ("pair", "gran/hooke"), ("fix", "enforce2d"),
                   ("fix", "move"), ("fix", "nve/sphere")]

MPI_SONAME = "libmpi.so.12"


def mpich_files(name: str, fallback: str) -> list[Path]:
    """Where the ``mpich`` wheel put the file ``name`` (from its distribution's file list), then
    ``sys.prefix/fallback/name``: the candidates, in that order (they need not exist)."""
    out = []
    try:
        for f in importlib.metadata.files("mpich") or []:
            if Path(str(f)).name == name:
                out.append(Path(f.locate()).resolve())
    except importlib.metadata.PackageNotFoundError:
        pass
    out.append(Path(sys.prefix) / fallback / name)
    return out


def _mpi_candidates() -> list[Path]:
    return mpich_files(MPI_SONAME, "lib")


@lru_cache(maxsize=1)
def load_mpi() -> str | None:
    """Preload the pip-installed MPICH library globally; return its path (None if not found).

    Without MPI (a serial LAMMPS build) nothing is needed and None is returned.
    """
    for path in _mpi_candidates():
        if path.exists():
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            return str(path)
    return None


def lammps_module():
    """Import the ``lammps`` Python module with MPI preloaded, or explain what is missing."""
    load_mpi()
    try:
        import lammps  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise LammpsUnavailable(
            "the 'lammps' Python module is not installed; install the project with "
            "`pip install -e .` (it pulls lammps[mpi] from PyPI)") from exc
    return lammps


def new_lammps(cmdargs: list[str] | None = None, check: bool = True):
    """A new ``lammps.lammps`` instance (``-screen none -log none`` unless ``cmdargs`` says otherwise).

    Raises :class:`LammpsUnavailable` with a clear message when the shared
    library cannot be loaded or a required style (GRANULAR package) is missing.
    """
    lammps = lammps_module()
    args = list(cmdargs or [])
    if "-screen" not in args and "-sc" not in args:
        args += ["-screen", "none"]
    if "-log" not in args and "-l" not in args:
        args += ["-log", "none"]
    try:
        lmp = lammps.lammps(cmdargs=args)
    except OSError as exc:
        raise LammpsUnavailable(
            f"liblammps could not be loaded ({exc}). MPICH from PyPI was looked for at "
            f"{', '.join(map(str, _mpi_candidates()))}; reinstall with `pip install -e .`") from exc
    if check:
        missing = [f"{cat} {name}" for cat, name in REQUIRED_STYLES if not lmp.has_style(cat, name)]
        if missing:
            lmp.close()
            raise LammpsUnavailable(
                "this LAMMPS build lacks " + ", ".join(missing) +
                " (the GRANULAR package); install the PyPI wheel `lammps[mpi]`")
    return lmp


def close_lammps(lmp) -> None:
    """Delete the instance ``lmp``; when it runs on more than one MPI rank, also end MPI in this process.

    Under ``mpiexec`` a rank that exits without ``MPI_Finalize`` while another is still running makes
    mpiexec kill the job ("BAD TERMINATION ... EXIT CODE: 9"), a race the ranks lose now and then after
    a run that succeeded.  No LAMMPS instance can be made in this process afterwards: for MPI ranks about
    to exit (the worker under ``--np``)."""
    if lmp.extract_setting("world_size") > 1:
        lmp.finalize()  # closes the instance, then MPI_Finalize (collective: every rank calls it)
    else:
        lmp.close()


def has_omp_styles() -> bool:
    """Whether the OPENMP package provides the granular pair style."""
    lmp = new_lammps(check=False)
    try:
        return bool(lmp.has_style("pair", "gran/hooke/history/omp"))
    finally:
        lmp.close()


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def mpiexec() -> str:
    """Path of ``mpiexec``: the environment's own (from the mpich wheel) first, then PATH."""
    own = Path(sys.executable).parent / "mpiexec"
    if own.exists():
        return str(own)
    found = shutil.which("mpiexec")
    if not found:
        raise LammpsUnavailable("--np > 1 needs mpiexec, and none was found next to python or on PATH "
                                "(the mpich wheel that `pip install shearstudy` brings installs one); run with --np 1")
    return found


def version() -> str:
    """LAMMPS version string, e.g. '22 Jul 2025 - Update 4'."""
    lmp = new_lammps(check=False)
    try:
        return str(lmp.version())
    finally:
        lmp.close()


def worker_env(threads: int = 1) -> dict:
    """Environment for a LAMMPS worker subprocess (OpenMP threads set explicitly)."""
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(max(1, int(threads)))
    return env
