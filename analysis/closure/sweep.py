"""The homogeneous-shear sweep of the closure study: ν from 0.05 to 0.80 in Lees–Edwards boxes, both contact laws.

    python analysis/closure/sweep.py run [--out DIR]      # the runs, one at a time (shearstudy sweep --jobs 1)
    python analysis/closure/sweep.py report [--out DIR]   # homogeneous.json, homogeneous.md, the figure

Per point: N = 300 disks in a box of height L_y = round(√(Nπ/(4ν))) σ (nearly square) and the shear rate that
would hold θ at THETA_TARGET if the `enskog` closure were right: in uniform shear viscous heating balances the loss,
(η/2)θ^½ γ̇² θ = (2/√(2π))(1−e²)ν²g θ^{3/2}, i.e. γ̇ = R_u θ^½ with R_u² = 4(1−e²)ν²g/(√(2π)η) (docs/closures.md
§4).  The measured θ is whatever the DEM gives; every ratio is taken at the measured ν and θ.  The two scenes are
analysis/closure/scenes/*.toml (the paper scenes' contact laws and δt).  Nothing measured is typed here: the
report reads the run folders (:func:`shearstudy.study.homogeneous.analyse`).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SCENES = {"nonrotational": HERE / "scenes" / "le-nonrotational.toml", "rotational": HERE / "scenes" / "le-rotational.toml"}
NUS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8)
THETA_TARGET = 0.25
DEFAULT_OUT = Path("/tmp/closure-sweep")


def points(scene_path: Path, n: int | None = None) -> dict[str, list]:
    """The zipped sweep axes (box.nubar, box.height, box.shear_rate) for a base scene with n disks (default: the
    scene's) (module docstring)."""
    from shearstudy import scene as scene_mod
    from shearstudy.contact import theory_restitution
    from shearstudy.theory import kinetic

    s = scene_mod.load(scene_path)
    n = n or s.particles.n
    e = theory_restitution(s.contact_law)["e"]
    heights, rates = [], []
    for nu in NUS:
        heights.append(float(round(math.sqrt(n * math.pi / (4 * nu)))))
        c = kinetic.coefficients(nu, e, closure="enskog")
        R_u = math.sqrt(4 * (1 - e * e) * float(c.nu2g) / (kinetic.SQRT_2PI * float(c.eta)))
        rates.append(float(f"{R_u * math.sqrt(THETA_TARGET):.4g}"))
    return {"box.nubar": list(NUS), "box.height": heights, "box.shear_rate": rates}


def folder(law: str, n: int | None) -> str:
    return law if n is None else f"{law}-N{n}"


def command(law: str, out: Path, n: int | None = None) -> list[str]:
    """The sweep of one contact law; ``n``: a box of n disks instead of the scene's (the size check)."""
    zipped = points(SCENES[law], n)
    if n is not None:  # the small boxes at SMALL_NUS only
        keep = [i for i, nu in enumerate(zipped["box.nubar"]) if nu in SMALL_NUS[law]]
        zipped = {k: [v[i] for i in keep] for k, v in zipped.items()}
    args = [sys.executable, "-m", "shearstudy", "sweep", str(SCENES[law].relative_to(HERE.parents[1])), "--jobs", "1",
            "--out", str(out / folder(law, n))]
    if n is not None:
        args += ["--vary", f"particles.n={n}"]
    for k, v in zipped.items():
        args += ["--zip", f"{k}=" + ",".join(f"{x:g}" for x in v)]
    return args


#: the box sizes: the scene's N = 300 and the smaller N = 100, where the larger box does not stay uniform
#: (its u_x − γ̇y departs from flat by 1.5–3.5 % beyond its errors at ν ≥ 0.4, and at 0.8 it layers); the small
#: boxes only at those ν (SMALL_NUS: the machine is shared, so not the whole range)
SIZES = (None, 100)
SMALL_NUS = {"nonrotational": (0.4, 0.5, 0.6, 0.7, 0.75, 0.8), "rotational": (0.4, 0.6, 0.8)}


def run(out: Path, sizes=SIZES) -> None:
    for law, n in [(law, n) for n in sizes for law in SCENES]:
        cmd = command(law, out, n)
        print(" ".join(cmd), flush=True)
        t0 = time.time()
        subprocess.run(cmd, check=False, cwd=HERE.parents[1])
        print(f"{law}: {time.time() - t0:.0f} s", flush=True)


def report(out: Path) -> None:
    from shearstudy import __version__
    from shearstudy.runfolder import RunFolder
    from shearstudy.study import homogeneous

    rows = {}
    for law, n in [(law, n) for law in SCENES for n in SIZES]:
        key = folder(law, n)
        rows[key] = []
        for sp in sorted((out / key).glob("*/statepoint.json")):
            run = RunFolder(sp.parent)
            summary = run.summary() or {}
            try:
                r = homogeneous.analyse(run)
            except Exception as exc:  # a point that did not finish is reported, not hidden
                r = {"nu": json.loads(sp.read_text()).get("overrides", {}).get("box.nubar"), "error": str(exc)}
            for u in (r.get("uniformity") or {}).values():  # compact: the per-slab profiles stay in the run folders
                if isinstance(u, dict):
                    u.pop("profile", None), u.pop("error", None)
            (r.get("uniformity") or {}).pop("y", None)
            r["wall_s"], r["steps"], r["steps_per_s"] = summary.get("wall_s"), summary.get("steps"), summary.get("steps_per_s")
            r["status"] = summary.get("status")
            r["law"] = law
            rows[key].append(r)
        rows[key].sort(key=lambda r: r.get("nu") or 0)
    result = {"what": "steady homogeneous simple shear (Lees-Edwards) per area fraction, both contact laws; "
                      "shearstudy.study.homogeneous.analyse of each run folder",
              "commands": {folder(law, n): " ".join(command(law, out, n)).replace(sys.executable, "python")
                           for law in SCENES for n in SIZES},
              "report_command": "python analysis/closure/sweep.py report", "version": __version__,
              "theta_target": THETA_TARGET, "points": rows}
    (HERE / "homogeneous.json").write_text(json.dumps(json_safe(result), indent=1) + "\n")
    _markdown(result)
    _figure(result)


def json_safe(o):
    """``o`` with non-finite floats as None and numpy scalars as Python's, for strict JSON."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [json_safe(v) for v in o]
    if isinstance(o, (np.floating, np.integer)):
        return json_safe(o.item())
    return o


def plus_minus(v, digits=3) -> str:
    """A (value, error) pair as 'value ± error', or '—' where there is no finite value."""
    if v is None or v[0] is None or not math.isfinite(v[0]):
        return "—"
    return f"{v[0]:.{digits}g} ± {v[1]:.2g}"


def _markdown(result: dict) -> None:
    lines = ["# Homogeneous simple shear: the constitutive functions per ν",
             "",
             f"Written by `{result['report_command']}` (shearstudy {result['version']}) from the runs of",
             ""]
    lines += [f"    {c}" for c in result["commands"].values()]
    lines += ["", "Largest departure: max over slabs of |ν(y) − ν̄|/ν̄, |u_x − γ̇y|/(γ̇L_y/2), |θ(y) − θ̄|/θ̄. "
              "Steady by the package's criterion (shear power in place of the wall power, "
              "`shearstudy.study.homogeneous`); means from t_steady to the end, errors from 10 batch means. "
              "Units: θ in U²/8, γ̇ in U/(2σ), stress ρ_pU²/4, loss ρ_pU³/(8σ). Z = 2p/(νθ); η = −2P_xy/(θ^½γ̇); "
              "ratios to the closures at the measured ν, θ (e of Eq. 12 with friction). Uniform: reduced χ² of "
              "ν(y), u_x − γ̇y, θ(y) against flat ≤ 2.", ""]
    for law, rows in result["points"].items():
        lines += [f"## {law}", "",
                  "| ν | N | L_x × L_y | γ̇ | t_steady | θ | Z | η | work/loss | g(σ⁺) | g_eff | p/p_paper | "
                  "η/η_paper | η/η_enskog | Γ/Γ_paper | Γ/Γ_enskog | ω/(−γ̇/2) | θ_rot/θ | "
                  "uniform (χ² ν, u, θ; largest departure) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            if "measured" not in r:
                lines.append(f"| {r.get('nu')} | {r.get('N', '')} | | {r.get('shear_rate', '')} | "
                             f"{'not steady' if r.get('steady') is False else r.get('error', r.get('status'))} "
                             "| | | | | | | | | | | | | | |")
                continue
            m, q, u = r["measured"], r["ratios"], r["uniformity"]
            chi = ", ".join(f"{u[k]['chi2_dof']:.2g}" for k in ("nu", "ux_minus_shear", "theta"))
            chi += "; " + ", ".join(f"{100 * u[k]['max_relative']:.1f} %" for k in ("nu", "ux_minus_shear", "theta"))
            lines.append(
                f"| {r['nu']:g} | {r['N']} | {r['L_x']:.1f} × {r['L_y']:g} | {r['shear_rate']:.4g} | {r['t_steady']:g} | "
                f"{plus_minus(m['theta'])} | {plus_minus(m['Z'])} | {plus_minus(m['eta'])} | {plus_minus(m['work_over_loss'])} | "
                f"{plus_minus(m['g_contact'])} | {plus_minus(m['g_eff'])} | {plus_minus(q['paper']['p'])} | {plus_minus(q['paper']['eta'])} | "
                f"{plus_minus(q['enskog']['eta'])} | {plus_minus(q['paper']['loss'])} | {plus_minus(q['enskog']['loss'])} | "
                f"{plus_minus(m.get('spin_over_vorticity'))} | {plus_minus(m.get('theta_rot_over_theta'))} | "
                f"{'yes' if u['uniform'] else 'no'} ({chi}) |")
        lines += [""]
    lines += ["## Cost", "", "| law | ν | N | steps | wall s | steps/s |", "|---|---|---|---|---|---|"]
    for law, rows in result["points"].items():
        for r in rows:
            if r.get("wall_s"):
                lines.append(f"| {law} | {r.get('nu')} | {r.get('N', '')} | {r['steps']} | {r['wall_s']:.0f} | "
                             f"{r['steps_per_s']:.0f} |")
    (HERE / "homogeneous.md").write_text("\n".join(lines) + "\n")


def _figure(result: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shearstudy.theory import kinetic

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    marks = {"nonrotational": "o", "rotational": "s", "nonrotational-N100": "^", "rotational-N100": "v"}
    colours = {"nonrotational": "C0", "rotational": "C3", "nonrotational-N100": "C9", "rotational-N100": "C1"}
    for law, rows in result["points"].items():
        ok = [r for r in rows if "measured" in r]
        if not ok:
            continue
        nu = np.array([r["nu"] for r in ok])
        uni = np.array([r["uniformity"]["uniform"] for r in ok])
        for ax, (key, sub) in zip(axes, (("Z", None), ("eta", "paper"), ("loss", "paper"))):
            vals = np.array([(r["measured"]["Z"] if sub is None else r["ratios"][sub][key]) for r in ok], float)
            for sel, fill in ((uni, None), (~uni, "none")):
                if sel.any():
                    ax.errorbar(nu[sel], vals[sel, 0], vals[sel, 1], fmt=marks[law], mfc=fill, capsize=2,
                                color=colours[law],
                                label=f"{law}" + ("" if fill is None else " (not uniform)"))
        e = ok[0]["e"]
        grid = np.linspace(0.02, 0.8, 200)
        c = kinetic.coefficients(grid, e, closure="paper")
        if law.endswith("-N100"):
            continue
        axes[0].plot(grid, 1 + (1 + e) * grid * c.g, lw=1, label=f"1 + (1+e)νg, e = {e:.3f} ({law})")
        ens = kinetic.coefficients(grid, e, closure="enskog")
        axes[1].plot(grid, ens.eta / c.eta, lw=1, ls=":", label=f"enskog, e = {e:.3f}")
    axes[0].set(xlabel="ν", ylabel="Z = p/(ρθ) = 2p/(νθ)", yscale="log", title="pressure")
    axes[1].set(xlabel="ν", ylabel="η / η_paper (measured ν, θ)", title="viscosity")
    axes[2].set(xlabel="ν", ylabel="Γ / Γ_paper (Eq. 23, measured ν, θ)", title="loss rate")
    for ax in axes[1:]:
        ax.axhline(1, color="k", lw=0.5)
    axes[2].axhline(2, color="grey", lw=0.5, ls="--", label="enskog (2 × Eq. 23)")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.suptitle("Steady homogeneous shear (Lees–Edwards), N = 300 and 100 disks; open: not uniform in y "
                 "(reduced χ² of ν, u_x − γ̇y or θ against flat > 2)")
    fig.tight_layout()
    fig.savefig(HERE / "homogeneous.png", dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=("run", "run-small", "report", "points"))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    a = ap.parse_args()
    if a.what == "run":
        run(a.out, (None,))
    elif a.what == "run-small":
        run(a.out, (100,))
    elif a.what == "report":
        report(a.out)
    else:
        for law in SCENES:
            print(law, points(SCENES[law]))


if __name__ == "__main__":
    main()
