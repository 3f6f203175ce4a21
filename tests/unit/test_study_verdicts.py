"""Two studies' verdicts against each other (shearstudy.study.verdicts), on the committed study and copies of it."""

import copy
import json

from repo_paths import ANALYSIS

from shearstudy.study import verdicts

STUDY = json.loads((ANALYSIS / "study" / "results.json").read_text())


def test_a_study_matches_itself_on_every_steady_verdict_and_ratio():
    m = verdicts.match(STUDY, STUDY)
    assert m["verdicts_match"] and m["differing_verdicts"] == 0 and m["disagreeing_ratios"] == 0
    n_rows = sum(1 for c in STUDY["cases"].values() for r in c["agreement"] if r["t"] == "steady")
    assert len(m["agreement"]) == n_rows > 0 and m["ratios_judged"] > 0 and not m["only_in_one"]


def test_a_ratio_moved_by_three_errors_and_a_verdict_turned_are_each_found():
    other = copy.deepcopy(STUDY)
    stat = other["cases"]["rotational"]["constitutive"]["enskog"]["viscosity"]["dense"]
    stat["mean"] += 3 * (2 ** 0.5) * stat["mean_err"]  # 3 combined errors of two equal errors
    row = next(r for r in other["cases"]["nonrotational"]["agreement"] if r["t"] == "steady" and r["method"] == "bvp"
               and all(r.get(f"rms_{k}") is not None and r.get(f"err_{k}") for k in verdicts.FIELDS))
    key = (row["closure"], row["wall"], row["method"], row["frame"])
    was = verdicts.agreement_verdicts(STUDY["cases"]["nonrotational"])[key][0]
    for k in verdicts.FIELDS:  # within the factor everywhere if it disagreed, far beyond it if it agreed
        row[f"rms_{k}"] = (10.0 if was == "agrees" else 0.5) * row[f"err_{k}"]
    m = verdicts.match(STUDY, other)
    assert not m["verdicts_match"] and m["disagreeing_ratios"] == 1
    bad = [r for r in m["ratios"] if not r["agrees"] and r["pull"] is not None]
    assert [(r["case"], r["frame"], r["closure"], r["quantity"], r["region"]) for r in bad] == \
        [("rotational", "xavg", "enskog", "viscosity", "dense")]
    assert abs(bad[0]["pull"] + 3.0) < 1e-9
    turned = [r for r in m["agreement"] if not r["same"]]
    assert [(r["closure"], r["wall"], r["method"], r["frame"]) for r in turned] == [key]
    assert turned[0]["a"] == was and turned[0]["b"] == ("disagrees" if was == "agrees" else "agrees")
    assert "viscosity" in verdicts.markdown(m)


def test_the_steady_state_groups_are_compared_with_their_errors_and_a_moved_band_peak_is_found():
    m = verdicts.match(STUDY, STUDY)
    assert m["state_match"] and len(m["state"]) == len(verdicts.STATE) * len(STUDY["cases"])
    assert all(r["pull"] == 0.0 for r in m["state"])  # every group of the committed study has an error
    other = copy.deepcopy(STUDY)
    band = other["cases"]["rotational"]["band"]
    band["peak_nu_xavg"] += 2.5 * band["peak_nu_xavg_err"]  # 2.5 errors of one study, 2.5/√2 combined
    m = verdicts.match(other, STUDY)
    moved = [r for r in m["state"] if r["pull"] != 0.0]
    assert [(r["case"], r["group"]) for r in moved] == [("rotational", "peak ν, x-averaged")]
    assert abs(moved[0]["pull"] - 2.5 / 2 ** 0.5) < 1e-9 and moved[0]["agrees"] and m["state_match"]
    band["peak_nu_xavg"] += 2.5 * band["peak_nu_xavg_err"]
    m = verdicts.match(other, STUDY)
    assert not m["state_match"] and m["verdicts_match"]  # the state is judged beside the verdicts, not in them
    assert "peak ν, x-averaged" in verdicts.markdown(m)


