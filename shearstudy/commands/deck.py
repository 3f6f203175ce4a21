"""``shearstudy deck [SCENE.toml] [--out PATH]``: write the LAMMPS deck without running."""

from __future__ import annotations

import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("deck", help="write the LAMMPS deck of a scene without running it",
                       description="Validate a scene and write the LAMMPS input deck `shearstudy run` would run "
                                   "(standalone under `lmp -in`), without running it.")
    p.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded quick scene)")
    p.add_argument("--out", help="deck file to write (default: <scene name>.lmp here; '-' for stdout)")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy.cli import load_scene, writable_file
    from shearstudy.dem.decks import shear_deck

    scene = load_scene(args.scene)
    out = None if args.out == "-" else writable_file(args.out or f"{scene.name}.lmp")
    deck = shear_deck(scene)
    if out is None:
        sys.stdout.write(deck.text)
        return 0
    path = deck.write(out)
    print(f"wrote {path} ({scene.particles.n} disks + {2 * scene.n_wall} wall disks, {deck.n_steps} steps)")
    if scene.initial.warm:  # the warm start's disks, which the deck reads from its own folder
        from shearstudy.dem.initial import write_data
        from shearstudy.runfolder import INITIAL

        data = write_data(Path(path).parent / INITIAL, scene)
        print(f"wrote {data} (the warm start's disks; run the deck from {Path(path).parent})")
    return 0
