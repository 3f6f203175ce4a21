"""Small LAMMPS systems built by hand for the measurement tests: a few disks at chosen places, with the shear
decks' own measurement lines, so the numbers tested are the ones a run computes."""

import pytest

from shearstudy.dem import deck, native
from shearstudy.dem.engine import new_lammps

KN = 3000.0  # normal stiffness of the hand-built Hooke contacts, (U/σ)²

#: tests of measure.compiled: they need the plugin built with this machine's C++ compiler
needs_plugin = pytest.mark.skipif(native.unavailable() is not None, reason=str(native.unavailable()))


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
