"""The compiled part of the local stress measurement: a LAMMPS plugin built on this machine.

With ``measure.compiled = true`` the deck sums the stress per slab with ``fix shearstudy/stress/bins``
(:data:`SOURCE`) instead of LAMMPS atom-style variables and ``fix ave/chunk``: one pass over the atoms per
evaluation, for the channel's bins and the band frame's together, instead of one per column and frame, each
variable parsed atom by atom.  The numbers are the same to the
last bit (``tests/lammps/test_native.py`` runs both side by side); what it buys is in
``analysis/benchmarks/full/dem/worker_overhead.md``.

The plugin is compiled once per source text, LAMMPS build and compiler, with the C++ compiler ``$CXX``
(else ``c++`` or ``g++``) against the headers the ``lammps`` wheel ships and the ``mpich`` wheel's ``mpi.h``,
and linked to the wheel's ``liblammps.so``.  It is kept in ``$SHEARSTUDY_CACHE`` (default
``~/.cache/shearstudy``), under ``plugins/``.  A machine without a compiler runs the variables
(``measure.compiled = false``, the default), which give the same numbers more slowly.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from shearstudy.errors import ShearstudyError

#: the plugin's C++ source (shipped with the package)
SOURCE = Path(__file__).with_name("stress_bins.cpp")
#: the fix styles the plugin registers: the per-slab sums (channel, and with a band frame its ỹ bins in the same
#: pass), and the band frame's sums shown as a global array of their own
FIX_STYLE = "shearstudy/stress/bins"
BAND_STYLE = "shearstudy/stress/band"
#: the dissipation measurement's fix: every contact's losses per slab, evaluated between samples
DISSIPATION_STYLE = "shearstudy/dissipation/bins"


class NativeUnavailable(ShearstudyError, RuntimeError):
    """The stress plugin cannot be built or loaded on this machine (the message says why, in one line)."""


def cache_dir() -> Path:
    """Where built plugins are kept: ``$SHEARSTUDY_CACHE/plugins`` (default ``~/.cache/shearstudy/plugins``)."""
    root = os.environ.get("SHEARSTUDY_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "shearstudy")
    return Path(root) / "plugins"


def _compiler() -> str:
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        found = shutil.which(name) if name else None
        if found:
            return found
    raise NativeUnavailable("measure.compiled = true needs a C++ compiler (set CXX, or install g++), "
                            "or set measure.compiled = false")


def _lammps_dir() -> Path:
    """The installed ``lammps`` package: ``liblammps.so`` and ``include/lammps``."""
    from shearstudy.dem.engine import lammps_module

    d = Path(lammps_module().__file__).resolve().parent
    if not (d / "include" / "lammps" / "fix.h").exists() or not list(d.glob("liblammps.so*")):
        raise NativeUnavailable(f"measure.compiled = true needs the LAMMPS headers and liblammps.so of the "
                                f"lammps wheel; not found in {d}: set measure.compiled = false")
    return d


def _mpi_include() -> Path:
    """The directory holding the ``mpi.h`` that ``liblammps.so`` was built against (the ``mpich`` wheel's)."""
    from shearstudy.dem.engine import mpich_files

    for header in mpich_files("mpi.h", "include"):
        if header.exists():
            return header.parent
    raise NativeUnavailable("measure.compiled = true needs mpi.h of the mpich wheel (pip install mpich), "
                            "or set measure.compiled = false")


def _command(cxx: str, lmp: Path, mpi: Path, out: Path) -> list[str]:
    return [cxx, "-O2", "-fPIC", "-shared", "-std=c++17", f"-I{lmp / 'include' / 'lammps'}", f"-I{mpi}",
            str(SOURCE), "-o", str(out), f"-L{lmp}", "-llammps", f"-Wl,-rpath,{lmp}"]


@lru_cache(maxsize=1)
def plugin_path() -> Path:
    """The built plugin (compiled on first use, then reused from :func:`cache_dir`).

    Raises :class:`NativeUnavailable` when no compiler, header or library is found or the build fails."""
    cxx, lmp, mpi = _compiler(), _lammps_dir(), _mpi_include()
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[:1]
    key = hashlib.sha256()
    for part in (SOURCE.read_bytes(), str(lmp).encode(), str(mpi).encode(), cxx.encode(), *(v.encode() for v in version)):
        key.update(part)
    for lib in sorted(lmp.glob("liblammps.so*")):
        st = lib.stat()
        key.update(f"{lib.name}:{st.st_size}:{st.st_mtime_ns}".encode())
    path = cache_dir() / f"stress_bins-{key.hexdigest()[:16]}.so"
    if path.exists():
        return path
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            built = Path(tmp) / path.name
            proc = subprocess.run(_command(cxx, lmp, mpi, built), capture_output=True, text=True)
            if proc.returncode != 0 or not built.exists():
                first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), proc.stderr.strip()[:200])
                raise NativeUnavailable(f"measure.compiled = true: building the stress plugin failed ({first}); "
                                        "set measure.compiled = false")
            os.replace(built, path)  # atomic: a concurrent build of the same key writes the same file
    except OSError as exc:
        raise NativeUnavailable(f"measure.compiled = true: cannot write the plugin to {path.parent} ({exc.strerror}); "
                                "set SHEARSTUDY_CACHE to a writable folder, or measure.compiled = false") from exc
    return path


def unavailable() -> str | None:
    """Why the plugin cannot be used here, in one line, or None when it builds."""
    try:
        plugin_path()
    except NativeUnavailable as exc:
        return str(exc)
    return None
