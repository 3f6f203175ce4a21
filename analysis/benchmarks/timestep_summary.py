"""Compare the time-step branches of ``timestep_steady.py`` with the literal δt and choose the preset's δt.

Per case and factor f (δt = f × 4e-4), over the branch after ``T_SKIP`` (the state re-settles to its new δt):

* ē (head-on) and β(10°), β(60°) of binary collisions in LAMMPS at that δt (16 phases each);
* the steady energy balance per wall length (wall power, dE/dt, the directly measured loss), the wall stresses
  on both walls and the contact fractions, each a time average with a batch-means error;
* the x-averaged and band-frame steady profiles (ν, θ, u_x): the RMS over the bulk slabs of the difference
  from f = 1 in units of the combined error, ``z_rms``;
* the run time per unit of simulated time (the branch's own wall time, with the machine's load).

Every difference is given with its combined error and as z = Δ/σ.  The errors of a run's averages (batch
means of the samples, scatter of ten blocks of profile windows) miss the slowest motion of the band, so the
yardstick is measured: a *null* branch at δt × 1 with fresh velocity fluctuations (same positions, same flow
and temperature in every 1σ slab; ``shearstudy.dem.refresh``) is compared with δt × 1 exactly as every other
δt is.  Its z per group of quantities (energy balance, wall stresses, contacts, each frame's profiles) is the
calibration ``c`` of that group (at least 1), and every z of that group is divided by it.

Threshold: a δt is accepted when every calibrated |z| ≤ 2 and, per group, the RMS of the calibrated z is ≤ 1:
"within one combined error" on average, with the combined error no smaller than two branches of the same
physics actually differ (with some ten comparisons per δt, asking every single |z| ≤ 1 would reject the null
itself).  The binary-collision quantities (ē, β) are deterministic up to the impact phase: their error is the
phase scatter, they have no null, and they are held to the same z without calibration.

What is judged is what the study measures and what its theory takes in (:data:`JUDGED`): ē, the only
property of a binary collision the kinetic theory uses (Eq. (12) turns ē and μ into the theory's e; no β enters
any closure or wall law, and the wall laws the study compares are measured from the steady state itself, in
the wall-stress and energy groups), and every steady-state group.  β(10°), β(60°) are reported, not judged:
they describe the contact law's integration, which the steady groups show the state does not feel.  The two
paper scenes share k_n, η_n and so the contact duration: they take **one** δt, the largest such that it and every
smaller one are accepted in both cases (:func:`choose`).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from shearstudy import paper, stats
from shearstudy.dem import collide as C
from shearstudy.dem.steadiness import wall_power
from shearstudy.profiles import Profiles
from shearstudy.runfolder import BAND_PROFILES, RunFolder

T_SKIP = 100.0  # 2σ/U after the branch point left out of every average
ANGLES = (10.0, 60.0)
FIELDS = ("nu", "theta", "ux")
WALL_LAYER = 5.0  # σ: the bulk slabs compared, as the study's agreement measure


def _mean(x) -> tuple[float, float]:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return stats.batch_means(x) if x.size >= 40 else (float(np.mean(x)), math.nan)


def scalars(folder: RunFolder) -> dict:
    """Time averages (batch-means errors) of one branch after T_SKIP, paper units."""
    s = folder.scene()
    ts = folder.timeseries()
    k = ts["t"] > T_SKIP
    per_length = math.pi / (2.0 * s.length)  # (mU²/2)/(2σ/U) -> ρ_pU³/8 per wall length
    to_stress = 1.0 / (s.units.stress * s.length)
    out = {}
    out["wall_power"] = tuple(v * per_length for v in _mean(wall_power(ts, s)[k]))
    slope, slope_err = stats.trend(ts["t"][k], ts["E"][k])
    out["dEdt"] = (slope * per_length, slope_err * per_length)
    dis = folder.dissipation_series()
    if dis is not None:
        kd = dis["t"] > T_SKIP
        total = dis["D_pp"] + dis["D_pw"] + np.nan_to_num(dis.get("Dt_pp", 0.0)) + np.nan_to_num(dis.get("Dt_pw", 0.0))
        out["loss_direct"] = tuple(v * per_length for v in _mean(total[kd]))
    out["tau_top"] = tuple(v * to_stress for v in _mean(ts["fx_top"][k]))
    out["tau_bot"] = tuple(-v * to_stress for v in _mean(ts["fx_bot"][k]))
    out["p_top"] = tuple(v * to_stress for v in _mean(ts["fy_top"][k]))
    out["p_bot"] = tuple(-v * to_stress for v in _mean(ts["fy_bot"][k]))
    out["contact_frac"] = _mean(ts["contact_frac"][k])
    out["multibody_frac"] = _mean(ts["multibody_frac"][k])
    return out


def mean_profile(prof: Profiles) -> dict:
    """Average of the windows after T_SKIP (ν plain, u and θ ν-weighted) with errors from their scatter."""
    keep = np.flatnonzero(prof.t_start >= T_SKIP - 1e-9)
    nu = prof.nu[keep]
    w = np.where(np.isfinite(nu), nu, 0.0)
    out = {}
    nb = min(10, keep.size)
    parts = np.array_split(np.arange(keep.size), nb)

    def avg(idx):
        d = {"nu": np.nanmean(nu[idx], axis=0)}
        for name in ("theta", "ux"):
            v = getattr(prof, name)[keep][idx]
            ok = np.isfinite(v) & (w[idx] > 0)
            with np.errstate(invalid="ignore", divide="ignore"):
                d[name] = np.where(ok, v, 0).__mul__(w[idx]).sum(0) / np.where(ok, w[idx], 0).sum(0)
        return d

    full = avg(np.arange(keep.size))
    blocks = [avg(p) for p in parts]
    for name in FIELDS:
        out[name] = full[name]
        out[name + "_err"] = np.nanstd([b[name] for b in blocks], axis=0, ddof=1) / math.sqrt(nb)
    out["y"] = prof.y
    return out


def profile_z(a: dict, b: dict, height: float | None) -> dict:
    """RMS over the compared slabs of (a − b)/√(σ_a² + σ_b²), per field; slabs matched by position."""
    out = {}
    ya, yb = np.round(a["y"], 6), np.round(b["y"], 6)
    common, ia, ib = np.intersect1d(ya, yb, return_indices=True)
    bulk = np.ones(common.size, bool) if height is None else np.abs(common) <= height / 2 - WALL_LAYER
    for name in FIELDS:
        d = a[name][ia] - b[name][ib]
        e = np.hypot(a[name + "_err"][ia], b[name + "_err"][ib])
        ok = bulk & np.isfinite(d) & np.isfinite(e) & (e > 0)
        out[name] = float(np.sqrt(np.mean((d[ok] / e[ok]) ** 2))) if ok.any() else math.nan
    return out


def collisions(case_scene, factor: float) -> dict:
    """ē (head-on) and β at ANGLES of binary collisions at δt = factor × the scene's (mean ± s.e. over phases)."""
    dt = case_scene.dt_lammps * factor
    head = C.collide(case_scene, [0.0], n_phase=16, dt=dt)
    e = np.array([r.e for r in head])
    out = {"ebar": (float(e.mean()), float(e.std(ddof=1) / math.sqrt(e.size)))}
    if case_scene.contact.tangential:
        obl = C.collide(case_scene, list(ANGLES), n_phase=16, dt=dt)
        for g in ANGLES:
            b = np.array([r.beta for r in obl if r.gamma_deg == g])
            out[f"beta_{g:g}"] = (float(b.mean()), float(b.std(ddof=1) / math.sqrt(b.size)))
    return out


