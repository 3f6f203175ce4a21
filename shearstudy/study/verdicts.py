"""Do two studies say the same?  One study's steady verdicts and constitutive ratios against another's.

For issue-style questions such as "does the cheap study reach the committed study's conclusions": given two
``results.json`` (:func:`match`),

* **agreement verdicts**: every steady row of each case's agreement table (closure × wall law × method × frame;
  the rows at the transient times t = 60, 380 are left out, since a warm start has no transient) judged by the
  figures' rule (:func:`shearstudy.study.figures.judge`: "agrees" when every field's bulk RMS is within
  ``AGREE_FACTOR`` DEM errors), in both studies; the two must give the same verdict;
* **constitutive ratios**: every measured/closure ratio of ``cases[case].constitutive`` (x-averaged) and of
  ``cases[case].band_frame.constitutive`` (band frame), per closure, quantity and region, as mean ± its error in
  both studies; the two must agree within ``n_sigma`` combined errors;
* **the best fit-free closure** of each frame (``best_fit_free``), reported beside them;
* **the steady state itself** (:data:`STATE`): the energy ratio, the band's peak ν in both frames, its undulation
  amplitude and the wall stresses, each as mean ± error in both studies and their pull.

``verdicts_match`` is True when every verdict is the same and every ratio agrees; ``state_match`` when every state
group agrees within ``n_sigma`` combined errors.  Ratios or rows present in one study only are listed, not judged.

The ratios come in groups: each closure's ratio of one measured quantity in one region and frame shares its
numerator.  :func:`ratio_groups` takes each group's median pull and says how many groups lie beyond ``n_sigma``
against how many would by chance alone if both studies measured one state with Gaussian errors
(n_groups · erfc(n_sigma/√2): with 64 groups at two errors, about 3, so that "every ratio agrees" fails by chance
in about 19 of 20 comparisons of one state with itself), and the mean squared pull (1 for such a pair).

``verdicts_consistent`` asks the question that survives that: could one state measured twice give these
verdicts and ratios?  It is True when every verdict is the same, the largest group pull lies within the
family-wise bound (the pull one of ``n_groups`` independent Gaussian groups exceeds by chance with probability
``ALPHA`` in all: Šidák, |z| > Φ⁻¹(1 − [1 − (1 − ALPHA)^(1/n)]/2), 3.4 for 65 groups), and as many groups beyond
``n_sigma`` as were found come by chance with probability at least ``ALPHA``.  ``verdicts_match`` stays the
stricter rule, every ratio within ``n_sigma``.
"""

from __future__ import annotations

import math
import statistics

#: the chance at which two measurements of one state are called inconsistent (family-wise, module docstring)
ALPHA = 0.05
FIELDS = ("nu", "theta", "ux")
#: the steady-state groups compared: name -> (results.json block of a case, key of its mean; the error is key_err)
STATE = {"energy ratio": ("steady", "energy_ratio"), "peak ν, x-averaged": ("band", "peak_nu_xavg"),
         "peak ν, band frame": ("band", "peak_nu_band"), "undulation amplitude [σ]": ("band", "amplitude"),
         "wall shear stress τ": ("stress", "tau"), "wall pressure p": ("stress", "p")}


def _finite(x) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def agreement_verdicts(case: dict) -> dict:
    """(closure, wall, method, frame) -> (verdict, reason) for every steady row of one case's agreement table."""
    from shearstudy.study.figures import judge

    out = {}
    for r in case.get("agreement") or []:
        if r.get("t") != "steady":
            continue
        key = (r["closure"], r["wall"], r["method"], r["frame"])
        if r.get("error"):
            out[key] = judge(None, failure=str(r["error"])[:80])
            continue
        a = {k: {"rms": r.get(f"rms_{k}"), "err_rms": r.get(f"err_{k}")} for k in FIELDS if r.get(f"rms_{k}") is not None}
        out[key] = judge(a or None)
    return out


def ratios(case: dict) -> dict:
    """(frame, closure, quantity, region) -> (mean, error) of every constitutive ratio of one case."""
    out = {}
    for frame, block in (("xavg", case.get("constitutive")), ("band", (case.get("band_frame") or {}).get("constitutive"))):
        for closure, quantities in (block or {}).items():
            for quantity, regions in (quantities or {}).items():
                for region, stat in (regions or {}).items():
                    if isinstance(stat, dict):
                        out[(frame, closure, quantity, region)] = (_finite(stat.get("mean")), _finite(stat.get("mean_err")))
    return out


