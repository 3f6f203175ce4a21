"""Pairs at contact in homogeneous shear: g(σ⁺), R₂ and R₃ counted in the snapshots of steady Lees–Edwards runs.

    python analysis/closure/pairs.py run [--out DIR]      # the runs, one at a time (shearstudy sweep --jobs 1)
    python analysis/closure/pairs.py report [--out DIR]   # pairs.json, pairs.md, pairs.png

The points are the committed sweep's own (``analysis/closure/homogeneous.json``, ``commands``: the box height and
shear rate of each ν are read from its ``--zip`` arguments, not typed here) at the area fractions :data:`NUS`, run
again with the same scenes and seeds, plus snapshots every :data:`SNAPSHOT_EVERY` time units from t =
:data:`SNAPSHOT_FROM` (``measure.snapshots``), into their own folders (default ``/work/runs/pairs-le``).  The committed
sweep is not rewritten.  Per point the report takes the run's steady state by the package's criterion
(:func:`shearstudy.study.homogeneous.analyse`), the snapshots inside it, and counts the pairs at contact with the
Lees–Edwards images (:func:`shearstudy.study.homogeneous.contact_pairs`, docs/physics.md §8 and §10): g(σ⁺), R₂,
R₃, each with its error from batches of consecutive snapshots, and the identity g_eff = g(σ⁺)R₂ against the
collisional stress of the same steady window.  Beside them, the channel's dense band (``analysis/study/results.json``,
``cases.<case>.local.contact_pairs``).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
from sweep import SCENES, json_safe, plus_minus  # noqa: E402  the committed sweep's scenes and formats
#: the area fractions measured (a subset of the committed sweep's)
NUS = (0.2, 0.4, 0.55, 0.65, 0.7, 0.75)
#: snapshots every SNAPSHOT_EVERY time units (2σ/U) from SNAPSHOT_FROM to the scene's t_end: the first steady
#: block the criterion can accept starts at t = 100 (shearstudy.study.homogeneous.steadiness_of)
SNAPSHOT_FROM, SNAPSHOT_EVERY = 100, 2
DEFAULT_OUT = Path("/work/runs/pairs-le")


def sweep_points(law: str) -> dict[str, list[float]]:
    """box.nubar, box.height, box.shear_rate of the committed sweep of ``law``, read from its command."""
    cmd = shlex.split(json.loads((HERE / "homogeneous.json").read_text())["commands"][law])
    out = {}
    for flag, arg in zip(cmd, cmd[1:]):
        if flag == "--zip":
            key, _, values = arg.partition("=")
            out[key] = [float(v) for v in values.split(",")]
    return out


def command(law: str, out: Path) -> list[str]:
    """The sweep of one contact law at :data:`NUS`, with snapshots on."""
    from shearstudy import scene as scene_mod

    pts = sweep_points(law)
    keep = [pts["box.nubar"].index(nu) for nu in NUS]
    t_end = scene_mod.load(SCENES[law]).time.t_end
    snaps = ";".join(f"{t:g}" for t in np.arange(SNAPSHOT_FROM, t_end + 1e-9, SNAPSHOT_EVERY))
    args = ["python", "-m", "shearstudy", "sweep", str(SCENES[law].relative_to(ROOT)), "--jobs", "1",
            "--out", str(out / law), "--vary", f"measure.snapshots={snaps}"]
    for k, v in pts.items():
        args += ["--zip", f"{k}=" + ",".join(f"{v[i]:g}" for i in keep)]
    return args


def run(out: Path) -> None:
    for law in SCENES:
        cmd = command(law, out)
        print(" ".join(cmd[:8]), "...", flush=True)
        subprocess.run(["nice", "-n", "10", sys.executable] + cmd[1:], cwd=ROOT, check=True)


def _channel(case: str, e: float) -> dict:
    """The channel's pairs at contact (committed study, ``cases.<case>.contact_pairs``: band frame, 2σ slabs of
    the steady snapshots of every seed), the slabs of its dense band (ν ≥ the study's ``regions.dense.nu_min``)
    with g(σ⁺)/g(ν) of Eq. (24) at the case's closure e, and the region statistics the study stored."""
    from shearstudy.theory import kinetic

    res = json.loads((ROOT / "analysis" / "study" / "results.json").read_text())["cases"][case]
    cp = res["contact_pairs"]
    nu_min = cp["regions"]["dense"]["nu_min"]
    nu = np.array([np.nan if v is None else v for v in cp["nu"]], float)
    keep = np.isfinite(nu) & (nu >= nu_min) & (nu < kinetic.NU_C)
    arr = {k: np.array([np.nan if v is None else v for v in cp[k]], float)[keep]
           for k in ("nu", "g_contact", "g_contact_err", "R2", "R2_err", "R3", "R3_err")}
    g24 = kinetic.g(arr["nu"], e)
    slabs = {"nu": arr["nu"], "g_over_eq24": arr["g_contact"] / g24, "g_over_eq24_err": arr["g_contact_err"] / g24,
             **{k: arr[k] for k in ("R2", "R2_err", "R3", "R3_err")}}
    return {"frame": cp["frame"], "seeds": cp["seeds"], "n_snapshots": len(cp["times"]), "slab": cp["slab"],
            "e": e, "t_steady_seeds": res["steady"]["t_steady_seeds"], "nu_min": nu_min,
            "slabs": {k: v.tolist() for k, v in slabs.items()},
            "regions": {name: {k: cp["regions"][name][k] for k in ("nu_min", "n", "g_over_eq24", "R2", "R3")}
                        for name in ("dense", "core")}}


def report(out: Path) -> None:
    from shearstudy import __version__
    from shearstudy.runfolder import RunFolder
    from shearstudy.study import homogeneous
    from shearstudy.theory import kinetic

    committed = json.loads((HERE / "homogeneous.json").read_text())["points"]
    points = {}
    for law in SCENES:
        rows = []
        for sp in sorted((out / law).glob("*/statepoint.json")):
            run = RunFolder(sp.parent)
            if (run.summary() or {}).get("status") != "finished":
                continue  # a point still running or stopped is left out of the report
            r = homogeneous.analyse(run, closures=())
            row = {k: r.get(k) for k in ("nu", "N", "L_x", "L_y", "shear_rate", "t_end", "e", "ebar", "t_steady",
                                         "steady", "energy_ratio", "energy_ratio_err", "steady_criterion")}
            row["run"] = str(sp.parent)
            if r.get("steady") and r.get("pairs"):
                m, p = r["measured"], r["pairs"]
                g24 = float(kinetic.g(r["nu"], r["e"]))
                row.update(theta=m["theta"], g_eff=m["g_eff"], g_eff_trace=m["g_eff_trace"],
                           g_contact_rdf=m["g_contact"], shear_over_thermal=m["shear_over_thermal"],
                           normal_stress_difference=m["normal_stress_difference"],
                           uniform=r["uniformity"]["uniform"], g_eq24=g24, pairs=p,
                           g_over_eq24=[v / g24 for v in p["g_contact"]],
                           chi_over_eq24=[v / g24 for v in p["g_contact_in"]])
                # the committed sweep's point of the same scene and seed: the runs differ only by the snapshots
                same = [c for c in committed[law] if c.get("nu") == r["nu"] and c.get("N") == r["N"]]
                if same and "measured" in same[0]:
                    row["committed_sweep"] = {k: same[0]["measured"][k] for k in ("theta", "g_eff", "g_contact")}
                    row["committed_sweep"]["t_steady"] = same[0]["t_steady"]
            rows.append(row)
        points[law] = sorted(rows, key=lambda r: r["nu"])
    e_case = {law: json.loads((ROOT / "analysis" / "study" / "results.json").read_text())["cases"][law]["e_theory"]
              for law in SCENES}
    result = {"what": "pairs at contact in steady homogeneous shear (Lees-Edwards, N = 300): g(σ⁺) of all pairs, the "
                      "pre-collisional χ, R₂, R₃ counted on the sheared images in the steady snapshots "
                      "(shearstudy.study.homogeneous.contact_pairs), the identity g_eff = χR₂ against the collisional "
                      "stress (pair_summary); beside the channel's dense band (analysis/study/results.json)",
              "commands": {law: shlex.join(command(law, out)) for law in SCENES},  # quoted: the times hold ";"
              "report_command": "python analysis/closure/pairs.py report", "version": __version__,
              "points": points, "channel": {law: _channel(law, e_case[law]) for law in SCENES}}
    (HERE / "pairs.json").write_text(json.dumps(json_safe(result), indent=1) + "\n")
    _markdown(result)
    _figure(result)


def _markdown(result: dict) -> None:
    lines = ["# Pairs at contact in homogeneous shear", "",
             f"Written by `{result['report_command']}` (shearstudy {result['version']}) from the runs of", ""]
    lines += [f"    {c[:150]} ... (the full command, with every snapshot time, in pairs.json)"
              for c in result["commands"].values()]
    lines += ["", "Each point is the committed sweep's (same scene, seed, box, shear rate: `homogeneous.json`), run "
              "again with snapshots every 2 time units from t = 100.  Steady by the package's criterion "
              "(`shearstudy.study.homogeneous.analyse`); the snapshots at t ≥ t_steady, in the box's frame about the "
              "imposed shear.  g(σ⁺): all pairs, log-linear extrapolation of the first three 0.01σ bins; χ: the "
              "same of the approaching pairs, doubled (the pre-collisional contact value); R₂, R₃: the approaching "
              "pairs at σ ≤ r < 1.02σ, their true normal speed (the mean shear across the branch included) over "
              "the Gaussian value at the box's T; about the shear: the same pairs' normal speed of the velocities "
              "about the imposed shear (the mean shear's γ̇r_xr_y/r left out, the channel's convention).  g₂₄: Eq. (24) at the closures' e.  Errors: 10 batches of "
              "consecutive snapshots (never below the counting and pair scatter); identities with the stress's "
              "batch errors in quadrature.  Identity: g_eff/(χR₂), g_eff = P^c_yy/[½(1+ē)ν²θ] (docs/physics.md "
              "§8); trace: the same with ½(P^c_xx + P^c_yy); all: g_eff/(g(σ⁺)R₂).  g/χ under molecular chaos: "
              "(1 + 1/ē)/2.", ""]
    for law, rows in result["points"].items():
        lines += [f"## {law}", "",
                  "| ν | t_steady | snapshots | θ | γ̇/θ^½ | g(σ⁺) | g(σ⁺)/g₂₄ | χ/g₂₄ | R₂ | R₃ | R₂, R₃ about the shear | g_eff | "
                  "identity g_eff/(χR₂) | trace | all pairs | g/χ (chaos) | rdf g(σ⁺)/pairs' | uniform |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if "pairs" not in r:
                lines.append(f"| {r['nu']:g} | {'not steady' if not r.get('steady') else '—'} |" + " |" * 16)
                continue
            p = r["pairs"]
            lines.append(
                f"| {r['nu']:g} | {r['t_steady']:g} | {p['n_snapshots']} | {plus_minus(r['theta'])} | "
                f"{plus_minus(r['shear_over_thermal'])} | {plus_minus(p['g_contact'])} | {plus_minus(r['g_over_eq24'])} | "
                f"{plus_minus(r['chi_over_eq24'])} | {plus_minus(p['R2'])} | {plus_minus(p['R3'])} | {plus_minus(p['R2_about_shear'])}, "
                f"{plus_minus(p['R3_about_shear'])} | {plus_minus(r['g_eff'])} | "
                f"{plus_minus(p['identity'])} | {plus_minus(p['identity_trace'])} | {plus_minus(p['identity_all'])} | "
                f"{plus_minus(p['all_over_in'])} ({p['all_over_in_chaos']:.3g}) | {plus_minus(p['g_contact_rdf_over_pairs'])} | "
                f"{'yes' if r['uniform'] else 'no'} |")
        lines += ["", "Same trajectories as the committed sweep (θ, g_eff, t_steady there): " + "; ".join(
            f"ν = {r['nu']:g}: θ {plus_minus(r['committed_sweep']['theta'])}, g_eff {plus_minus(r['committed_sweep']['g_eff'])}, "
            f"t_steady {r['committed_sweep']['t_steady']:g}" for r in rows if "committed_sweep" in r), ""]
    lines += ["## The channel's dense band (committed study, band frame)", "",
              "| case | region | ν ≥ | slabs | g(σ⁺)/g₂₄ | R₂ | R₃ |", "|---|---|---|---|---|---|---|"]
    for law, ch in result["channel"].items():
        for name, reg in ch["regions"].items():
            lines.append(f"| {law} | {name} | {reg['nu_min']:.3g} | {reg['n']} | "
                         + " | ".join(f"{reg[k]['mean']:.3g} ± {reg[k]['mean_err']:.2g}" for k in ("g_over_eq24", "R2", "R3"))
                         + " |")
    lines += ["", "Channel: seeds " + "; ".join(f"{law} {ch['seeds']} ({ch['n_snapshots']} steady snapshots, steady "
                                                 f"from t = {', '.join(f'{t:g}' for t in ch['t_steady_seeds'])} by seed)"
                                                 for law, ch in result["channel"].items())
              + "; R₂, R₃ there against each disk's 1σ-slab temperature about the slab's mean flow, g_n of the "
              "velocities about the slabs' flows (docs/physics.md §8).", ""]
    (HERE / "pairs.md").write_text("\n".join(lines) + "\n")


def _figure(result: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3), layout="constrained")
    colours = {"nonrotational": "C0", "rotational": "C3"}
    for law, rows in result["points"].items():
        ok = [r for r in rows if "pairs" in r]
        nu = np.array([r["nu"] for r in ok])
        col = colours[law]
        ch = result["channel"][law]["slabs"]
        cnu = np.array(ch["nu"], float)
        for ax, key in zip(axes, ("g_over_eq24", "R2", "R3")):
            if key == "g_over_eq24":
                v = np.array([r["g_over_eq24"] for r in ok])
                c = np.array([r["chi_over_eq24"] for r in ok])
                ax.errorbar(nu, v[:, 0], v[:, 1], fmt="o-", color=col, ms=5, capsize=2,
                            label=f"{law}, LE: g(σ⁺) all pairs")
                ax.errorbar(nu + 0.004, c[:, 0], c[:, 1], fmt="o--", color=col, mfc="white", ms=5, capsize=2,
                            label=f"{law}, LE: χ (approaching ×2)")
            else:
                v = np.array([r["pairs"][key] for r in ok])
                ax.errorbar(nu, v[:, 0], v[:, 1], fmt="o-", color=col, ms=5, capsize=2,
                            label=f"{law}, LE: true $g_n$")
                a = np.array([r["pairs"][key + "_about_shear"] for r in ok])
                ax.errorbar(nu + 0.004, a[:, 0], a[:, 1], fmt="o--", color=col, mfc="white", ms=5, capsize=2,
                            label=f"{law}, LE: $g_n$ about the shear")
            cv, ce = np.array(ch[key], float), np.array(ch[key + "_err"], float)
            good = np.isfinite(cv)
            ax.errorbar(cnu[good], cv[good], ce[good], fmt="x", color=col, alpha=0.45, ms=5, capsize=0,
                        label=f"{law}, channel dense band (2σ slabs)")
    for ax, lab in zip(axes, (r"$g(\sigma^+)/g_{24}(\nu)$  [1]", r"$R_2=\langle g_n^2\rangle_{app}/(2T)$  [1]",
                              r"$R_3=\langle|g_n|^3\rangle_{app}/[2\sqrt{2/\pi}(2T)^{3/2}]$  [1]")):
        ax.axhline(1.0, color="k", lw=0.6, ls=":")
        ax.set_xlabel(r"area fraction $\nu$  [1]")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle("Pairs at contact: steady homogeneous shear (Lees–Edwards, N = 300, snapshots t ≥ t_steady, "
                 "10-batch errors) beside the channel's dense band (band frame)", fontsize=10)
    fig.savefig(HERE / "pairs.png", dpi=130)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("run", "report"))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="the run folders (default %(default)s)")
    args = ap.parse_args(argv)
    (run if args.action == "run" else report)(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
