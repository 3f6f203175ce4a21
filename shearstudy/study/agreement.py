"""The agreement table: which continuum theory reproduces this DEM, measured on the steady state it describes.

Rows: closure (:data:`shearstudy.theory.kinetic.CLOSURES`) × wall law — the paper's fitted φ = 0.20, Φ = 0.24
(``paper``) or the φ, Φ measured at the DEM's own walls (``dem``, :func:`shearstudy.study.local.wall_laws`).
Methods (columns):

* ``bvp``: the steady Johnson–Jackson boundary-value problem (nothing fitted: p and τ solved for);
* ``measured``: the steady quadrature with the wall stresses the DEM measured (independent of the wall law,
  so it is listed once per closure with ``wall = "none"``);
* ``hydro``: the FiPy model from the polynomial fit of the DEM at t = 20, at t = 60 and 380, and on to its
  own steady state (``t = "steady"``).

Entries: the bulk RMS of ν, θ and u_x against the DEM (slabs with |y| ≤ Δ/2 − 5σ, :func:`compare.agreement`),
with the RMS DEM error beside each, for the x-averaged (``xavg``) and the band-frame (``band``) steady profile;
the t = 60, 380 hydro rows against the x-averaged DEM profiles at those times.  Row names are those
``results.json`` carries under ``cases[case]["agreement"]``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from shearstudy.errors import NoSteadyProfile, ShearstudyError
from shearstudy.profiles import Profiles
from shearstudy.study import compare
from shearstudy.theory import kinetic, steady
from shearstudy.theory.closure_names import friction_params

FIELDS = ("nu", "theta", "ux")


def _row(closure, wall, method, t, frame, agree: dict | None, error: str | None = None) -> dict:
    row = {"closure": closure, "wall": wall, "method": method, "t": t, "frame": frame}
    for k in FIELDS:
        a = (agree or {}).get(k) or {}
        row[f"rms_{k}"] = compare.finite(a.get("rms"))
        row[f"err_{k}"] = compare.finite(a.get("err_rms"))
    if error:
        row["error"] = error[:300]
    return row


def _against(frames: dict, prof: Profiles) -> dict:
    return {name: compare.agreement(dem, prof, names=FIELDS) for name, dem in frames.items() if dem is not None}


def agreement_rows(case: str, e: float, frames: dict, early: dict, measured: dict, walls: dict,
                   closures=kinetic.CLOSURES, mu: float = 0.0, hydro_h: float = 1.0, log=print,
                   jobs: int = 1) -> list[dict]:
    """Every row of the table for one case (module docstring), closure by closure in the order of ``closures``.

    ``frames``: ``{"xavg": Profiles, "band": Profiles | None}`` steady DEM profiles on the channel;
    ``early``: ``{20.0: Profiles, 60.0: ..., 380.0: ...}`` x-averaged DEM at the hydro's times;
    ``measured``: ``{"tau", "p"}`` wall stresses; ``walls``: ``{"paper": (φ, Φ), "dem": (φ, Φ)}``.
    ``jobs`` > 1 solves that many closures at once, each in a process of its own (the solves are pure Python,
    so threads would not run them side by side); the rows are the same, in the same order.
    """
    args = (e, frames, early, measured, walls, mu, hydro_h)
    if jobs <= 1 or len(closures) <= 1:
        rows = []
        for closure in closures:
            got, seconds = closure_rows(closure, *args)
            log(f"  {case}: agreement with the {closure} closure ({seconds:.0f} s)")
            rows += got
        return rows
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawned, not forked: the study runs DEM threads beside its analysis, and a fork copies their locks
    with ProcessPoolExecutor(max_workers=min(jobs, len(closures)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {c: pool.submit(closure_rows, c, *args) for c in closures}
        rows = []
        for closure in closures:
            got, seconds = futures[closure].result()
            log(f"  {case}: agreement with the {closure} closure ({seconds:.0f} s)")
            rows += got
    return rows


def closure_rows(closure: str, e: float, frames: dict, early: dict, measured: dict, walls: dict, mu: float,
                 hydro_h: float) -> tuple[list[dict], float]:
    """The rows of one closure (:func:`agreement_rows`) and the seconds they took."""
    xavg = frames["xavg"]
    nubar = xavg.mean_nu(0)
    height = float(xavg.y_edges[-1] - xavg.y_edges[0])
    h = float(xavg.h[0])
    rows = []
    params = friction_params(mu).get(closure)
    t0 = time.perf_counter()
    try:
        st = steady.solve_steady(e, measured["tau"], measured["p"], nubar, height, closure=closure,
                                 closure_params=params)
        for frame, a in _against(frames, st.to_profiles(h)).items():
            rows.append(_row(closure, "none", "measured", "steady", frame, a))
    except (NoSteadyProfile, ShearstudyError, ValueError) as exc:
        rows += [_row(closure, "none", "measured", "steady", f, None, str(exc)) for f in frames if frames[f]]
    for wall, (phi, Phi) in walls.items():
        if not (np.isfinite(phi) and np.isfinite(Phi) and phi > 0 and Phi >= 0):
            continue
        try:
            st = steady.solve_jj(e, phi, Phi, nubar, height, closure=closure, closure_params=params)
            for frame, a in _against(frames, st.to_profiles(h)).items():
                rows.append(_row(closure, wall, "bvp", "steady", frame, a))
        except (NoSteadyProfile, ShearstudyError, ValueError, FloatingPointError) as exc:
            rows += [_row(closure, wall, "bvp", "steady", f, None, str(exc)) for f in frames if frames[f]]
        hy = compare.hydro_from_dem(early[min(early)], e, "full", sorted(early), t0=min(early), phi=phi,
                                    Phi=Phi, h=hydro_h, closure=closure, closure_params=params, steady=True)
        hp = hy.get("profiles")
        for t in sorted(early):
            if t <= min(early):
                continue
            if hp is None:
                rows.append(_row(closure, wall, "hydro", t, "xavg", None, hy.get("error") or "no output"))
                continue
            i = hp.window_index(t)
            ok = abs(hp.t_end[i] - t) < 1e-6
            rows.append(_row(closure, wall, "hydro", t, "xavg",
                             compare.agreement(early[t], hp, i, names=FIELDS) if ok else None,
                             None if ok else (hy.get("error") or f"no hydro output at t = {t:g}")))
        labels = hy.get("labels") or []
        if hp is not None and "steady" in labels:
            i = labels.index("steady")
            for frame, dem in frames.items():
                if dem is not None:
                    rows.append(_row(closure, wall, "hydro", "steady", frame,
                                     compare.agreement(dem, hp, i, names=FIELDS)))
        else:
            rows += [_row(closure, wall, "hydro", "steady", f, None, hy.get("error") or "no steady state")
                     for f in frames if frames[f]]
    return rows, time.perf_counter() - t0


def best(rows: list[dict], method: str = "bvp", frame: str = "xavg") -> dict | None:
    """The fit-free row with the smallest combined bulk RMS in units of the DEM error (ν, θ, u_x)."""
    def score(r):
        z = [r[f"rms_{k}"] / r[f"err_{k}"] for k in FIELDS
             if r.get(f"rms_{k}") is not None and r.get(f"err_{k}")]
        return math.sqrt(np.mean(np.square(z))) if len(z) == len(FIELDS) else math.inf

    cand = [r for r in rows if r["method"] == method and r["frame"] == frame and "error" not in r]
    if not cand:
        return None
    r = min(cand, key=score)
    return {**r, "score": compare.finite(score(r))}


def table_markdown(rows: list[dict], case: str) -> str:
    lines = ["| closure | wall | method | t | frame | ν RMS [err] | θ RMS [err] | u_x RMS [err] |",
             "|---|---|---|---|---|---|---|---|"]

    def cell(r, k):
        v, e = r.get(f"rms_{k}"), r.get(f"err_{k}")
        if v is None:
            return "—"
        return f"{v:.3g}" + (f" [{e:.2g}]" if e is not None else "")

    for r in rows:
        t = r["t"] if isinstance(r["t"], str) else f"{r['t']:g}"
        body = " | ".join(cell(r, k) for k in FIELDS) if "error" not in r else f"no solution: {r['error'][:60]} | | "
        lines.append(f"| {r['closure']} | {r['wall']} | {r['method']} | {t} | {r['frame']} | {body} |")
    return f"### {case}\n\n" + "\n".join(lines)
