"""The dem-calibrated agreement rows of the committed study (made by the study itself since it was regenerated;
``analysis/closure/predict.py`` makes the same rows from the committed data) are what ``agreement_rows`` computes
from the committed data: the measured-stress rows here (one steady quadrature per case, about a second), every
row (BVP and FiPy hydrodynamics) under ``-m full``."""

import importlib.util
import json
import math
from pathlib import Path

import pytest

from shearstudy.study import agreement

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "analysis" / "study" / "results.json"
CASES = ("nonrotational", "rotational")


def _predict():
    spec = importlib.util.spec_from_file_location("closure_predict", ROOT / "analysis" / "closure" / "predict.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _stored(case: str) -> list[dict]:
    rows = json.loads(RESULTS.read_text())["cases"][case]["agreement"]
    return [r for r in rows if r["closure"] == "dem-calibrated"]


def _same(computed: list[dict], stored: list[dict]) -> None:
    key = ("wall", "method", "t", "frame")
    assert [tuple(r[k] for k in key) for r in computed] == [tuple(r[k] for k in key) for r in stored]
    for c, s in zip(computed, stored):
        assert ("error" in c) == ("error" in s), (c, s)
        if "error" in c:
            assert c["error"] == s["error"]
            continue
        for k in agreement.FIELDS:
            for name in (f"rms_{k}", f"err_{k}"):
                assert s[name] is not None and math.isfinite(s[name])
                assert c[name] == pytest.approx(s[name], rel=1e-6, abs=1e-12), (c, name)


@pytest.mark.parametrize("case", CASES)
def test_measured_rows_equal_agreement_rows(case):
    """The measured-wall-stress rows (no wall law: ``walls = {}``) recomputed from the committed study's data."""
    x = _predict().inputs(case)
    rows = agreement.agreement_rows(case, x["e"], x["frames"], x["early"], x["measured"], {},
                                    closures=("dem-calibrated",), mu=x["mu"], log=lambda *_: None)
    stored = [r for r in _stored(case) if r["method"] == "measured"]
    assert len(stored) == 2  # both frames
    _same(rows, stored)


def test_the_study_made_its_dem_calibrated_rows():
    """Both cases carry dem-calibrated rows in both frames; any that were added afterwards are named in the
    provenance with the command that added them (``predict.py --into-study``)."""
    data = json.loads(RESULTS.read_text())
    for case in CASES:
        frames = {r["frame"] for r in _stored(case) if "error" not in r and r["method"] == "bvp"}
        assert frames == {"xavg", "band"}
    for entry in (data["provenance"].get("amendments") or []):
        if "dem-calibrated" in entry["what"]:
            assert "--into-study" in entry["command"]
            assert entry["rows_added"] == {c: len(_stored(c)) for c in CASES}


@pytest.mark.parametrize("case", CASES)
def test_best_fit_free_ranks_every_closure_as_the_study_does(case):
    """After the amendment the best fit-free row of each frame is agreement.best over all of the case's rows,
    dem-calibrated included (the study's own ranking, pipeline.py), and it is the lowest-scoring BVP row."""
    block = json.loads(RESULTS.read_text())["cases"][case]
    for frame, best in block["best_fit_free"].items():
        want = agreement.best(block["agreement"], "bvp", frame)
        assert {k: best[k] for k in ("closure", "wall", "frame")} == {k: want[k] for k in ("closure", "wall", "frame")}
        assert best["score"] == pytest.approx(want["score"], rel=1e-12)


@pytest.mark.full
@pytest.mark.parametrize("case", CASES)
def test_every_row_equals_agreement_rows(case):
    """Every dem-calibrated row (BVP with both wall laws, FiPy hydrodynamics to t = 60, 380 and its steady state)."""
    x = _predict().inputs(case)
    rows = agreement.agreement_rows(case, x["e"], x["frames"], x["early"], x["measured"], x["walls"],
                                    closures=("dem-calibrated",), mu=x["mu"], log=lambda *_: None)
    _same(rows, _stored(case))
