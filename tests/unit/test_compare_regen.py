"""analysis/study/compare_regen.py on two hand-made studies: every ratio's shift and the balances' columns."""

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "analysis" / "study"))
from compare_regen import compare, markdown  # noqa: E402


def _study(visc: float, err: float, pull: float, storage_pull: float | None) -> dict:
    mb = {"pxy_rms_over_err": storage_pull if storage_pull is not None else pull, "pyy_rms_over_err": 1.0}
    if storage_pull is not None:
        mb["pxy_steady_rms_over_err"] = pull
    return {"cases": {"rotational": {
        "seeds": [1, 2], "steady": {"t_steady_seeds": [100.0, 200.0]}, "momentum_balance": mb,
        "constitutive": {"enskog": {"viscosity": {"dense": {"mean": visc, "mean_err": err}, "wall": {"mean": 9.0}}}},
        "contact_pairs": {"regions": {"dense": {"identity": {"mean": 0.87, "mean_err": 0.06}}}}}}}


def test_every_ratio_before_and_after_with_its_shift_in_combined_errors():
    before, after = _study(1.30, 0.03, 3.7, None), _study(1.18, 0.04, 2.6, 0.1)
    res = compare(before, after)["cases"]["rotational"]
    (row,) = res["ratios"]  # the wall region is not one of the compared regions
    assert (row["closure"], row["quantity"], row["region"]) == ("enskog", "viscosity", "dense")
    assert math.isclose(row["shift"], (1.18 - 1.30) / math.hypot(0.03, 0.04))
    assert res["pairs"][0]["shift"] == 0.0
    b, a = res["balance"]["before"]["x-averaged"], res["balance"]["after"]["x-averaged"]
    assert b["pxy_rms_over_err"] == 3.7 and a["pxy_steady_rms_over_err"] == 2.6 and a["pxy_rms_over_err"] == 0.1
    assert "| x-averaged | 3.7 | 2.6 | 0.1 |" in markdown(compare(before, after))
