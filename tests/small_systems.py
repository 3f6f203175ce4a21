"""Small LAMMPS systems built by hand for the measurement tests: a few disks at chosen places, with the shear
decks' own measurement lines, so the numbers tested are the ones a run computes."""

import os

import numpy as np
import pytest

from shearstudy.dem import deck, native
from shearstudy.dem.engine import close_lammps, new_lammps

KN = 3000.0  # normal stiffness of the hand-built Hooke contacts, (U/σ)²

#: tests of measure.compiled: they need the plugin built with this machine's C++ compiler.  CI has one (Debian's
#: g++), so there they run and fail rather than skip when it does not build
needs_plugin = pytest.mark.skipif(native.unavailable() is not None and not os.environ.get("CI"),
                                  reason=str(native.unavailable()))


def disks(s, xy, v=None, pair=None, extra=()):
    """Disks at ``xy`` (σ, y from −Δ/2..Δ/2) with velocities ``v`` in the scene's box, no walls, Hooke contacts
    of stiffness KN (or the pair style ``pair``), with the deck's stress lines (and the band-frame ones when
    the scene measures the band) and the deck lines ``extra``."""
    ylo, yhi = deck.y_bounds(s)
    L = s.length
    rows = ["units lj", "dimension 2", "atom_style sphere", "atom_modify map array", "boundary p f p",
            "comm_modify vel yes", f"region box block 0 {L!r} {ylo!r} {yhi!r} -0.5 0.5 units box", "create_box 2 box"]
    rows += [f"create_atoms 1 single {x!r} {y!r} 0 units box" for x, y in xy]
    rows += ["set type 1 diameter 1.0", "set type 1 mass 1.0",
             pair or f"pair_style gran/hooke {KN} 0 0 0 0 0", "pair_coeff * *",
             "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes", "timestep 1e-12"]
    if v is not None:
        rows += [f"set atom {i + 1} vx {a!r} vy {b!r}" for i, (a, b) in enumerate(v)]
    rows += ["fix integrate all nve", "fix 2d all enforce2d"] + deck._stress_lines(s)
    if s.measure.band:
        rows += deck._stress_band_lines(s)
    rows += list(extra)
    lmp = new_lammps()
    lmp.commands_string("\n".join(rows))
    return lmp


def _global_array(lmp, fix, rows, cols):
    return np.array([[lmp.extract_fix(fix, 0, 2, r, c) for c in range(cols)] for r in range(rows)])


def compiled_beside_variables(intervals: int = 4, seed: int = 11, bin_width: float | None = None) -> dict:
    """The quick scene (stress and band on) with its deck's stress sums by LAMMPS variables and, beside them in
    the same instance and trajectory, the compiled plugin's (:mod:`shearstudy.dem.native`).  Before each of
    ``intervals`` intervals of 20 samples every atom gets a band frame of its own (height, slope, 1/√(1 + slope²)
    and its unwrapped x, as ``StressBand._set_frame`` stores them).  Returns, per interval, whether both arrays
    are equal bit for bit (``equal``), whether every disk fell in a ỹ bin and the f·y, f·ỹ sums were loaded, the
    disks of this rank that crossed x = L, the number of MPI ranks, the plugin's evaluations (``evaluations``)
    and how many of them read the pair style's per-atom virial directly (``direct``, the fix's scalar).
    ``bin_width``: the slabs' width ``measure.bin`` (σ; the quick scene's own by default)."""
    from shearstudy import scene as scene_mod

    s = scene_mod.shipped("quick").with_values({"measure.stress": True, "measure.band": True, "time.t_end": 2.0,
                                                "measure.window": 1.0,
                                                **({"measure.bin": bin_width} if bin_width else {})})
    E, S = deck.stress_every(s), s.measure.sample_every
    g, gb = deck.stress_bins(s), deck.band_stress_bins(s)
    # the variables' fix ave/chunk reads the same compute stsa at the same steps; the plugin fix schedules it
    every = f"{E} {S // E} {S} stsa"
    compiled = [f"plugin load {native.plugin_path()}",
                f"fix cstress all {native.FIX_STYLE} {every} channel {g['y0']!r} {g['h']!r} {g['bins']} "
                f"band {gb['y0']!r} {gb['h']!r} {gb['bins']}",
                f"fix cband all {native.BAND_STYLE} cstress"]
    setup = deck.shear_deck(s, dump_path=os.devnull).setup.splitlines()
    last = next(i for i, line in enumerate(setup) if line.startswith("fix             2d"))
    lmp = new_lammps()
    out = {"equal": [], "every_disk_binned": True, "loaded": True}
    try:
        lmp.commands_string("\n".join(setup[:last] + compiled + setup[last:]))
        lmp.command("run 0 post no")
        rank = lmp.extract_setting("world_rank")
        rng = np.random.default_rng(seed + rank)
        for _ in range(intervals):
            n = lmp.extract_global("nlocal")
            slope = rng.uniform(-0.4, 0.4, n)
            frame = {"d_sbyc": rng.uniform(-3.0, 3.0, n), "d_sbsl": slope, "d_sbis": 1.0 / np.sqrt(1.0 + slope**2),
                     "d_sbx0": np.array(lmp.numpy.extract_compute("sbxu", 1, 1)[:n])}
            for name, values in frame.items():
                lmp.numpy.extract_atom(name)[:n] = values
            lmp.command(f"run {20 * S} pre no post no")  # 2 time units between frames: some disks cross x = L
            channel, band = _global_array(lmp, "stress", g["bins"], 10), _global_array(lmp, "stressband", gb["bins"], 9)
            out["equal"].append(bool(np.array_equal(_global_array(lmp, "cstress", g["bins"], 10), channel)
                                     and np.array_equal(_global_array(lmp, "cband", gb["bins"], 9), band)))
            out["every_disk_binned"] &= bool(abs(band[:, 0].sum() - lmp.get_natoms()) < 1e-9)
            out["loaded"] &= bool(np.abs(band[:, 3]).max() > 0 and np.abs(channel[:, 4]).max() > 0)
        n = lmp.extract_global("nlocal")
        x = np.array(lmp.numpy.extract_atom("x")[:n, 0])
        out["crossed"] = int(np.sum(np.abs(np.array(lmp.numpy.extract_compute("sbxu", 1, 1)[:n]) - x) > 1.0))
        out["ranks"] = int(lmp.extract_setting("world_size"))
        # how many of the plugin's evaluations read the pair style's per-atom virial without the compute
        out["direct"], out["evaluations"] = int(lmp.extract_fix("cstress", 0, 0)), intervals * 20 * (S // E)
    finally:
        close_lammps(lmp)  # on two MPI ranks it also ends MPI, so mpiexec sees both exit cleanly
    return out
