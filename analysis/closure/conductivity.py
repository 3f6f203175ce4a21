"""The heat conductivity κ(ν) and the density-gradient coefficient λ(ν) of Eq. (22), measured in small sheared
channels that are not the channel the closure predicts (docs/closures.md §7).

    python analysis/closure/conductivity.py run [--out DIR]      # the channels, one LAMMPS process at a time
    python analysis/closure/conductivity.py report [--out DIR]   # conductivity.json, conductivity.md, the figure

The setup: the paper presets' contact laws, walls and δt (analysis/closure/scenes/ch-*.toml, from
shearstudy/data/paper-*-fast.toml) in channels of N = 1000 disks and Δ = 60σ at ν̄ ∈ NUBARS, run until steady by
the package's criterion (time.stop = "steady", shearstudy.dem.steadiness) and averaged 1000 time units.  The
predicted channel is N = 5000, Δ = 180σ, ν̄ = 0.121: none of these runs is it, none is fitted to it.

Per run: the steady window [t_steady, t_end] (shearstudy.study.steadystate.seed_steadiness), the local energy
balance slab by slab (shearstudy.study.local.energy_balance_local, contacts route), and the bulk (wall layers of
shearstudy.study.compare.WALL_LAYER left out) in 5-slab stencils (shearstudy.study.conductivity.run_slabs): the
flow-frame q_y with the contacts' collisional part against A = −κ_E θ^½ ∂_yθ and B = −λ_E θ^{3/2} ∂_yν
(Eq. 22 with the enskog coefficients).  Per contact law, the stencils of every run that is steady and passes its
energy balance (RMS pull ≤ MAX_PULL) are pooled in ν bins (NU_EDGES) and q = aA + bB fitted per bin
(shearstudy.study.conductivity.fit_multipliers): a = κ/κ_E, b = λ/λ_E, and a₁ with b held at 1.  Nothing
measured is typed here: everything is read from the run folders.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
SCENES = {"nonrotational": HERE / "scenes" / "ch-nonrotational.toml", "rotational": HERE / "scenes" / "ch-rotational.toml"}
NUBARS = (0.05, 0.2, 0.3, 0.4)
DEFAULT_OUT = Path("/work/runs/conductivity")
#: a run is used when its local energy balance has an RMS pull at most this (the balance closes within errors)
MAX_PULL = 2.0
#: the ν bins the stencils are pooled in (area fraction)
NU_EDGES = (0.03, 0.08, 0.25, 0.45, 0.7, 0.82)
#: b = λ/λ_E counts as determined in a bin when the bin is not ill-conditioned and b's error is at most this
B_ERR_MAX = 0.5


def command(law: str, out: Path) -> list[str]:
    """The sweep of one contact law over NUBARS (one point at a time), run from the repository root."""
    return [sys.executable, "-m", "shearstudy", "sweep", str(SCENES[law].relative_to(REPO)), "--vary",
            "box.nubar=" + ",".join(f"{x:g}" for x in NUBARS), "--jobs", "1", "--out", str(out / law)]


def printable(cmd: list[str]) -> str:
    return " ".join(["python" if c == sys.executable else c for c in cmd])


#: the caps a run is extended to [2σ/U]: first T_EXTEND, then once more to T_EXTEND_2 if still not steady
T_EXTEND, T_EXTEND_2 = 5500, 6500


def extension(path: Path) -> list[str] | None:
    """The command that extends a run, or None.  At its first cap (the scene's time.t_end) a run that was not
    steady and averaged for ``time.average`` is resumed with the cap raised to :data:`T_EXTEND` (it stops earlier
    once steady and averaged); at that cap a run that the criterion re-evaluated on its files
    (shearstudy.study.steadystate.seed_steadiness) still finds not steady is resumed once more to
    :data:`T_EXTEND_2`."""
    from shearstudy import scene as scene_mod
    from shearstudy.study import measurements as meas
    from shearstudy.study.steadystate import seed_steadiness

    s = json.loads((path / "summary.json").read_text())
    sc = scene_mod.load(path / "scene.toml", recorded=True)
    base = scene_mod.load(SCENES["rotational" if sc.contact.tangential else "nonrotational"])
    t_end = float(s.get("t_end", 0.0))
    if "averaged" in str(s.get("reason", "")):
        return None
    if t_end <= base.time.t_end + 1e-6:
        t = T_EXTEND
    elif abs(t_end - T_EXTEND) < 1e-6 and not seed_steadiness(meas.load_run(path)).steady:
        t = T_EXTEND_2
    else:
        return None
    return [sys.executable, "-m", "shearstudy", "run", "--resume", str(path), "--t-end", str(t), "--no-progress"]


def run(out: Path) -> None:
    """The two sweeps, then the extensions of every run that needs them (:func:`extension`), one at a time."""
    for law in SCENES:
        cmd = ["nice", "-n", "10", *command(law, out)]
        print("+", printable(cmd), flush=True)
        subprocess.run(cmd, cwd=REPO, check=True)
    for _ in (T_EXTEND, T_EXTEND_2):  # two passes: the first cap raised, then the second where still not steady
        for law in SCENES:
            for d in _points(out, law):
                ext = extension(d)
                if ext:
                    print("+", printable(ext), flush=True)
                    subprocess.run(["nice", "-n", "10", *ext], cwd=REPO, check=True)


def _points(out: Path, law: str) -> list[Path]:
    """The sweep's run folders that hold a summary (finished runs), by ν̄."""
    rows = []
    for d in sorted((out / law).iterdir()) if (out / law).is_dir() else []:
        if (d / "summary.json").exists() and (d / "scene.toml").exists():
            from shearstudy import scene as scene_mod

            rows.append((scene_mod.load(d / "scene.toml", recorded=True).box.nubar, d))
    return [d for _, d in sorted(rows)]


def analyse_run(path: Path) -> tuple[dict, object]:
    """One run: steadiness, the energy balance and its bulk stencils (module docstring)."""
    from shearstudy.study import measurements as meas
    from shearstudy.study.compare import WALL_LAYER
    from shearstudy.study.conductivity import run_slabs
    from shearstudy.study.local import energy_balance_local, steady_run
    from shearstudy.study.steadystate import seed_steadiness

    r = meas.load_run(path)
    ss = seed_steadiness(r)
    eb = energy_balance_local(steady_run(r, ss.t_from, ss.t_end))
    slabs = run_slabs(r.path, ss.t_from, ss.t_end, wall_layer=WALL_LAYER)
    summary = json.loads((path / "summary.json").read_text())
    bulk = np.abs(eb.y) <= 0.5 * float(r.scene.box.height) - WALL_LAYER
    row = {"folder": path.name, "nubar": float(r.scene.box.nubar), "N": int(r.scene.particles.n),
           "height": float(r.scene.box.height), "e": slabs.e, "steady": bool(ss.steady), "t_steady": ss.t_steady,
           "t_from": ss.t_from, "t_end": ss.t_end, "energy_ratio": ss.energy_ratio,
           "energy_ratio_err": ss.energy_ratio_err, "t_steady_run": summary.get("t_steady"),
           "run_reason": summary.get("reason"), "steps_per_s": summary.get("steps_per_s"),
           "wall_s": summary.get("wall_s"),
           "energy_balance": {"route": eb.route, "rms_pull": eb.rms_over_err,
                              "steady_rms_pull": eb.steady_rms_over_err,
                              "bulk_rms_pull": float(np.sqrt(np.mean(eb.z[bulk] ** 2))),
                              "max_abs_pull": float(np.max(np.abs(eb.z))), "storage_rms": eb.storage_rms},
           "nu_range": [float(np.min(slabs.nu)), float(np.max(slabs.nu))],
           "spin_share_rms": float(np.sqrt(np.mean(slabs.qy_spin ** 2)) / np.sqrt(np.mean(slabs.qy ** 2))),
           "stencils_dropped": slabs.dropped, "command": json.loads((path / "run.json").read_text()).get("command_line"),
           "resumed": summary.get("resumed"), "stencils": slabs.as_dict()}
    row["used"] = bool(ss.steady and eb.rms_over_err <= MAX_PULL)
    base = _base_cap(r.scene)  # the runs that passed it were resumed by :func:`extension`, cap by cap
    row["extended_by"] = [f"python -m shearstudy run --resume {path} --t-end {cap} --no-progress"
                          for cap in (T_EXTEND, T_EXTEND_2) if ss.t_end > base + 1e-6 and
                          (cap == T_EXTEND or ss.t_end > T_EXTEND + 1e-6)]
    return row, slabs


def _base_cap(sc) -> float:
    from shearstudy import scene as scene_mod

    return float(scene_mod.load(SCENES["rotational" if sc.contact.tangential else "nonrotational"]).time.t_end)


def report(out: Path) -> None:
    import shearstudy
    from shearstudy.study.conductivity import COLLINEAR_COS, HALF_WIDTH, binned_fits, fit_multipliers

    laws = {}
    for law in SCENES:
        runs, used = [], []
        for d in _points(out, law):
            row, slabs = analyse_run(d)
            runs.append(row)
            if row["used"]:
                used.append(slabs)
        bins = []
        if used:
            for lo, hi, f in zip(NU_EDGES[:-1], NU_EDGES[1:], binned_fits(used, NU_EDGES)):
                b = f.as_dict()
                b.update(nu_lo=lo, nu_hi=hi, b_determined=bool(f.n >= 3 and not f.ill_conditioned
                                                                 and f.b_err <= B_ERR_MAX))
                bins.append(b)
            cat = {k: np.concatenate([getattr(s, k) for s in used]) for k in ("qy", "qy_err", "A", "A_err", "B",
                                                                                "B_err")}
            pooled = fit_multipliers(cat["qy"], cat["qy_err"], cat["A"], cat["A_err"], cat["B"], cat["B_err"]).as_dict()
        else:
            pooled = None
        laws[law] = {"scene": str(SCENES[law].relative_to(REPO)), "runs": runs, "bins": bins, "all_bins": pooled}
    doc = {"what": "kappa/kappa_enskog (a) and lambda/lambda_enskog (b) of Eq. (22) from the bulk stencils of small "
                   "steady sheared channels (N = 1000, Delta = 60 sigma) at several mean area fractions, pooled "
                   "in nu bins; the heat flux in each slab's flow frame with the contacts' collisional part; a1 the "
                   "fit with b held at 1",
           "version": shearstudy.__version__,
           "commands": {law: printable(command(law, out)) for law in SCENES},
           "report_command": "python analysis/closure/conductivity.py report" + ("" if out == DEFAULT_OUT else f" --out {out}"),
           "settings": {"max_pull": MAX_PULL, "nu_edges": list(NU_EDGES), "b_err_max": B_ERR_MAX,
                        "collinear_cos": COLLINEAR_COS, "stencil_slabs": 2 * HALF_WIDTH + 1,
                        "wall_layer": _wall_layer()},
           "laws": laws}
    (HERE / "conductivity.json").write_text(json.dumps(doc, indent=1, default=_json) + "\n")
    (HERE / "conductivity.md").write_text(markdown(doc))
    figure(doc)
    print(f"wrote {HERE / 'conductivity.json'}, conductivity.md, conductivity.png")


def _wall_layer() -> float:
    from shearstudy.study.compare import WALL_LAYER

    return float(WALL_LAYER)


def _json(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x))


