"""The deck of a scene of either kind: the channel's (:mod:`shearstudy.dem.deck`) or the Lees–Edwards box's
(:mod:`shearstudy.dem.lees_edwards`), chosen by ``box.kind``.  The worker, ``shearstudy run`` and
``shearstudy deck`` build their decks through here; the arguments are those of the channel's functions."""

from __future__ import annotations

from shearstudy.dem import deck, lees_edwards
from shearstudy.runfolder import INITIAL


def shear_deck(scene, dump_path: str = "dump.lammpstrj", restart_path: str | None = None, omp: bool = False,
               initial_path: str = INITIAL) -> deck.Deck:
    if lees_edwards.is_lees_edwards(scene):
        return deck.Deck(scene=scene, setup=lees_edwards.setup(scene, dump_path, restart_path), n_steps=scene.n_steps)
    return deck.shear_deck(scene, dump_path, restart_path, omp=omp, initial_path=initial_path)


def resume_setup(scene, restart_file: str, dump_path: str = "dump.lammpstrj", restart_path: str | None = None,
                 wall_v=None, omp: bool = False) -> str:
    if lees_edwards.is_lees_edwards(scene):
        return lees_edwards.resume_setup(scene, restart_file, dump_path, restart_path)
    return deck.resume_setup(scene, restart_file, dump_path, restart_path, wall_v=wall_v, omp=omp)


def branch_setup(scene, restart_file: str, dump_path: str = "dump.lammpstrj", restart_path: str | None = None,
                 omp: bool = False) -> str:
    if lees_edwards.is_lees_edwards(scene):
        return lees_edwards.resume_setup(scene, restart_file, dump_path, restart_path, new_run=True)
    return deck.branch_setup(scene, restart_file, dump_path, restart_path, omp=omp)
