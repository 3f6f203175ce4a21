"""What the regenerated study changed: the balances and every constitutive ratio, before and after.

    python analysis/study/compare_regen.py --before OLD/results.json [--after analysis/study/results.json]

``--before`` is the committed study before it was regenerated (for this repository: ``git show
632ff2a:analysis/study/results.json > OLD/results.json``), ``--after`` the regenerated one.  Written to
``analysis/study/before_after.{json,md}``, with the command and package version:

* **the momentum balance**, per case and frame: the RMS pull of the slab stresses against the walls, P_xy and
  P_yy, as the earlier study tested it (the steady form, no storage term) and as the regenerated one does (with
  the storage term, docs/physics.md §8), and its steady form on the new data; the top against the bottom wall's τ;
* **the sag** (with ``--runs RUNS``, the regenerated study's run folders): 1 − |P_xy| over the central slabs
  (|y| < 5σ) divided by the walls' |τ|, x-averaged over each seed's steady window as the study takes it
  (``shearstudy.study.local``), of the slab stress alone and of the whole momentum flux with the storage term
  (F + S, docs/physics.md §8): how much of the sag the state still moving x-momentum explains;
* **every constitutive ratio** (measured over each closure's, per quantity and region, both frames) as mean ±
  its error before and after, with the shift in combined errors;
* **pairs at contact** (dense and core regions): g over Eq. (24), R₂ and the identity g_eff/(g(σ⁺)R₂).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from shearstudy import results

HERE = Path(__file__).resolve().parent
REGIONS = ("all", "dense", "dilute")
PAIR_KEYS = ("g_over_eq24", "R2", "identity")


def _f(x):
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _shift(a, ea, b, eb):
    if None in (a, b):
        return None
    comb = math.hypot(ea or 0.0, eb or 0.0)
    return (b - a) / comb if comb > 0 else None


def balance(case: dict) -> dict:
    """The momentum-balance numbers of one case, x-averaged and in the band frame."""
    out = {}
    for frame, mb in (("x-averaged", case.get("momentum_balance") or {}),
                      ("band", (case.get("band_frame") or {}).get("momentum_balance") or {})):
        out[frame] = {k: _f(mb.get(k)) for k in ("pxy_rms_over_err", "pyy_rms_over_err", "pxy_steady_rms_over_err",
                                                  "pyy_steady_rms_over_err", "pxy_storage_rms", "pyy_storage_rms",
                                                  "walls_z", "walls_steady_z", "tau_top", "tau_top_err", "tau_bot",
                                                  "tau_bot_err")}
    return out


def ratios(case: dict) -> dict:
    """(frame, closure, quantity, region) -> (mean, error) of every constitutive ratio of one case."""
    out = {}
    for frame, table in (("x-averaged", case.get("constitutive") or {}),
                         ("band", (case.get("band_frame") or {}).get("constitutive") or {})):
        for closure, qs in table.items():
            for q, regions in (qs or {}).items():
                for region in REGIONS:
                    r = (regions or {}).get(region) or {}
                    if _f(r.get("mean")) is not None:
                        out[(frame, closure, q, region)] = (_f(r["mean"]), _f(r.get("mean_err")))
    return out


def pairs(case: dict) -> dict:
    out = {}
    for region, block in ((case.get("contact_pairs") or {}).get("regions") or {}).items():
        for k in PAIR_KEYS:
            r = (block or {}).get(k) or {}
            if _f(r.get("mean")) is not None:
                out[(region, k)] = (_f(r["mean"]), _f(r.get("mean_err")))
    return out


CENTRE = 5.0  # σ: the central slabs the sag is read over


def sag(runs: Path, cases) -> dict:
    """Per case: the centre's sag of the slab stress and of the whole flux F + S (module docstring)."""
    import numpy as np

    from shearstudy.study import local, steadystate
    from shearstudy.study import measurements as dem
    from shearstudy.study.pipeline import case_folders

    out = {}
    for case in cases:
        found = dem.load_runs(case_folders(runs, case))
        steady = steadystate.case_steadiness(found)
        mb = local.momentum_balance([local.steady_run(r, s.t_from, s.t_end, label=case)
                                     for r, s in zip(found, steady.seeds)])
        centre = np.abs(mb.y) < CENTRE
        tau = abs(mb.tau_wall)
        row = {"tau_wall": mb.tau_wall, "tau_wall_err": mb.tau_wall_err, "centre_sigma": CENTRE,
               "stress": float(1.0 - np.nanmean(np.abs(mb.Pxy[centre])) / tau)}
        if mb.Fxy is not None and mb.Sxy is not None:
            row["flux_with_storage"] = float(1.0 - np.nanmean(np.abs((mb.Fxy + mb.Sxy)[centre])) / tau)
        out[case] = row
    return out