GROUPS = {"collisions": ("ebar", "beta_10", "beta_60"),
          "energy balance": ("wall_power", "dEdt", "loss_direct"),
          "wall stresses": ("tau_top", "tau_bot", "p_top", "p_bot"),
          "contacts": ("contact_frac", "multibody_frac")}


def _compare(run: RunFolder, ref: dict, scene, H: float, f: float, coll: dict | None) -> dict:
    """Values and raw z of one branch against the δt × 1 reference ``ref`` (its scalars, collisions, profiles)."""
    s = scalars(run)
    summ = run.summary()
    row = {"factor": f, "dt": f * paper.DT, "wall_s": summ["wall_s"], "s_per_time": summ["wall_s"] / summ["t_end"],
           "steps_per_s": summ["steps_per_s"], "values": {}, "z": {}, "profile_z": {}}
    for name, (v, e) in {**s, **(coll or {})}.items():
        rv, re_ = {**ref["scalars"], **ref["collisions"]}[name]
        row["values"][name] = [v, e]
        comb = math.hypot(e, re_) if np.isfinite([e, re_]).all() else math.nan
        row["z"][name] = (v - rv) / comb if comb > 0 else 0.0
    row["profile_z"]["xavg"] = profile_z(mean_profile(run.profiles()), ref["xavg"], H)
    if ref["band"] is not None and run.has(BAND_PROFILES):
        row["profile_z"]["band"] = profile_z(mean_profile(Profiles.load(run.file(BAND_PROFILES))), ref["band"], H)
    return row