def _f(x, d=3):
    return "–" if x is None or not np.isfinite(x) else f"{x:.{d}f}"


def markdown(doc: dict) -> str:
    lines = ["# κ and λ of Eq. (22) from small sheared channels", "",
             "Written by `" + doc["report_command"] + f"` (shearstudy {doc['version']}) from the runs of", ""]
    lines += [f"    {c}" for c in doc["commands"].values()]
    s = doc["settings"]
    lines += ["", "Per run: steady by the package's criterion (shearstudy.dem.steadiness re-evaluated on the run's files "
              "by shearstudy.study.steadystate.seed_steadiness; in brackets the onset the run's own tracker reported when "
              "it stopped), averaged over [t_steady, t_end]; "
              "the local energy balance (channel frame, collisional flux from the contacts) as RMS pull over all "
              f"slabs, over the bulk, and without the storage term.  A run is used when steady and its RMS pull is "
              f"≤ {s['max_pull']:g}.  The bulk leaves out {s['wall_layer']:g}σ at each wall; its slabs are taken in "
              f"disjoint stencils of {s['stencil_slabs']} slabs.", ""]
    for law, L in doc["laws"].items():
        lines += [f"## {law}", "", "| ν̄ | e | steady | t_steady (the run's own) | t_end | energy-balance pull (all / bulk / "
                  "no storage) | stencils (dropped) | ν of the stencils | spin share of q | steps/s (last leg) | used |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in L["runs"]:
            eb = r["energy_balance"]
            lines.append(f"| {r['nubar']:g} | {r['e']:.3f} | {r['steady']} | {_f(r['t_steady'], 0)} "
                         f"({_f(r['t_steady_run'], 0)}) | {r['t_end']:.0f} | "
                         f"{eb['rms_pull']:.2f} / {eb['bulk_rms_pull']:.2f} / {eb['steady_rms_pull']:.2f} | "
                         f"{len(r['stencils']['nu'])} ({r['stencils_dropped']}) | "
                         f"{r['nu_range'][0]:.3f}–{r['nu_range'][1]:.3f} | {r['spin_share_rms']:.3f} | "
                         f"{_f(r['steps_per_s'], 0)} | {r['used']} |")
        lines += ["", "| ν bin | n | ⟨ν⟩ | a = κ/κ_E | b = λ/λ_E | ρ(a,b) | cos(A,B) | χ²/dof | a₁ (b = 1) | χ²/dof | "
                  "da₁/db | λ share | b determined |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for b in L["bins"]:
            if b["n"] < 3:
                lines.append(f"| {b['nu_lo']:g}–{b['nu_hi']:g} | {b['n']} |" + " – |" * 11)
                continue
            lines.append(f"| {b['nu_lo']:g}–{b['nu_hi']:g} | {b['n']} | {b['nu_mean']:.3f} | {b['a']:.2f} ± {b['a_err']:.2f} | "
                         f"{b['b']:.3g} ± {b['b_err']:.2g} | {b['rho_ab']:.2f} | {b['cos_AB']:.3f} | "
                         f"{b['chi2'] / max(b['dof'], 1):.2f} | {b['a1']:.2f} ± {b['a1_err']:.2f} | "
                         f"{b['chi2_1'] / max(b['dof_1'], 1):.2f} | {b['da1_db']:.3f} | {b['lam_share']:.3f} | "
                         f"{b['b_determined']} |")
        lines.append("")
    lines += ["Errors: one standard error, scaled by √(χ²/dof) where that exceeds 1.  ‘λ share’: the median "
              "|B|/(|A| + |B|) of the bin's stencils, how much of Eq. (22) the λ term carries; da₁/db how far a₁ moves per "
              "unit of the b it holds (λ between 0 and 2λ_E moves a₁ by ±|da₁/db|).  A bin is ill-conditioned "
              f"when |cos(A, B)| > {s['collinear_cos']:g}; b is determined when it is not and b's error is ≤ "
              f"{s['b_err_max']:g}.", ""]
    return "\n".join(lines)


def figure(doc: dict) -> None:
    """conductivity.png: q_y measured against Eq. (22) with enskog's coefficients, and a, b per ν bin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    markers = {"nonrotational": "o", "rotational": "s"}
    for law, L in doc["laws"].items():
        for r in L["runs"]:
            st = r["stencils"]
            q, A, B = (np.asarray(st[k]) for k in ("qy", "A", "B"))
            scale = np.max(np.abs(q))  # each run over its own largest |q|: runs differ by orders of magnitude
            sc = axes[0].scatter((A + B) / scale, q / scale, c=np.asarray(st["nu"]), cmap="viridis", vmin=0, vmax=0.8,
                                 marker=markers[law], s=14 if r["used"] else 6, alpha=1 if r["used"] else 0.3)
        bins = [b for b in L["bins"] if b["n"] >= 3]
        if not bins:
            continue
        nu = np.array([b["nu_mean"] for b in bins])
        for key, ax, off in (("a1", axes[1], -0.002), ("a", axes[1], 0.002)):
            ax.errorbar(nu + off, [b[key] for b in bins], [b[key + "_err"] for b in bins], fmt=markers[law],
                        mfc="none" if key == "a" else None, capsize=2, ms=4,
                        label=f"{law}: " + ("a₁ (b = 1)" if key == "a1" else "a (b free)"))
        axes[2].errorbar(nu, [b["b"] for b in bins], [b["b_err"] for b in bins], fmt=markers[law], capsize=2, ms=4,
                         label=law)
    axes[0].plot([-1.5, 1.5], [-1.5, 1.5], "k-", lw=0.6, label="q = Eq. (22), enskog κ, λ")
    axes[0].set_xlim(-2, 2)
    fig.colorbar(sc, ax=axes[0], label="ν of the stencil (area fraction)")
    axes[0].set(xlabel="(−κ_E θ^½ ∂θ/∂y − λ_E θ^{3/2} ∂ν/∂y) / max|q_y|  [1]",
                ylabel="measured q_y (flow frame) / max|q_y|  [1]",
                title="bulk stencils, each run over its largest |q_y|\n(o nonrotational, □ rotational; faint: not used)")
    axes[0].legend(fontsize=8)
    axes[1].axhline(1, color="k", lw=0.5)
    axes[1].set(xlabel="ν (area fraction, bin mean)", ylabel="a = κ / κ_enskog  [1]", title="conductivity multiplier")
    axes[1].legend(fontsize=7)
    axes[2].axhline(1, color="k", lw=0.5)
    axes[2].set(xlabel="ν (area fraction, bin mean)", ylabel="b = λ / λ_enskog  [1]", yscale="symlog",
                title="density-gradient multiplier (symlog)")
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "conductivity.png", dpi=110)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("run", "report"))
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of the run folders (default %(default)s)")
    a = ap.parse_args(argv)
    (run if a.what == "run" else report)(a.out)


if __name__ == "__main__":
    main()
