"""Figures and tables of the steady state, the dense band and the agreement table (beyond the paper).

Each ``plot_*`` takes a :class:`shearstudy.study.figures.Results` (a study folder) and optionally the Axes to
draw on, and returns the Figure; each ``*_table`` returns Markdown.  :data:`FIGURES` and :data:`TABLES` name
them for the report and for :func:`render_all` (the study writes ``figures/<name>.png``).

* ``steadiness``: E(t) of every seed with its steady onset and averaged window, and the band centre y_c(t);
* ``kymograph``: ν(y, t) of the first seed, the band centreline height on top;
* ``band_snapshot``: the last configuration with the band centreline found in it;
* ``structure_factor``: S(k_x) of the snapshots (a standing undulation keeps its peak, a transient one decays);
* ``band_frame``: the steady ν, θ, u_x x-averaged and in the band's own frame;
* ``agreement``: which closure × wall law × method describes the steady DEM best, in both frames.
"""

from __future__ import annotations

import copy
import json
import math

import matplotlib.pyplot as plt
import numpy as np

from shearstudy.study import agreement as agreement_mod
from shearstudy.theory.closure_names import CLOSURES
from shearstudy.study.figures import (AXIS, CASE_COLOR, COLORS, COMPARED, FIELD_LABEL, Results, _blank_to_message,
                                      _empty, _errorbar,
                                      _legend, _md_table, _num, _panels, _pm, _title, _window, render_figures)


def _steady(res: Results, case: str) -> dict:
    return (res.case(case) or {}).get("steady") or {}


def plot_steadiness(res: Results, ax=None):
    """E(t) per seed (top) and the band centre height y_c(t) (bottom), steady onset and averaged window marked."""
    cases = [c for c in res.cases if res.array("series", f"{c}.npz") is not None]
    if not cases:
        return _empty("steady state: no energy series in this study", ax)
    fig, axes, own = _panels(ax, 2 * len(cases), ncols=len(cases), figsize=(5.6 * len(cases), 6.4))
    for j, case in enumerate(cases):
        s = res.array("series", f"{case}.npz")
        seeds = sorted(int(k[2:]) for k in s if k.startswith("E_"))
        per = {d["seed"]: d for d in _steady(res, case).get("seeds", [])}
        top, bot = axes[j], axes[len(cases) + j]
        for i, seed in enumerate(seeds):
            col = COLORS[i % len(COLORS)]
            top.plot(s[f"t_{seed}"], s[f"E_{seed}"], color=col, lw=0.7, label=f"seed {seed}")
            if f"yc_{seed}" in s:
                bot.plot(s[f"tc_{seed}"], s[f"yc_{seed}"], ".", color=col, ms=1.0, label=f"seed {seed}")
            d = per.get(seed) or {}
            for a in (top, bot):
                if d.get("steady") and d.get("t_from") is not None:
                    a.axvspan(d["t_from"], d["t_end"], color=col, alpha=0.08)
                if d.get("t_steady") is not None:
                    a.axvline(d["t_steady"], color=col, ls="--", lw=0.8)
        top.set_title(f"{case}: E(t); dashed: steady onset, shaded: averaged", fontsize=8)
        top.set_xlabel(AXIS["t"])
        top.set_ylabel(AXIS["E"])
        bot.set_title(f"{case}: band centre height (each sample)", fontsize=8)
        bot.set_xlabel(AXIS["t"])
        bot.set_ylabel("band centre y_c [σ]")
    _blank_to_message(axes[len(cases):], "no band centreline in these runs (measure.band off, or no band found)")
    _legend(fig, axes)
    _title(fig, axes, own, "The steady state: energy balance and band motion (criterion: shearstudy.dem.steadiness)")
    return fig


def steadiness_table(res: Results) -> str:
    rows = []
    for case in res.cases:
        for d in _steady(res, case).get("seeds", []):
            rows.append([case, str(d["seed"]), _num(d.get("t_steady"), "g", "not steady"),
                         f"{_num(d.get('t_from'), 'g')} – {_num(d.get('t_end'), 'g')}",
                         _pm(d.get("energy_ratio"), d.get("energy_ratio_err"), ".2g"), str(d.get("stop_reason") or "")])
    if not rows:
        return "*No steadiness verdict in this study.*"
    return ("Steady by the energy balance (|dE/dt| / loss ≤ 0.1 in every block), the band's order parameters and "
            "the profiles (`shearstudy.dem.steadiness`):\n\n" +
            _md_table(["case", "seed", "t_steady [2σ/U]", "averaged window [2σ/U]", "|dE/dt| / loss", "stopped"],
                      rows))