def _group_rms(row: dict) -> dict:
    """Raw RMS of z per group: the scalar groups and each frame's profiles (ν, θ, u_x together)."""
    out = {}
    for g, names in GROUPS.items():
        v = [row["z"][n] for n in names if n in row["z"] and np.isfinite(row["z"][n])]
        if v:
            out[g] = float(np.sqrt(np.mean(np.square(v))))
    for fr, v in row["profile_z"].items():
        out[f"profiles {fr}"] = float(np.sqrt(np.nanmean(np.square(list(v.values())))))
    return out


def summarize(work: Path, out: Path, version: str = "") -> dict:
    rows, nulls = [], {}
    by_case: dict[str, dict[float, RunFolder]] = {}
    null_runs: dict[str, RunFolder] = {}
    for p in sorted(Path(work).glob("*-x*")):
        if not RunFolder(p).finished:
            continue
        m = re.match(r"(\w+)-x([\d.]+)(-fresh)?$", p.name)
        if m and m.group(3):
            null_runs[m.group(1)] = RunFolder(p)
        elif m:
            by_case.setdefault(m.group(1), {})[float(m.group(2))] = RunFolder(p)
    for case, runs in sorted(by_case.items()):
        if 1.0 not in runs:
            continue
        ref_run = runs[1.0]
        scene = ref_run.scene()
        H = scene.box.height
        ref = {"scalars": scalars(ref_run), "collisions": collisions(scene, 1.0),
               "xavg": mean_profile(ref_run.profiles()),
               "band": mean_profile(Profiles.load(ref_run.file(BAND_PROFILES))) if ref_run.has(BAND_PROFILES) else None}
        # the null: how far a fresh ×1 branch lies from ×1; its group RMS calibrates every z of the group
        calib = {}
        if case in null_runs:
            nrow = _compare(null_runs[case], ref, scene, H, 1.0, None)
            nrow["group_rms_z"] = _group_rms(nrow)
            calib = {g: max(1.0, v) for g, v in nrow["group_rms_z"].items()}
            nulls[case] = {**nrow, "calibration": calib}
        for f in sorted(runs):
            if f == 1.0:
                continue
            row = {"case": case, **_compare(runs[f], ref, scene, H, f, collisions(scene, f))}
            raw = _group_rms(row)
            row["group_rms_z_raw"] = raw  # calibrated and judged by judge()
            rows.append(row)
    result = {"rows": rows, "nulls": nulls, "t_skip": T_SKIP,
              "made_by": {"command": "python analysis/benchmarks/timestep_steady.py summarize --work WORK",
                          "version": version}}
    return write(judge(result), out)


#: what decides a δt (module docstring): ē, the theory's input through Eq. (12), and every steady-state group
JUDGED = ("ebar", "wall_power", "dEdt", "loss_direct", "tau_top", "tau_bot", "p_top", "p_bot", "contact_frac",
          "multibody_frac")
