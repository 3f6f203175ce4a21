"""Gather linear.json, the hydro2d-*.json runs and the DEM series into results.json and results.md.

    python analysis/band2d/results.py

Layout: ``L`` → {box length (σ): {case: {"dem": {...}, "hydro2d": {...}, "linear": {...}, "closure": NAME,
"verdict": {...}, "closures": {closure: {"linear": {...}, "hydro2d": {...}, "frozen": {...}}}}}}, units in the file.
The top-level ``hydro2d`` and ``linear`` of a case are those of the best closure the package has (``BEST``: the one
calibrated in homogeneous shear, ``dem-calibrated``, where it was run; else ``garzo-dufty``), named in
``closure``; every closure's are under ``closures``.
``dem`` (from ``dem_series.json``): the DEM run at that L, ``wavelength``, ``amplitude``, ``drift``
(across the channel) and its wander, by the study's own band statistics.
``linear``: ``growth_at_box_mode`` (leading mode at k = 2π/L), ``phase_speed`` (its |c|), ``grows``,
``most_unstable_wavelength`` (of the modes the box allows, k = 2πm/L: the one with the largest growth, σ) and its
growth.  ``hydro2d`` (a start displaced by 3σ — the 1D steady state where it has a band, as ``dem-calibrated``
with friction, else a band imposed by hand and run in 1D to t_band — and the ``steady`` start with noise, when run):
``wavelength``, ``amplitude``, ``drift`` at the end of the run (NaN where the finder sees no band), the amplitude's
1/e decay time (``decay_time``), the drift of the first mode's phase along x while the amplitude is at least
0.1σ, and ``x_structure`` (max |ν − ⟨ν⟩_x|) at the end of each run.  ``frozen`` (frozen.json): the frozen-time
eigenvalues about the banded 1D state, leading and sinuous, at k = 2π/L.
``verdict`` (:func:`verdict`): does the continuum (best closure) reproduce the DEM's undulation — its saturated
wavelength within one box mode of the DEM's, and its saturated amplitude within a factor 1.5 of the DEM's.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import shearstudy

sys.path.insert(0, str(Path(__file__).parent))
from hydro2d import RESOLVED  # noqa: E402

HERE = Path(__file__).parent
#: the closures in order of preference for the side-by-side comparison: calibrated in homogeneous shear first
BEST = ("dem-calibrated", "garzo-dufty")
#: the issue's criterion for "the continuum reproduces the undulation": amplitude within this factor of the DEM's
AMPLITUDE_FACTOR = 1.5
UNITS = {"L": "sigma", "wavelength": "sigma", "amplitude": "sigma", "growth": "1/(2 sigma/U)",
         "phase_speed": "U/2, channel frame, |c| of a mirror pair", "drift": "U/2, channel frame, along x",
         "decay_time": "2 sigma/U (amplitude below 1/e of its start)", "x_structure": "area fraction", "t": "2 sigma/U"}




def _decay_time(run: dict) -> float:
    """The first kept time at which the band's amplitude is below 1/e of its start (2σ/U); NaN if never."""
    rows = run["series"]
    a0 = rows[0]["amplitude"]
    for r in rows[1:]:
        if not r["has_band"] or r["amplitude"] < a0 / np.e:
            return float(r["t"])
    return float("nan")


