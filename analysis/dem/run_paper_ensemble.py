"""Full-size DEM runs of the paper's two cases (N = 5000, Δ = 180σ, ν̄ = 0.121), several seeds each.

Usage (from the repository root):
    python analysis/dem/run_paper_ensemble.py [--seeds 4] [--t-end 1000] [--jobs 1]

Each run goes to analysis/dem/runs/<case>-seed<k>/ (the run folder records the exact command and
package version); finished runs are skipped, interrupted ones resumed from their last checkpoint.
Restart files are not committed (.gitignore); profiles, time series and summaries are.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from shearstudy import scene as scene_mod
from shearstudy.errors import ShearstudyError
from shearstudy.run import resume_run, run_scene

ROOT = Path(__file__).resolve().parents[2]
CASES = {"rotational": "inputs/paper-rotational.toml", "nonrotational": "inputs/paper-nonrotational.toml"}


def one(case: str, seed: int, t_end: float) -> dict:
    out = ROOT / "analysis" / "dem" / "runs" / f"{case}-seed{seed}"
    summary = out / "summary.json"
    if summary.exists() and json.loads(summary.read_text()).get("status") == "finished":
        return json.loads(summary.read_text())
    if (out / "scene.toml").exists() and any(out.glob("restart.*")):
        try:
            return resume_run(out, progress=False)
        except ShearstudyError:
            pass
    s = scene_mod.load(ROOT / CASES[case]).with_values({"time.t_end": t_end, "time.seed": seed,
                                                         "time.checkpoint": 100.0})
    return run_scene(s, out, progress=False, force=True,
                     command=[sys.executable, __file__, f"--t-end={t_end}", f"(case={case}, seed={seed})"])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--t-end", type=float, default=1000.0)
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    jobs = [(c, k) for k in range(1, a.seeds + 1) for c in CASES]
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for (c, k), r in zip(jobs, pool.map(lambda j: one(j[0], j[1], a.t_end), jobs)):
            print(f"{c} seed {k}: {r['steps']} steps in {r['wall_s']:.0f} s ({r['steps_per_s']:.0f} steps/s)",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