JUDGED_GROUPS = ("theory input", "energy balance", "wall stresses", "contacts", "profiles xavg", "profiles band")


def judge(result: dict) -> dict:
    """Accept or reject every row of ``result`` on :data:`JUDGED` (calibrated z) and choose the δt (:func:`choose`).

    Works on the rows alone (their raw z, raw group RMS and the nulls' calibration), so a committed
    ``timestep_steady.json`` can be judged again without its run folders."""
    group_of = {n: g for g, names in GROUPS.items() for n in names}
    for row in result["rows"]:
        calib = result["nulls"].get(row["case"], {}).get("calibration", {})
        z = {n: v for n, v in row["z"].items() if n in JUDGED and np.isfinite(v)}
        zc = {n: abs(v) / calib.get(group_of.get(n, ""), 1.0) for n, v in z.items()}
        groups = {g: v / calib.get(g, 1.0) for g, v in row["group_rms_z_raw"].items() if g != "collisions"}
        if "ebar" in z:
            groups["theory input"] = abs(z["ebar"])
        row["group_rms_z"] = groups
        row["max_abs_z"] = max(zc.values()) if zc else math.nan
        row["worst"] = max(zc, key=zc.get) if zc else ""
        row["accepted"] = bool(row["max_abs_z"] <= 2.0 and all(v <= 1.0 for v in groups.values() if np.isfinite(v)))
        row["rejected_by"] = sorted([g for g, v in groups.items() if v > 1.0] +
                                    ([f"|z| {row['worst']}"] if row["max_abs_z"] > 2.0 else []))
    factor = choose(result["rows"])
    cases = sorted({r["case"] for r in result["rows"]})
    result["chosen_factor"] = {c: factor for c in cases}
    result["chosen_dt"] = {c: factor * paper.DT for c in cases}
    result["threshold"] = ("every calibrated |z| <= 2 and calibrated RMS z <= 1 per group (calibration: the fresh "
                           "δt×1 branch against δt×1) over " + ", ".join(JUDGED_GROUPS) +
                           "; β of binary collisions reported, not judged; one δt for both cases")
    return result


def choose(rows: list[dict]) -> float:
    """The largest δt factor such that it and every smaller one are accepted in every case (1 if none is)."""
    best = 1.0
    for f in sorted({r["factor"] for r in rows}):
        if not all(r["accepted"] for r in rows if r["factor"] == f):
            break
        best = f
    return best