def compare(before: dict, after: dict) -> dict:
    res = {"cases": {}}
    for case in sorted(set(before["cases"]) & set(after["cases"])):
        b, a = before["cases"][case], after["cases"][case]
        rb, ra = ratios(b), ratios(a)
        rows = [{"frame": k[0], "closure": k[1], "quantity": k[2], "region": k[3], "before": rb[k][0],
                 "before_err": rb[k][1], "after": ra[k][0], "after_err": ra[k][1],
                 "shift": _shift(*rb[k], *ra[k])} for k in sorted(set(rb) & set(ra))]
        pb, pa = pairs(b), pairs(a)
        prow = [{"region": k[0], "what": k[1], "before": pb[k][0], "before_err": pb[k][1], "after": pa[k][0],
                 "after_err": pa[k][1], "shift": _shift(*pb[k], *pa[k])} for k in sorted(set(pb) & set(pa))]
        res["cases"][case] = {"seeds": {"before": b.get("seeds"), "after": a.get("seeds")},
                              "t_steady_seeds": {"before": (b.get("steady") or {}).get("t_steady_seeds"),
                                                 "after": (a.get("steady") or {}).get("t_steady_seeds")},
                              "balance": {"before": balance(b), "after": balance(a)}, "ratios": rows, "pairs": prow}
    return res


def _num(v, e=None) -> str:
    if v is None:
        return "—"
    return f"{v:.3g} ± {e:.2g}" if e is not None else f"{v:.3g}"


def markdown(res: dict) -> str:
    lines = ["# The regenerated study against the one before it (made by compare_regen.py)", ""]
    for case, c in res["cases"].items():
        lines += [f"## {case}", "", f"Seeds' onsets t_steady: before {c['t_steady_seeds']['before']}, after "
                  f"{c['t_steady_seeds']['after']}.", "",
                  "| frame | P_xy pull, before (steady form) | after, steady form | after, with storage | P_yy pull, "
                  "before | after, steady form | after, with storage | walls z (after) |", "|---|---|---|---|---|---|---|---|"]
        for frame in ("x-averaged", "band"):
            b, a = c["balance"]["before"][frame], c["balance"]["after"][frame]
            lines.append(f"| {frame} | {_num(b['pxy_rms_over_err'])} | {_num(a['pxy_steady_rms_over_err'])} | "
                         f"{_num(a['pxy_rms_over_err'])} | {_num(b['pyy_rms_over_err'])} | "
                         f"{_num(a['pyy_steady_rms_over_err'])} | {_num(a['pyy_rms_over_err'])} | {_num(a['walls_z'])} |")
        if "sag" in c:
            g = c["sag"]
            lines += ["", f"Sag at the centre (|y| < {g['centre_sigma']:g}σ, x-averaged, after): the slab stress "
                      f"{g['stress']:.1%} below the walls' |τ| = {abs(g['tau_wall']):.3g} ± {g['tau_wall_err']:.2g}; "
                      f"the whole flux with the storage term {g.get('flux_with_storage', float('nan')):.1%}."]
        lines += ["", "| frame | closure | quantity | region | before | after | shift (combined errors) |",
                  "|---|---|---|---|---|---|---|"]
        lines += [f"| {r['frame']} | {r['closure']} | {r['quantity']} | {r['region']} | {_num(r['before'], r['before_err'])} "
                  f"| {_num(r['after'], r['after_err'])} | {_num(r['shift'])} |" for r in c["ratios"]]
        lines += ["", "| pairs at contact, region | quantity | before | after | shift |", "|---|---|---|---|---|"]
        lines += [f"| {r['region']} | {r['what']} | {_num(r['before'], r['before_err'])} | {_num(r['after'], r['after_err'])} "
                  f"| {_num(r['shift'])} |" for r in c["pairs"]]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/study/compare_regen.py")
    ap.add_argument("--before", required=True, type=Path, help="results.json of the study before regeneration")
    ap.add_argument("--after", type=Path, default=HERE / "results.json")
    ap.add_argument("--out", type=Path, default=HERE)
    ap.add_argument("--runs", type=Path, default=None, help="the regenerated study's run folders, for the sag")
    a = ap.parse_args(argv)
    res = compare(json.loads(a.before.read_text()), json.loads(a.after.read_text()))
    if a.runs is not None:
        for case, row in sag(a.runs, list(res["cases"])).items():
            res["cases"][case]["sag"] = row
    res["made_by"] = results.made_by("analysis/study/compare_regen.py", argv)
    print(results.write(a.out / "before_after", res, markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