def gather(here: Path = HERE) -> dict:
    lin = json.loads((here / "linear.json").read_text())
    out = {"command": "python analysis/band2d/results.py", "version": shearstudy.__version__, "units": UNITS,
           "sources": {"linear": lin["command"]}, "L": {}}
    frozen = json.loads((here / "frozen.json").read_text()) if (here / "frozen.json").exists() else None
    if frozen:
        out["sources"]["frozen"] = frozen["command"]
    runs = {}  # (case, closure, "displaced" or "steady", L): a displaced start (the 1D steady state's where run,
    for p in sorted(here.glob("hydro2d-*.json")):  # else the imposed band's), and the undisplaced steady start
        r = json.loads(p.read_text())
        kind = "displaced" if r.get("displace") else r["start"]
        key = (r["case"], r["closure"], kind, float(r["L"]))
        if kind == "displaced" and key in runs and runs[key][1]["start"] == "steady":
            continue
        runs[key] = (p.name, r)
    for key, c in lin["cases"].items():
        case, closure = key.split("/")
        for L, b in c["boxes"].items():
            entry = {"linear": {"growth_at_box_mode": b["growth"], "phase_speed": b["phase_speed"], "grows": b["grows"],
                                "most_unstable_wavelength": b["most_unstable_allowed"]["wavelength"],
                                "most_unstable_growth": b["most_unstable_allowed"]["growth"]}}
            h2 = {}
            band = runs.get((case, closure, "displaced", float(L)))
            if band:
                name, r = band
                f = r["final"]
                first = r["series"][0]
                h2.update({"wavelength": f["wavelength"], "amplitude": f["amplitude"], "drift": r["final"]["drift"],
                           "has_band": f["has_band"], "amplitude_start": first["amplitude"],
                           "amplitude_max": max(x["amplitude"] for x in r["series"] if x["has_band"]),
                           "t_end": r["series"][-1]["t"], "decay_time": _decay_time(r), "x_structure": f["x_structure"],
                           "start": (f"1D band at t = {r['t_band']:g}" if r["start"] == "band" else "1D steady state")
                                    + f" displaced {r['displace']:g} sigma sin(2 pi x/L)",
                           "source": name})
            steady = runs.get((case, closure, "steady", float(L)))
            if steady:
                name, r = steady
                h2["steady_start"] = {"has_band": r["final"]["has_band"], "x_structure_start": r["series"][0]["x_structure"],
                                      "x_structure_end": r["final"]["x_structure"], "t_end": r["series"][-1]["t"], "source": name}
            if h2:
                entry["hydro2d"] = h2
            if frozen and closure == frozen["closure"] and case in frozen["cases"]:
                entry["frozen"] = frozen["cases"][case]["boxes"][L]
            out["L"].setdefault(L, {}).setdefault(case, {}).setdefault("closures", {})[closure] = entry
    dem = here / "dem_series.json"  # the DEM's box-length series (dem_series.py): beside the closures, per case
    if dem.exists():
        d = json.loads(dem.read_text())
        out["sources"]["dem"] = d["made_by"]["command"]
        out["units"].update({f"dem {k}": v for k, v in d["units"].items()})
        for case, rows in d["dem"].items():
            for L, r in rows.items():
                key = f"{float(L):g}"
                out["L"].setdefault(key, {}).setdefault(case, {})["dem"] = {
                    k: r.get(k) for k in ("wavelength", "amplitude", "amplitude_err", "drift", "drift_err", "centre_std",
                                          "amplitude_relaxation", "amplitude_relaxation_err", "amplitude_relaxation_run",
                                          "steady", "t_steady", "t_end", "run")}
    for L, cases in out["L"].items():
        for case, e in cases.items():
            cl = e.get("closures", {})
            best = next((c for c in BEST if "hydro2d" in cl.get(c, {})), next((c for c in BEST if c in cl), None))
            if best is None:
                continue
            e["closure"] = best
            e["linear"] = cl[best]["linear"]
            if "hydro2d" in cl[best]:
                e["hydro2d"] = cl[best]["hydro2d"]
            if "dem" in e and "hydro2d" in e:
                e["verdict"] = verdict(e["dem"], e["hydro2d"], float(L), e.get("linear"))
    chk = here / "dtcheck" / "hydro2d-nonrotational-garzo-dufty-band-displaced3-180.json"
    if chk.exists() and ("nonrotational", "garzo-dufty", "displaced", 180.0) in runs:
        ref = json.loads(chk.read_text())
        run = runs[("nonrotational", "garzo-dufty", "displaced", 180.0)][1]
        out["dt_check"] = {"run": "nonrotational/garzo-dufty/band/L = 180", "dt_max": _dt_max(run), "dt_max_ref": _dt_max(ref),
                           "amplitude_max": [max(r["amplitude"] for r in x["series"]) for x in (run, ref)],
                           "below": {f"{lvl:g}": [_first_below(x, lvl) for x in (run, ref)] for lvl in (2.0, 1.0, 0.3)},
                           "decay_time": _decay_time(run), "decay_time_ref": _decay_time(ref), "source": "dtcheck/" + chk.name}
    return out