def write(result: dict, out: Path) -> dict:
    """``timestep_steady.{json,md}`` and the Pareto plot into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "timestep_steady.json").write_text(json.dumps(result, indent=1, default=float) + "\n")
    (out / "timestep_steady.md").write_text(markdown(result) + "\n")
    plot(result, out / "pareto_timestep_steady.png")
    print(markdown(result))
    return result


def markdown(result: dict) -> str:
    lines = ["# Time step on the steady state of the paper scenes (generated by timestep_steady.py summarize)", "",
             f"Branches of N = 5000 from one steady restart at the literal δt (t = 3000), 600 time units each with "
             f"every measurement on; averages after t = {result['t_skip']:g} of each branch.  z = difference from "
             "δt×1 over the combined error; for the groups of steady-state quantities z is divided by the "
             "calibration c of the group, the RMS z of a fresh δt×1 branch (the null).  Threshold: "
             f"{result['threshold']}.", "",
             "Chosen: " + ", ".join(f"{c} δt×{f:g} = {result['chosen_dt'][c]:g}" for c, f in
                                    result["chosen_factor"].items()) + " (2σ/U).", ""]
    lines += ["## The null (fresh δt×1 branch against δt×1): raw RMS z per group = calibration c", "",
              "| case | energy balance | wall stresses | contacts | profiles x-avg | profiles band |", "|---|---|---|---|---|---|"]
    for case, n in result["nulls"].items():
        g = n["group_rms_z"]
        lines.append(f"| {case} | " + " | ".join(f"{g.get(k, math.nan):.2f}" for k in
                                                  ("energy balance", "wall stresses", "contacts", "profiles xavg",
                                                   "profiles band")) + " |")
    names = ["ebar", "beta_10", "wall_power", "loss_direct", "tau_top", "tau_bot", "p_top", "contact_frac"]
    lines += ["", "## Every δt against δt×1", "",
              "| case | δt/4e-4 | s per 2σ/U | " + " | ".join(f"z {n}" for n in names) +
              " | profiles x-avg z_rms (ν, θ, u_x) | band | calibrated group RMS (energy, walls, contacts, x-avg, band)"
              " | accepted |",
              "|---|---|---|" + "---|" * len(names) + "---|---|---|---|"]
    for r in result["rows"]:
        zs = " | ".join(f"{r['z'].get(n, math.nan):+.2f}" for n in names)
        px, pb = r["profile_z"].get("xavg", {}), r["profile_z"].get("band", {})
        g = r["group_rms_z"]
        gs = ", ".join(f"{g.get(k, math.nan):.2f}" for k in ("energy balance", "wall stresses", "contacts",
                                                              "profiles xavg", "profiles band"))
        verdict = "yes" if r["accepted"] else "no: " + ", ".join(r["rejected_by"])
        lines.append(f"| {r['case']} | {r['factor']:g} | {r['s_per_time']:.3g} | {zs} | "
                     f"{', '.join(f'{px.get(k, math.nan):.2f}' for k in FIELDS)} | "
                     f"{', '.join(f'{pb.get(k, math.nan):.2f}' for k in FIELDS)} | {gs} | {verdict} |")
    lines += ["", "z of ē and β (binary collisions, 16 impact phases) is raw: they are deterministic up to the phase.",
              "Judged: ē (the theory's input, through Eq. (12)) and the steady-state groups; β is reported, not "
              "judged (no closure or wall law uses it).  One δt for both cases (they share the contact duration).",
              "Run time per 2σ/U is each branch's own wall time; the branches ran two at a time on a shared machine.",
              "", "Values (mean ± error) per quantity:", ""]
    for r in [*result["nulls"].values(), *result["rows"]]:
        vals = ", ".join(f"{k} {v[0]:.4g} ± {abs(v[1]):.2g}" for k, v in r["values"].items())
        lines.append(f"- {r.get('case', 'null')} δt×{r['factor']:g}{' (null)' if 'calibration' in r else ''}: {vals}")
    return "\n".join(lines)


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for case, mk in (("nonrotational", "o"), ("rotational", "s")):
        rows = [r for r in result["rows"] if r["case"] == case]
        if not rows:
            continue
        x = [r["s_per_time"] for r in rows]
        y = [max(v for g, v in r["group_rms_z"].items() if np.isfinite(v) and g != "collisions") for r in rows]
        axes[0].plot(x, y, mk + "-", label=case)
        for r, xi, yi in zip(rows, x, y):
            axes[0].annotate(f"δt×{r['factor']:g}", (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize=7)
        if all("beta_10" in r["values"] for r in rows):
            axes[1].plot([r["factor"] for r in rows], [r["z"]["beta_10"] for r in rows], mk + "-",
                         label=f"{case}: β(10°)")
        axes[1].plot([r["factor"] for r in rows], [r["z"]["ebar"] for r in rows], mk + "--", label=f"{case}: ē",
                     ms=9 if case == "nonrotational" else 5, mfc="none" if case == "nonrotational" else None)
    axes[0].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[0].set_xlabel("run time [s per 2σ/U simulated; 2 branches at a time]")
    axes[0].set_ylabel("largest calibrated RMS z of the steady-state groups [1]")
    axes[0].set_title("Steady state: cost against the difference from δt = 4e-4", fontsize=9)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[1].axhspan(-1, 1, color="0.9")
    axes[1].set_xlabel("δt / 4e-4 [1]")
    axes[1].set_ylabel("z of the binary-collision value [1]")
    axes[1].set_title("Contact law: ē and β(10°) against δt = 4e-4", fontsize=9)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