def plot_kymograph(res: Results, ax=None):
    """ν(y, t) of the first seed of each case as an image, with the band centreline height y_c(t)."""
    data = [(c, res.array("series", f"{c}-kymograph.npz")) for c in res.cases]
    data = [(c, k) for c, k in data if k is not None and np.size(k.get("nu", [])) > 0]
    if not data:
        return _empty("kymograph: no profile windows in this study", ax)
    fig, axes, own = _panels(ax, len(data), figsize=(5.8 * len(data), 3.8))
    for a, (case, k) in zip(axes, data):
        t, y, nu = np.asarray(k["t"]), np.asarray(k["y"]), np.asarray(k["nu"])
        im = a.pcolormesh(t, y, nu, shading="nearest", cmap="viridis", vmin=0, vmax=max(0.85, float(np.nanmax(nu))))
        if "yc" in k:
            a.plot(k["t_line"], k["yc"], ".", color="w", ms=0.6, alpha=0.6, label="band centre y_c")
        a.set_xlabel(AXIS["t"])
        a.set_ylabel(AXIS["y"])
        a.set_title(f"{case}, seed {int(k['seed'])}: ν(y, t), x-averaged windows", fontsize=8)
        fig.colorbar(im, ax=a, label="ν [1]")
    _title(fig, axes, own, "Kymograph of the area fraction; the white dots follow the band's centre")
    return fig


def plot_band_snapshot(res: Results, ax=None):
    """The last snapshot of each case (the disks as points) with the band centreline y_c(x) fitted to it."""
    from shearstudy.dem import band as band_mod

    data = [(c, res.array("snapshots", f"{c}.npz")) for c in res.cases]
    data = [(c, s) for c, s in data if s is not None and len(s["t"])]
    if not data:
        return _empty("band snapshot: no snapshots in this study", ax)
    meta0 = json.loads(str(data[0][1]["meta"]))
    aspect = meta0["height"] / meta0["L"]
    fig, axes, own = _panels(ax, len(data), ncols=1, figsize=(8.0, (8.0 * aspect + 0.9) * len(data)))
    for a, (case, s) in zip(axes, data):
        meta = json.loads(str(s["meta"]))
        x, y = np.asarray(s["x"][-1]), np.asarray(s["y"][-1])
        a.plot(x, y, ",", color="k", alpha=0.7)
        line = band_mod.centreline(x % meta["L"], y, meta["L"], meta["height"],
                                   modes=band_mod.resolvable_modes(meta["L"]))
        if line.has_band:
            xs = np.linspace(0, meta["L"], 400)
            a.plot(xs, line.evaluate(xs), color="C3", lw=1.5, label="band centreline y_c(x)")
        a.set_xlim(0, meta["L"])
        a.set_ylim(-meta["height"] / 2, meta["height"] / 2)
        a.set_aspect("equal")
        a.set_xlabel(AXIS["x"])
        a.set_ylabel(AXIS["y"])
        lab = str(s["label"][-1]) if "label" in s else "t"
        a.set_title(f"{case}, seed {meta.get('seed')}, t = {float(s['t'][-1]):g} ({lab})" +
                    ("" if line.has_band else ": no band found"), fontsize=8)
    _legend(fig, axes)
    _title(fig, axes, own, "The dense band and its centreline (shearstudy.dem.band)")
    return fig


def plot_structure_factor(res: Results, ax=None):
    """S(k_x) of the disks' x positions at every snapshot: an undulating band shows a peak at its wavenumber."""
    data = [(c, res.array("snapshots", f"{c}.npz")) for c in res.cases]
    data = [(c, s) for c, s in data if s is not None and "S" in s and np.size(s["S"])]
    if not data:
        return _empty("structure factor: no snapshots in this study", ax)
    fig, axes, own = _panels(ax, len(data), figsize=(5.0 * len(data), 3.6))
    for a, (case, s) in zip(axes, data):
        for i, t in enumerate(np.asarray(s["t"])):
            a.plot(s["k"], s["S"][i], "o-", ms=3, color=plt.cm.viridis(i / max(1, len(s["t"]) - 1)), label=f"t = {t:g}")
        a.set_yscale("log")
        a.set_xlabel("k_x [1/σ]")
        a.set_ylabel("S(k_x) [1]")
        a.set_title(case, fontsize=8)
        a.legend(fontsize=6)
    _title(fig, axes, own, "Structure factor of the x positions at the snapshots")
    return fig


def _visited(p):
    """A band-frame profile only where disks were seen (θ defined): its ỹ grid spans every distance a
    centreline could give, and most of the far bins are never reached, so their ν = 0 is no measurement."""
    q = copy.deepcopy(p)
    seen = np.isfinite(q.theta)
    q.nu = np.where(seen, q.nu, np.nan)
    q.nu_err = np.where(seen, q.nu_err, np.nan)
    return q


