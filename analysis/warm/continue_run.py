"""Continue a finished run as a branch from its newest checkpoint, for more steady data with the same physics.

    python analysis/warm/continue_run.py RUN_DIR --time T --out NEW_DIR

A run that stopped at its steady state (``time.stop = "steady"``) cannot be resumed past that stop: resuming
judges it steady again at once.  This starts a branch (``shearstudy.dem.run.branch_run``) from RUN_DIR's newest
restart with RUN_DIR's own scene (same contact law, δt and measurements; no fresh velocities), its own clock
from 0, run for ``--time`` (2σ/U, ``time.stop = "end"``).  The branch's ``run.json`` records the restart it came
from.  Used for the warm rotational seed, whose first resume ran with LAMMPS's limit_damping flag in an unknown
state (docs/lammps.md): the branch runs entirely with the pair settings issued again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shearstudy.dem.run import branch_run
from shearstudy.runfolder import RunFolder


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/warm/continue_run.py")
    ap.add_argument("run", type=Path)
    ap.add_argument("--time", type=float, required=True, help="length of the continuation (2σ/U)")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    folder = RunFolder(a.run)
    restart = folder.file(f"restart.{max(folder.restarts())}")
    scene = folder.scene().with_values({"time.t_end": a.time, "time.stop": "end", "measure.snapshots": ""})
    command = ["python", "analysis/warm/continue_run.py", *(argv if argv is not None else sys.argv[1:])]
    done = branch_run(scene, restart, a.out, command=command)
    print(f"{a.out}: {done.get('status')} at t = {done.get('t_end')} (branched from {restart.name})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