def state(case: dict) -> dict:
    """name -> (mean, error) of every :data:`STATE` group of one case (None where the study has none)."""
    return {name: (_finite((case.get(block) or {}).get(key)), _finite((case.get(block) or {}).get(key + "_err")))
            for name, (block, key) in STATE.items()}


def _pull(ma, ea, mb, eb):
    comb = math.hypot(ea or 0.0, eb or 0.0)
    return (ma - mb) / comb if None not in (ma, mb) and comb > 0 else None


def ratio_groups(ratio_rows: list, n_sigma: float = 2.0) -> dict:
    """The judged ratios grouped by measured quantity (case, frame, quantity, region; the closures share it):
    ``n_groups``, ``beyond`` (groups whose median pull exceeds ``n_sigma``), ``by_chance`` (the number expected
    beyond for one state measured twice with Gaussian errors), ``p_chance`` (the binomial probability of at least
    ``beyond`` such groups by chance, groups taken as independent) and ``mean_pull2`` (module docstring)."""
    groups: dict = {}
    for r in ratio_rows:
        if r["pull"] is not None:
            groups.setdefault((r["case"], r["frame"], r["quantity"], r["region"]), []).append(r["pull"])
    med = [statistics.median(v) for v in groups.values()]
    n = len(med)
    q = math.erfc(n_sigma / math.sqrt(2))  # P(|z| > n_sigma) for one group
    k = sum(abs(x) > n_sigma for x in med)
    # P(at least k of n groups beyond n_sigma by chance): binomial, the groups taken as independent
    p_chance = sum(math.comb(n, j) * q**j * (1 - q) ** (n - j) for j in range(k, n + 1))
    largest = max((abs(x) for x in med), default=None)
    bound = family_wise_bound(n)
    return {"n_groups": n, "beyond": k, "by_chance": n * q, "p_chance": p_chance,
            "mean_pull2": sum(x * x for x in med) / n if n else None,
            "largest_pull": largest, "family_wise_bound": bound,
            "consistent": bool(n) and largest <= bound and p_chance >= ALPHA}


def family_wise_bound(n_groups: int, alpha: float = ALPHA) -> float | None:
    """The |pull| that the largest of ``n_groups`` independent standard-normal pulls exceeds with probability
    ``alpha`` (Šidák: each group's two-sided tail 1 − (1 − alpha)^(1/n); 1.96 for one group)."""
    if n_groups < 1:
        return None
    tail = -math.expm1(math.log1p(-alpha) / n_groups)  # 1 - (1 - alpha)^(1/n), without cancellation
    return statistics.NormalDist().inv_cdf(1.0 - tail / 2.0)


def match(a: dict, b: dict, n_sigma: float = 2.0) -> dict:
    """Compare the studies ``a`` and ``b`` (their ``results.json`` as dicts; module docstring)."""
    rows, ratio_rows, state_rows, only = [], [], [], []
    for case in sorted(set(a.get("cases", {})) & set(b.get("cases", {}))):
        ca, cb = a["cases"][case], b["cases"][case]
        va, vb = agreement_verdicts(ca), agreement_verdicts(cb)
        for key in sorted(set(va) | set(vb), key=str):
            if key not in va or key not in vb:
                only.append({"case": case, "what": "agreement", "key": list(key), "in": "a" if key in va else "b"})
                continue
            rows.append({"case": case, "closure": key[0], "wall": key[1], "method": key[2], "frame": key[3],
                         "a": va[key][0], "b": vb[key][0], "same": va[key][0] == vb[key][0]})
        ra, rb = ratios(ca), ratios(cb)
        for key in sorted(set(ra) | set(rb), key=str):
            if key not in ra or key not in rb:
                only.append({"case": case, "what": "ratio", "key": list(key), "in": "a" if key in ra else "b"})
                continue
            (ma, ea), (mb, eb) = ra[key], rb[key]
            pull = _pull(ma, ea, mb, eb)
            ratio_rows.append({"case": case, "frame": key[0], "closure": key[1], "quantity": key[2],
                               "region": key[3], "a": ma, "a_err": ea, "b": mb, "b_err": eb, "pull": pull,
                               "agrees": pull is not None and abs(pull) <= n_sigma})
        sa, sb = state(ca), state(cb)
        for name in STATE:
            (ma, ea), (mb, eb) = sa[name], sb[name]
            pull = _pull(ma, ea, mb, eb)
            state_rows.append({"case": case, "group": name, "a": ma, "a_err": ea, "b": mb, "b_err": eb, "pull": pull,
                               "agrees": pull is not None and abs(pull) <= n_sigma})
    best = {case: {frame: [((a["cases"][case].get("best_fit_free") or {}).get(frame) or {}).get("closure"),
                           ((b["cases"][case].get("best_fit_free") or {}).get(frame) or {}).get("closure")]
                   for frame in ("xavg", "band")}
            for case in sorted(set(a.get("cases", {})) & set(b.get("cases", {})))}
    judged = [r for r in ratio_rows if r["pull"] is not None]
    states = [r for r in state_rows if r["pull"] is not None]
    groups = ratio_groups(ratio_rows, n_sigma)
    return {"agreement": rows, "ratios": ratio_rows, "state": state_rows, "best_fit_free": best, "only_in_one": only,
            "state_match": bool(states) and all(r["agrees"] for r in states),
            "n_sigma": n_sigma,
            "verdicts_match": bool(rows or judged) and all(r["same"] for r in rows) and all(r["agrees"] for r in judged),
            "differing_verdicts": sum(not r["same"] for r in rows),
            "verdicts_consistent": bool(rows or judged) and all(r["same"] for r in rows)
            and (groups["consistent"] if judged else True),
            "disagreeing_ratios": sum(not r["agrees"] for r in judged), "ratios_judged": len(judged),
            "ratio_groups": groups}