def plot_band_frame(res: Results, ax=None):
    """Steady ν, θ, u_x of each case: x-averaged against y and in the band frame against the distance ỹ."""
    cases = res.cases
    if not cases:
        return _empty("band frame: no cases in this study", ax)
    fig, axes, own = _panels(ax, 3 * len(cases), ncols=3, figsize=(13.0, 3.4 * len(cases)))
    for r, case in enumerate(cases):
        prof = (res.case(case) or {}).get("profiles") or {}
        xavg, band = res.profiles(prof.get("steady")), res.profiles(prof.get("steady-band"))
        band = _visited(band) if band is not None else None
        for j, k in enumerate(COMPARED):
            a = axes[3 * r + j]
            if xavg is not None:
                _errorbar(a, xavg, k, color=CASE_COLOR[case], label="x-averaged, against y")
            if band is not None:
                _errorbar(a, band, k, color="k", fmt="s", ms=2.5, label="band frame, against ỹ")
            a.set_xlabel("y or ỹ [σ]")
            a.set_ylabel(AXIS[k])
            a.set_title(f"{case}: {FIELD_LABEL[k]} ({_window(xavg)})", fontsize=8)
    _legend(fig, axes)
    _title(fig, axes, own, "The steady profiles in the channel frame and in the band's own frame")
    return fig


def _paper_frame(res: Results) -> str:
    """Which frame the paper's Figs. 9–10 correspond to, with this study's difference between the two."""
    parts = []
    for case in res.cases:
        b = (res.case(case) or {}).get("band") or {}
        if b.get("peak_nu_band") is None or b.get("peak_nu_xavg") is None:
            continue
        parts.append(f"{case}: peak ν {_num(b['peak_nu_band'], '.3f')} in the band frame, "
                     f"{_num(b['peak_nu_xavg'], '.3f')} x-averaged; width {_num(b.get('width_band'), '.3g')} σ "
                     f"against {_num(b.get('width_xavg'), '.3g')} σ")
    return ("The paper's Figs. 9–10 are DEM profiles averaged over x at fixed y (its Sec. V uses no other "
            "frame), so they resemble this study's x-averaged profiles by construction; the band frame shows "
            "how much that average smears the band (" + "; ".join(parts) + ").") if parts else ""


def band_table(res: Results) -> str:
    rows = []
    for case in res.cases:
        b = (res.case(case) or {}).get("band") or {}
        if not b.get("n_seeds"):
            continue
        rows.append([case, str(b.get("n_seeds", 0)), _num(b.get("band_fraction"), ".2f"),
                     _pm(b.get("peak_nu_xavg"), b.get("peak_nu_xavg_err")), _pm(b.get("peak_nu_band"), b.get("peak_nu_band_err")),
                     f"{_num(b.get('width_xavg'), '.3g')} / {_num(b.get('width_band'), '.3g')}",
                     _pm(b.get("amplitude"), b.get("amplitude_err")), _pm(b.get("wavelength"), b.get("wavelength_err")),
                     f"{_num(b.get('centre_mean'), '.3g')} (std {_num(b.get('centre_std'), '.3g')})",
                     _pm(b.get("drift"), b.get("drift_err")), _pm(b.get("diffusion"), b.get("diffusion_err"))])
    if not rows:
        return "*No band measured in this study (its scenes have `measure.band` off, or no steady window).*"
    return (_paper_frame(res) + "\n\n" + "The band over each seed's steady window: peak ν of the steady profile in each frame, its full width at "
            "half maximum above the profile's minimum, the amplitude and wavelength of the centreline's undulation, "
            "the centre height's drift (σ per 2σ/U) and diffusion coefficient (σ² per 2σ/U, from its mean square "
            "displacement):\n\n" +
            _md_table(["case", "seeds", "samples with a band", "peak ν x-avg", "peak ν band frame",
                       "width x-avg / band [σ]", "undulation amplitude [σ]", "wavelength [σ]", "centre y_c [σ]",
                       "drift", "diffusion"], rows))


def _score(r: dict) -> float:
    z = [r[f"rms_{k}"] / r[f"err_{k}"] for k in COMPARED if r.get(f"rms_{k}") is not None and r.get(f"err_{k}")]
    return math.sqrt(float(np.mean(np.square(z)))) if len(z) == len(COMPARED) else math.inf


def _steady_rows(res: Results, case: str, frame: str, errors: bool = False) -> list[dict]:
    """The steady rows of the agreement table in ``frame``; with ``errors``, also those without a solution."""
    rows = (res.case(case) or {}).get("agreement") or []
    return [r for r in rows if r.get("t") == "steady" and r.get("frame") == frame and (errors or "error" not in r)]


#: the order of the agreement bars, the same in every panel: method, then wall law, then closure
_METHODS = ("bvp", "hydro", "measured")
_WALLS = ("paper", "dem", "none")
_METHOD_COLOR = {"bvp": "C2", "hydro": "C0", "measured": "C7"}