def verdict(dem: dict, h2: dict, L: float, linear: dict | None = None) -> dict:
    """Whether the 2D continuum's saturated band reproduces the DEM's undulation at box length ``L`` (σ):
    ``wavelength_ok`` when both have a band and their wavelengths differ by less than one box mode
    (|1/λ_c − 1/λ_DEM|·L < 1, i.e. the same mode number), ``amplitude_ratio`` = the continuum's saturated
    amplitude over the DEM's, ``amplitude_ok`` when it lies within a factor ``AMPLITUDE_FACTOR``; ``reproduces``
    when both hold.  The saturated amplitude is the 2D run's at its end, unless that run is still decaying (its
    end below its start) while the linear theory (``linear``) says the box mode decays: then the only state it
    saturates at is the flat one, amplitude 0 (``saturated`` says which).  A continuum band below the finder's
    resolution (``hydro2d.RESOLVED``) has no wavelength."""
    decaying = float(h2["amplitude"]) < float(h2.get("amplitude_start", np.inf)) and \
        linear is not None and linear["growth_at_box_mode"] < 0
    a_c, a_d = (0.0 if decaying else float(h2["amplitude"])), float(dem["amplitude"])
    resolved = bool(h2.get("has_band")) and a_c >= RESOLVED and np.isfinite(h2.get("wavelength", np.nan))
    wl_ok = bool(resolved and abs(L / h2["wavelength"] - L / dem["wavelength"]) < 1.0)
    ratio = a_c / a_d if a_d > 0 else float("nan")
    amp_ok = bool(np.isfinite(ratio) and 1 / AMPLITUDE_FACTOR <= ratio <= AMPLITUDE_FACTOR)
    return {"wavelength_ok": wl_ok, "amplitude_ratio": ratio, "amplitude_ok": amp_ok, "reproduces": wl_ok and amp_ok,
            "continuum_resolved": resolved, "saturated": "flat (decaying)" if decaying else "end of run",
            "saturated_amplitude": a_c}


def _first_below(run: dict, level: float) -> float:
    """The first kept time after the amplitude's maximum at which it is below ``level`` σ (2σ/U)."""
    rows = run["series"]
    i = int(np.argmax([r["amplitude"] for r in rows]))
    return next((float(r["t"]) for r in rows[i:] if r["amplitude"] < level), float("nan"))


def _dt_max(run: dict) -> float:
    words = run["command"].split()
    return float(words[words.index("--dt-max") + 1]) if "--dt-max" in words else 100.0


