"""Why the Lees–Edwards kind runs its chunks with `start`/`stop`: the same box driven three ways.

    python analysis/closure/chunking.py      # writes analysis/closure/chunking.json

A 150-disk frictionless box at ν = 0.3, ∂_y u_x = 0.17 (U/(2σ)), from the deck of shearstudy.dem.lees_edwards,
run for 80 time units (2σ/U) (1) as one `run`, (2) in the worker's chunks `run S start s0 stop s1 pre no post no`
and (3) in plain `run S pre no post no` chunks, S = 125 steps.  Per way: the final tilt against γ̇ L_y t (modulo
the flips by L_x) and θ about the imposed shear at the end, and the wall time.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CHUNK = 125


def scene():
    from shearstudy import scene as scene_mod

    return scene_mod.from_dict({"name": "le-chunking", "particles": {"n": 150},
                                "box": {"kind": "lees-edwards", "height": 16.0, "nubar": 0.3, "shear_rate": 0.17},
                                "contact": {"tangential": False}, "time": {"dt": 8e-4, "t_end": 80.0},
                                "initial": {"theta": 0.25}, "measure": {"window": 4.0, "sample_every": CHUNK,
                                                                        "contacts": False}})


def drive(way: str) -> dict:
    from shearstudy.dem import lees_edwards
    from shearstudy.dem.engine import new_lammps
    from shearstudy.dem.sampling import gather
    from shearstudy.lees_edwards import shear_rate_lammps

    s = scene()
    lmp = new_lammps()
    lmp.commands_string(lees_edwards.setup(s))
    t0 = time.perf_counter()
    if way == "one run":
        lmp.command(f"run {s.n_steps}")
    else:
        for k in range(s.n_steps // CHUNK):
            extra = lees_edwards.run_keywords(s, 0) if way == "start/stop chunks" else ""
            lmp.command(f"run {CHUNK}{extra} pre {'yes' if k == 0 else 'no'} post no")
    wall = time.perf_counter() - t0
    rate = shear_rate_lammps(s)
    x, v = gather(lmp, "x", 1, 3), gather(lmp, "v", 1, 3)
    c = v[:, :2].copy()
    c[:, 0] -= rate * x[:, 1]
    theta = float(np.sum(c ** 2) / (2 * len(c)) / s.units.temperature)
    _lo, _hi, xy, *_ = lmp.extract_box()
    lmp.close()
    expected = rate * s.box.height * s.n_steps * s.dt_lammps
    L = s.length
    return {"way": way, "theta_end": theta, "tilt": xy,
            "tilt_minus_expected_mod_L": ((xy - expected) + L / 2) % L - L / 2, "wall_s": wall}


def main() -> None:
    from shearstudy import __version__

    rows = [drive(w) for w in ("one run", "start/stop chunks", "pre-no chunks")]
    out = {"what": __doc__.split("\n\n")[2].replace("\n", " "), "command": "python analysis/closure/chunking.py",
           "version": __version__, "chunk_steps": CHUNK, "rows": rows}
    (HERE / "chunking.json").write_text(json.dumps(out, indent=1) + "\n")
    for r in rows:
        print(r)


if __name__ == "__main__":
    main()