def _row_key(r: dict) -> tuple:
    def index(seq, v):
        return seq.index(v) if v in seq else len(seq)

    return index(_METHODS, r["method"]), index(_WALLS, r["wall"]), index(CLOSURES, r["closure"]), r["closure"]


def agreement_bars(res: Results) -> tuple[list[tuple[str, str, str]], dict]:
    """The agreement figure's content: the (closure, wall, method) rows in their shared order (every row of the
    steady table of some panel), and per panel (case, frame) each row's score (:func:`_score`, [1]; inf when an
    error is missing; None for a row without a solution)."""
    panels = {(c, f): {(r["closure"], r["wall"], r["method"]): None if "error" in r else _score(r)
                       for r in _steady_rows(res, c, f, errors=True)}
              for c in res.cases for f in ("xavg", "band")}
    panels = {k: v for k, v in panels.items() if any(x is not None for x in v.values())}
    rows = sorted({key for v in panels.values() for key in v},
                  key=lambda k: _row_key({"closure": k[0], "wall": k[1], "method": k[2]}))
    return rows, panels


def plot_agreement(res: Results, ax=None):
    """Per case and frame: the bulk RMS difference over the DEM error (ν, θ, u_x combined) of every steady row,
    on one log axis (the band frame's scores reach 50), the rows in one order in every panel (:data:`_METHODS`,
    :data:`_WALLS`, the closures), each bar labelled with its value; a row without a solution is marked so."""
    rows, panels = agreement_bars(res)
    if not panels:
        return _empty("agreement: this study has no agreement table (Config.agreement)", ax)
    finite = [v for p in panels.values() for v in p.values() if v is not None and math.isfinite(v)]
    lo = 10.0 ** math.floor(math.log10(min([1.0, *finite])))
    hi = 2.5 * max([2.0, *finite])  # room for the value labels; one axis for every panel
    fig, axes, own = _panels(ax, len(panels), ncols=2,
                             figsize=(12.0, max(3.8, 0.16 * len(rows) + 1.6) * math.ceil(len(panels) / 2)))
    labels = [f"{c} · {w} · {m}" for c, w, m in rows]
    for a, ((case, frame), scores) in zip(axes, panels.items()):
        a.set_xscale("log")
        a.set_xlim(lo, hi)
        for i, key in enumerate(rows):
            v = scores.get(key)
            if v is None or not math.isfinite(v):  # written right of the dashed line
                a.text(2.3, i, "no solution" if v is None else "not judged (an error is missing)",
                       va="center", fontsize=5.5, color="0.4")
                continue
            a.barh(i, v - lo, left=lo, color=_METHOD_COLOR.get(key[2], "C7"))
            a.text(v * 1.08, i, f"{v:.3g}", va="center", fontsize=5.5)
        a.set_yticks(range(len(rows)), labels, fontsize=6)
        a.set_ylim(len(rows) - 0.5, -0.5)
        a.axvline(2.0, color="k", lw=0.8, ls="--")
        a.set_xlabel("RMS over ν, θ, u_x of (bulk RMS difference / DEM error) [1]")
        a.set_title(f"{case}, {'x-averaged' if frame == 'xavg' else 'band frame'}", fontsize=8)
    _title(fig, axes, own, "Which theory describes the steady DEM: closure · wall law · method (green bvp, fit-free; "
                           "blue hydro;\ngrey with the measured wall stresses); dashed: twice the DEM error")
    return fig


def agreement_table(res: Results) -> str:
    parts = []
    for case in res.cases:
        best = (res.case(case) or {}).get("best_fit_free") or {}
        lines = [f"**{case}**, best fit-free (bvp) per frame: " + "; ".join(
            f"{fr}: {b['closure']} closure with {b['wall']} walls (score {_num(b.get('score'), '.3g')})"
            for fr, b in best.items() if b) if best else f"**{case}**: no fit-free row"]
        rows = (res.case(case) or {}).get("agreement") or []
        if rows:
            lines.append(agreement_mod.table_markdown(rows, case).split("\n", 2)[2])
        parts.append("\n\n".join(lines))
    return "\n\n".join(parts) if parts else "*No agreement table in this study.*"


FIGURES = {
    "steadiness": plot_steadiness,
    "kymograph": plot_kymograph,
    "band_snapshot": plot_band_snapshot,
    "structure_factor": plot_structure_factor,
    "band_frame": plot_band_frame,
    "agreement": plot_agreement,
}
"""File name (without .png) -> function ``res -> Figure``."""

TABLES = {"steadiness": steadiness_table, "band_frame": band_table, "agreement": agreement_table}


def render_all(res: Results, out, dpi: int = 110) -> list:
    """Write every figure of :data:`FIGURES` as ``out/<name>.png``; returns the paths."""
    return render_figures(res, out, FIGURES, dpi)