def table(res: dict) -> str:
    lines = ["# Band undulation from continuum theory: linear stability and 2D hydro against L", "",
             f"Command: `{res['command']}` (shearstudy {res['version']}); sources: `{res['sources']['linear']}` and "
             "`analysis/band2d/hydro2d.py` runs (commands in each hydro2d-*.json).", "",
             "Units: " + "; ".join(f"{k}: {v}" for k, v in res["units"].items()) + ".", "",
             "| L | case | closure | linear: growth at 2π/L | \\|c\\| | most unstable allowed λ (growth) | "
             "frozen band: displacement-mode growth | 2D band: amplitude start, max → end | 1/e time | λ | drift | "
             "2D steady start: x-structure start → end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for L, cases in res["L"].items():
        for case, ce in cases.items():
            for closure, e in ce.get("closures", {}).items():
                li = e["linear"]
                h = e.get("hydro2d", {})
                band = (f"{h['amplitude_start']:.2f}, {h['amplitude_max']:.2f} → {h['amplitude']:.1e} (t = {h['t_end']:g}) | "
                        f"{h['decay_time']:.0f} | {h['wavelength']:g} | {h['drift']:+.3f}") if "amplitude" in h else "— | — | — | —"
                fz = e.get("frozen", {}).get("sinuous")
                fzs = f"{fz['growth']:.2e}" if fz else "—"
                st = h.get("steady_start")
                sts = f"{st['x_structure_start']:.3f} → {st['x_structure_end']:.1e} (t = {st['t_end']:g})" if st else "—"
                lines.append(f"| {L} | {case} | {closure} | {li['growth_at_box_mode']:.3e} | {li['phase_speed']:.3f} | "
                             f"{li['most_unstable_wavelength']:g} ({li['most_unstable_growth']:.2e}) | {fzs} | {band} | {sts} |")
    chk = res.get("dt_check")
    if chk:
        lines += ["", f"Time-step check ({chk['run']}): dt_max {chk['dt_max']:g} against {chk['dt_max_ref']:g}: amplitude maxima "
                  f"{chk['amplitude_max'][0]:.2f}σ and {chk['amplitude_max'][1]:.2f}σ; 1/e times {chk['decay_time']:.0f} and "
                  f"{chk['decay_time_ref']:.0f}; below " + ", ".join(f"{k}σ at t = {v[0]:.0f} and {v[1]:.0f}" for k, v in chk["below"].items())
                  + "."]
    dem_rows = [(L, c, ce["dem"]) for L, cs in res["L"].items() for c, ce in cs.items() if "dem" in ce]
    if dem_rows:
        lines += ["", "## The DEM at the same L (dem_series.py: one run per L and case, L = 180 the committed four seeds)", "",
                  "| L | case | wavelength | amplitude | drift across the channel | centre std | steady | run |",
                  "|---|---|---|---|---|---|---|---|"]
        for L, c, d in sorted(dem_rows, key=lambda x: (x[1], float(x[0]))):
            err = d.get("amplitude_err")
            amp = f"{d['amplitude']:.2f}" + (f" ± {err:.2f}" if err is not None and np.isfinite(err) else "")
            lines.append(f"| {L} | {c} | {d['wavelength']:.0f} | {amp} | {d['drift']:+.1e} ± {d['drift_err']:.0e} | "
                         f"{d['centre_std']:.2f} | {'yes' if d['steady'] else 'no (last two blocks)'} | {d['run']} |")
    side = [(L, c, ce) for L, cs in res["L"].items() for c, ce in cs.items() if "dem" in ce and "linear" in ce]
    if side:
        lines += ["", "## Side by side: the DEM, the 2D continuum and the linear theory (the best closure run at each L)", "",
                  "| L | case | closure | DEM λ | DEM amplitude | 2D continuum λ | 2D amplitude at its end (largest) | "
                  "linear: most unstable allowed λ | growth at 2π/L | \\|c\\| | reproduced? |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for L, c, ce in sorted(side, key=lambda x: (x[1], float(x[0]))):
            d, li, h, v = ce["dem"], ce["linear"], ce.get("hydro2d", {}), ce.get("verdict")
            hs = (f"{h['wavelength']:g} | {h['amplitude']:.1e} ({h['amplitude_max']:.2f})" if "amplitude" in h else "— | —")
            lines.append(f"| {L} | {c} | {ce['closure']} | {d['wavelength']:.0f} | {d['amplitude']:.2f}"
                         f"{'' if d['steady'] else ' (not steady)'} | {hs} | {li['most_unstable_wavelength']:g} | "
                         f"{li['growth_at_box_mode']:.2e} | {li['phase_speed']:.3f} | "
                         f"{'—' if v is None else ('yes' if v['reproduces'] else 'no')} |")
    lines += ["", "## Summary (generated from the numbers above)", ""]
    grow = [(L, c, cl) for L, cs in res["L"].items() for c, ce in cs.items() for cl, e in ce.get("closures", {}).items()
            if e["linear"]["grows"]]
    lines.append("- Linear stability of the 1D steady state: " + (
        "no box mode k = 2π/L grows for any case, closure or L." if not grow else f"box modes grow in {grow}."))
    for L, cs in res["L"].items():
        for case, ce in cs.items():
            for closure, e in ce.get("closures", {}).items():
                h = e.get("hydro2d", {})
                if "amplitude" in h:
                    fz = e.get("frozen", {}).get("sinuous")
                    fzs = (f"; the frozen-time displacement mode decays at {fz['growth']:.2e} per 2σ/U "
                           f"(1/e time {-1 / fz['growth']:.0f}, overlap {fz['overlap']:.2f})") if fz else ""
                    lines.append(f"- L = {L}σ, {case}, {closure}: the displaced band's amplitude goes "
                                 f"{h['amplitude_start']:.2f}σ → max {h['amplitude_max']:.2f}σ → {h['amplitude']:.1e}σ by "
                                 f"t = {h['t_end']:g} (below 1/e of its start from t = {h['decay_time']:.0f}"
                                 f"{', after a transient rise' if h['amplitude_max'] > 1.05 * h['amplitude_start'] else ''}){fzs}.")
    for L, c, d in sorted(dem_rows, key=lambda x: (x[1], float(x[0]))):
        ce = res["L"][L][c]
        v, h = ce.get("verdict"), ce.get("hydro2d")
        if v is None:
            lines.append(f"- L = {L}σ, {c}: the DEM's band undulates at λ = {d['wavelength']:.0f}σ with amplitude "
                         f"{d['amplitude']:.2f}σ; no 2D continuum run at this L.")
            continue
        lines.append(f"- L = {L}σ, {c}: the DEM's band undulates at λ = {d['wavelength']:.0f}σ with amplitude "
                     f"{d['amplitude']:.2f}σ{'' if d['steady'] else ' (not yet steady)'}; the 2D continuum "
                     f"({ce['closure']}) ends at {h['amplitude']:.1e}σ at t = {h['t_end']:g}"
                     + (", still decaying where every box mode decays, so it saturates flat"
                        if v["saturated"] != "end of run" else f", {v['amplitude_ratio']:.1e} of it")
                     + (": it reproduces the undulation." if v["reproduces"] else
                        f": it does not reproduce it (wavelength within one box mode: {'yes' if v['wavelength_ok'] else 'no'}; "
                        f"amplitude within a factor {AMPLITUDE_FACTOR:g}: {'yes' if v['amplitude_ok'] else 'no'})."))
    return "\n".join(lines) + "\n"


def main():
    res = gather()
    (HERE / "results.json").write_text(json.dumps(res, indent=1, default=float))
    (HERE / "results.md").write_text(table(res))


if __name__ == "__main__":
    main()
