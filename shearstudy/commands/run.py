"""``shearstudy run [SCENE.toml] [--out DIR] [--np N] [--threads N] [--json]``."""

from __future__ import annotations

import json
import sys


def register(sub) -> None:
    from shearstudy.cli import c_int, positive_float

    p = sub.add_parser("run", help="run a scene in LAMMPS (default: the embedded quick scene)",
                       description="Run a scene: write a run folder with scene, deck, LAMMPS log, "
                                   "time series, profiles and summary.")
    p.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded quick scene)")
    p.add_argument("--out", help="run folder (default: runs/<scene>-<timestamp>)")
    p.add_argument("--np", type=c_int, default=1, help="MPI ranks, through the environment's mpiexec (default 1)")
    p.add_argument("--threads", type=c_int, default=1, help="OpenMP threads (OPENMP package styles, default 1)")
    p.add_argument("--force", action="store_true", help="overwrite a finished run folder")
    p.add_argument("--resume", metavar="DIR", help="continue the interrupted run in DIR from its last checkpoint")
    p.add_argument("--t-end", type=positive_float, metavar="T",
                   help="with --resume: raise the run's cap time.t_end to T (2σ/U) and continue it, also when it "
                        "finished at its old cap")
    p.add_argument("--json", action="store_true", help="print one JSON object when done")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy import scene as scene_mod
    from shearstudy.errors import ShearstudyError
    from shearstudy.dem.run import SUMMARY_KEYS, resume_run, run_scene

    if args.resume:
        if args.scene or args.out:
            raise ShearstudyError("--resume DIR takes the scene and folder from DIR; give no SCENE or --out")
        summary = resume_run(args.resume, np=args.np, threads=args.threads, progress=not args.no_progress,
                             t_end=args.t_end)
    else:
        if args.t_end is not None:
            raise ShearstudyError("--t-end raises the cap of a run being resumed: give it with --resume DIR")
        scene = scene_mod.load(args.scene)
        summary = run_scene(scene, args.out, np=args.np, threads=args.threads, force=args.force,
                            progress=not args.no_progress, command=["shearstudy"] + sys.argv[1:])
    if args.json:
        print(json.dumps(summary))
    else:
        width = max(map(len, SUMMARY_KEYS))
        for k in SUMMARY_KEYS:
            v = summary[k]
            print(f"{k:<{width}}  {v:.6g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
    return 0