def markdown(m: dict, a_name: str = "a", b_name: str = "b") -> str:
    """The comparison as tables: differing verdicts and disagreeing ratios first, then counts."""
    lines = [f"verdicts_match: **{str(m['verdicts_match']).lower()}** ({len(m['agreement'])} steady agreement "
             f"verdicts, {m['differing_verdicts']} differ; {m['ratios_judged']} constitutive ratios, "
             f"{m['disagreeing_ratios']} beyond {m['n_sigma']:g} combined errors)", ""]
    g = m.get("ratio_groups")
    if g and g["n_groups"]:
        lines += [f"The ratios form {g['n_groups']} groups of one measured quantity (the closures share it): "
                  f"{g['beyond']} groups' median pull lies beyond {m['n_sigma']:g}, against {g['by_chance']:.1f} "
                  f"expected by chance for one state measured twice (probability of at least as many by chance "
                  f"{g['p_chance']:.2g}); mean squared pull {g['mean_pull2']:.2f} (1 for such a pair).", "",
                  f"verdicts_consistent: **{str(m.get('verdicts_consistent')).lower()}** (every verdict the same; the "
                  f"largest group pull {g['largest_pull']:.2f} against the family-wise bound "
                  f"{g['family_wise_bound']:.2f} that one of {g['n_groups']} groups of one state exceeds with "
                  f"probability {ALPHA:g}; the count beyond {m['n_sigma']:g} at chance {g['p_chance']:.2g}, "
                  f"consistent above {ALPHA:g})", ""]
    lines += [f"| case | closure | wall | method | frame | {a_name} | {b_name} |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r['case']} | {r['closure']} | {r['wall']} | {r['method']} | {r['frame']} | {r['a']} | {r['b']} |"
              for r in m["agreement"] if not r["same"]] or ["| (every verdict the same) | | | | | | |"]
    lines += ["", f"| case | frame | closure | quantity | region | {a_name} | {b_name} | pull |", "|---|---|---|---|---|---|---|---|"]
    fmt = lambda v, e: "—" if v is None else f"{v:.3g} ± {e:.2g}" if e is not None else f"{v:.3g}"  # noqa: E731
    lines += [f"| {r['case']} | {r['frame']} | {r['closure']} | {r['quantity']} | {r['region']} | {fmt(r['a'], r['a_err'])} "
              f"| {fmt(r['b'], r['b_err'])} | {r['pull']:+.1f} |" for r in m["ratios"] if r["pull"] is not None and not r["agrees"]] \
        or ["| (every ratio within the combined errors) | | | | | | | |"]
    lines += ["", f"The steady state (state_match: **{str(m.get('state_match')).lower()}**)", "",
              f"| case | group | {a_name} | {b_name} | pull |", "|---|---|---|---|---|"]
    lines += [f"| {r['case']} | {r['group']} | {fmt(r['a'], r['a_err'])} | {fmt(r['b'], r['b_err'])} | "
              + ("—" if r["pull"] is None else f"{r['pull']:+.1f}") + " |" for r in m.get("state", [])]
    lines += ["", "Best fit-free closure (" + a_name + " / " + b_name + "): " + "; ".join(
        f"{c} {f} {v[0]} / {v[1]}" for c, d in m["best_fit_free"].items() for f, v in d.items())]
    return "\n".join(lines) + "\n"
