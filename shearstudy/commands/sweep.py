"""``shearstudy sweep SCENE.toml --vary KEY=V1,V2 [--vary ...] [--zip KEY=V1,V2 ...] [--seeds N] [--jobs J] [--warm neighbour] --out DIR``."""

from __future__ import annotations

import json
import os
import sys


def register(sub) -> None:
    from shearstudy.cli import c_int

    p = sub.add_parser("sweep", help="run the Cartesian product of scene keys x seeds",
                       description="Each point is a run folder OUT/<hash>/ named by its full parameter set; "
                                   "finished points are skipped, interrupted ones resumed.")
    p.add_argument("scene", help="base scene TOML file")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="a dotted scene key and its values (repeatable)")
    p.add_argument("--zip", action="append", default=[], metavar="KEY=V1,V2,...",
                   help="keys that vary together (value i of each), as one axis crossed with the --vary keys")
    p.add_argument("--seeds", type=c_int, default=None,
                   help="seeds per parameter set: time.seed = s..s+N-1, s the scene's seed (default 1 seed); "
                        "or give time.seed with --vary/--zip instead, not both")
    p.add_argument("--jobs", type=c_int, default=os.cpu_count() or 1, help="points run at once (default: cores)")
    p.add_argument("--warm", choices=("none", "neighbour"), default="none",
                   help="'neighbour': one point per seed starts cold, every other from the steady state of its "
                        "nearest finished point (shearstudy.dem.sweep_warm); 'none' (default): every point cold")
    p.add_argument("--out", required=True, help="sweep folder")
    p.add_argument("--json", action="store_true", help="print the per-point results as JSON")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy import scene as scene_mod
    from shearstudy.dem.sweep import parse_vary, run_sweep
    from shearstudy.dem.sweep_warm import run_warm_sweep

    base = scene_mod.load(args.scene)
    run = run_warm_sweep if args.warm == "neighbour" else run_sweep
    results = run(base, parse_vary(args.vary), args.seeds, args.out, jobs=args.jobs,
                        progress=not args.json, zipped=parse_vary(args.zip, flag="--zip"),
                        command=["shearstudy", *sys.argv[1:]])
    if args.json:
        print(json.dumps(results))
    else:
        ran = sum(1 for r in results if r.get("status") == "finished" and not r.get("skipped"))
        skipped = sum(1 for r in results if r.get("status") == "finished" and r.get("skipped"))
        claimed = [r for r in results if r.get("status") == "claimed"]
        failed = [r for r in results if r.get("status") not in ("finished", "claimed")]
        print(f"{len(results)} points: {ran} run, {skipped} already finished, {len(claimed)} being run by another "
              f"process (skipped), {len(failed)} stopped early")
        for r in claimed:
            print(f"  {r['reason']}")
        for r in failed:
            print(f"  {r['run_dir']}: {r.get('reason', '')[:200]}")
        print(f"summary: shearstudy sweep-summary {args.out}")
    return 0 if all(r.get("status") in ("finished", "claimed") for r in results) else 3
