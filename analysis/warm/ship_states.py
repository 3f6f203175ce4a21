"""Ship the steady configurations a warm study starts from (``shearstudy study --preset fast --warm states``).

    python analysis/warm/ship_states.py RUN_DIR [RUN_DIR ...] [--out shearstudy/data/states]

Each RUN_DIR is a finished seed of a paper preset scene (``<case>-seed<k>`` of a study's runs folder, steady by
its criterion).  Its last snapshot (the frame every run writes at its end) becomes ``paper-<case>-seed<k>.npz``:
every mobile disk's x, y [σ] (float64), u_x, u_y [U/2] and ω_z [LAMMPS units] (float32: a start hands the
velocities out anew anyway), with ``meta`` holding the channel (L, height [σ], n), the wall speed U, the time t
[2σ/U] of the frame, the run it came from, and the command and package version that wrote it.
``shearstudy.states.load_state`` reads it; the scene refuses one whose N or channel differs from its own.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import shearstudy
from shearstudy.runfolder import RunFolder
from shearstudy.states import load_state, study_state

HERE = Path(__file__).resolve().parent
OUT = HERE.parents[1] / "shearstudy" / "data" / "states"


def ship(run: Path, out: Path, command: str) -> Path:
    """Write the last frame of the finished run ``run`` as the shipped configuration of its case and seed."""
    folder = RunFolder(run)
    if not folder.finished:
        raise SystemExit(f"{run}: not finished ({folder.status}); ship the final frame of a finished steady run")
    case, _, seed = run.name.rpartition("-seed")
    if not seed.isdigit():
        raise SystemExit(f"{run}: not a study seed folder (<case>-seed<k>)")
    st = load_state(str(run))
    meta = {"L": st["L"], "height": st["height"], "n": int(st["x"].size), "U": folder.scene().walls.U,
            "t": st["t"], "run": str(run), "scene": folder.scene().name,
            "made_by": {"command": command, "version": shearstudy.__version__}}
    path = out / f"{study_state(case, int(seed))}.npz"
    out.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), x=st["x"], y=st["y"],
                        **{k: st[k].astype(np.float32) for k in ("ux", "uy", "omega")})
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/ship_states.py")
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    command = " ".join(["python", "analysis/warm/ship_states.py", *(argv if argv is not None else sys.argv[1:])])
    for run in a.runs:
        path = ship(run, a.out, command)
        print(f"{run} -> {path} ({path.stat().st_size // 1024} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