def test_ratio_groups_take_each_measured_quantitys_median_pull_against_what_chance_gives():
    import math

    row = lambda q, pull: {"case": "c", "frame": "xavg", "quantity": q, "region": "dense", "pull": pull}  # noqa: E731
    g = verdicts.ratio_groups([row("p", 1.0), row("p", 5.0), row("p", 3.0), row("k", -0.5), row("k", None)])
    assert g["n_groups"] == 2 and g["beyond"] == 1  # p's median 3 is beyond two, k's -0.5 is not
    assert math.isclose(g["mean_pull2"], (9.0 + 0.25) / 2)
    assert math.isclose(g["by_chance"], 2 * 0.04550026389635842, rel_tol=1e-12)  # P(|z| > 2) of a normal
    q = 0.04550026389635842  # at least one of two groups beyond by chance: 1 - (1 - q)^2
    assert math.isclose(g["p_chance"], 1 - (1 - q) ** 2, rel_tol=1e-12)
    # an even number of closures: the median of the middle two
    assert math.isclose(verdicts.ratio_groups([row("p", 1.0), row("p", 2.0)])["mean_pull2"], 2.25)
    m = verdicts.match(STUDY, STUDY)
    assert m["ratio_groups"]["beyond"] == 0 and m["ratio_groups"]["mean_pull2"] == 0.0
    assert math.isclose(m["ratio_groups"]["p_chance"], 1.0)  # at least none: certain
    assert m["ratio_groups"]["n_groups"] * 6 >= m["ratios_judged"] > 0


def test_the_family_wise_bound_is_the_pull_the_largest_of_n_groups_exceeds_one_time_in_twenty():
    import math

    assert math.isclose(verdicts.family_wise_bound(1), 1.959963984540054, rel_tol=1e-12)  # the normal's 97.5 % point
    for n in (2, 65, 400):
        b = verdicts.family_wise_bound(n)
        inside = 1.0 - math.erfc(b / math.sqrt(2))  # P(|z| <= b) for one group
        assert math.isclose(inside**n, 1.0 - verdicts.ALPHA, rel_tol=1e-12)
    assert verdicts.family_wise_bound(0) is None


def test_verdicts_are_consistent_for_a_chance_sized_shift_and_not_for_a_large_one_or_a_turned_verdict():
    m = verdicts.match(STUDY, STUDY)
    assert m["verdicts_consistent"] and m["ratio_groups"]["consistent"]
    n = m["ratio_groups"]["n_groups"]
    bound = verdicts.family_wise_bound(n)
    assert 3.0 < bound < 4.5  # dozens of groups: three combined errors in one of them is chance
    for shift, consistent in ((3.0, True), (4.5, False)):
        other = copy.deepcopy(STUDY)
        for closure in other["cases"]["rotational"]["constitutive"].values():  # the group: every closure's ratio
            stat = closure["viscosity"]["dense"]
            stat["mean"] += shift * (2 ** 0.5) * stat["mean_err"]
        m = verdicts.match(STUDY, other)
        g = m["ratio_groups"]
        assert not m["verdicts_match"] and abs(g["largest_pull"] - shift) < 1e-9 and g["beyond"] == 1
        assert m["verdicts_consistent"] is consistent
    other = copy.deepcopy(STUDY)
    row = next(r for r in other["cases"]["nonrotational"]["agreement"] if r["t"] == "steady" and r["method"] == "bvp"
               and all(r.get(f"rms_{k}") is not None and r.get(f"err_{k}") for k in verdicts.FIELDS))
    key = (row["closure"], row["wall"], row["method"], row["frame"])
    was = verdicts.agreement_verdicts(STUDY["cases"]["nonrotational"])[key][0]
    for k in verdicts.FIELDS:
        row[f"rms_{k}"] = (10.0 if was == "agrees" else 0.5) * row[f"err_{k}"]
    m = verdicts.match(STUDY, other)
    assert m["ratio_groups"]["consistent"] and not m["verdicts_consistent"]  # one verdict turned is enough
