"""Benchmarks: table structure and the numbers that could be wrong (never wall-clock limits).

The tables that run many DEM or hydrodynamic cases (4–8 s each) and the runner are marked ``full``."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from repo_paths import BENCHMARKS

from bench import dem, hydro, report, stress

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")


# -- report -------------------------------------------------------------------------------
def test_table_writes_json_and_markdown_with_load(tmp_path):
    t = report.Table("demo", "A demo", [("a", "A", "d"), ("b", "B", ".2f"), ("c", "C", "")])
    t.add(a=1, b=0.5, c="x|y")
    t.add(a=2, b=float("nan"), c=None)
    t.close()
    d = t.to_dict()
    assert d["rows"][1]["b"] is None  # NaN is written as null: strict JSON
    assert len(d["load_before"]) == 3 and len(d["load_after"]) == 3
    md = t.markdown()
    assert "| 1 | 0.50 | x\\|y |" in md and "| 2 | nan | – |" in md and "load average" in md
    paths = report.write([t], tmp_path, report.machine(), "Demo")
    doc = json.loads(paths["json"].read_text())
    assert doc["tables"][0]["name"] == "demo" and doc["machine"]["cpus"] >= 1
    assert "lammps_version" in doc["machine"] and (tmp_path / "demo.json").exists()
    assert "# Demo" in paths["markdown"].read_text()


def test_pareto_front_and_plot(tmp_path):
    cost, err = [1, 2, 3, 4, 0.5], [5, 1, 2, 0.5, None]
    assert report.pareto_front(cost, err) == [0, 1, 3]
    p = report.pareto_plot(tmp_path / "p.png", "t", {"s": {"cost": cost[:4], "error": err[:4], "labels": list("abcd"),
                                                           "default": 1}})
    assert p.exists() and p.stat().st_size > 1000


# -- DEM ------------------------------------------------------------------------------------
@pytest.mark.full
def test_dem_stress_monitors_stop_with_message_and_keep_samples(tmp_path):
    t = dem.dem_stress_table(tmp_path, n=300, t_end=2.0)
    rows = {r["case"]: r for r in t.rows}
    shipped = rows["δt = 4e-4 (shipped), U = 1"]
    assert shipped["status"] == "finished" and shipped["samples_kept"] == 2.0 / 4e-4 / 100
    fast = [r for c, r in rows.items() if "U = 20" in c or "U = 100" in c]
    assert fast and all(r["status"] == "aborted" for r in fast)
    for r in fast:
        assert r["samples_kept"] > 0  # the samples taken before the stop are kept
        assert ("overlap of two disks" in r["message"] and "monitor.max_overlap" in r["message"]) or \
               "escaped the channel" in r["message"]
        assert "samples so far are kept" in r["message"]
    refused = [r for r in t.rows if r["status"] == "refused"]
    assert refused and "time.dt" in refused[0]["message"] and "contact duration" in refused[0]["message"]


@pytest.mark.full
def test_sampling_cost_table_structure(tmp_path):
    t = dem.sampling_cost_table(tmp_path, n=300, t_end=2.0)
    assert len(t.rows) == len(dem.SAMPLING_CASES)
    assert t.rows[0]["overhead"] == 0.0 and t.rows[0]["n_samples"] == 0
    steps = round(2.0 / 4e-4)
    for r in t.rows[2:]:
        assert r["n_samples"] == steps // r["sample_every"]  # the worker sampled exactly as asked
        assert math.isfinite(r["overhead"]) and r["steps_per_s"] > 0


@pytest.mark.full
def test_timestep_table_errors(tmp_path):
    t = dem.timestep_table(tmp_path, factors=(1, 4), n=300, t_end=6.0, t_warm=2.0, window=1.0, n_phase=2)
    ref, big = t.rows
    assert ref["shipped"] and not big["shipped"]
    assert ref["nu_rms"] == 0.0 and ref["theta_rms"] == 0.0  # the reference against itself
    assert big["nu_rms"] > 0 and big["nu_bar"] > 0
    assert abs(ref["e_error"]) < 2e-3 and abs(big["beta10_error"]) > abs(ref["beta10_error"])
    assert ref["steps_per_contact"] == pytest.approx(4 * big["steps_per_contact"])


def test_sampling_error_table():
    t = dem.sampling_error_table(n=300, t_end=6.0, t_warm=2.0, base_every=20, intervals=(20, 100), windows=(0.4, 1.0))
    assert {(r["every"], r["window"]) for r in t.rows} == {(20, 0.4), (20, 1.0), (100, 0.4), (100, 1.0)}
    for r in t.rows:
        assert r["frames"] == round(r["window"] / 4e-4 / r["every"]) and r["n_windows"] >= 2
        assert 0 < r["nu_err"] < 0.2 and np.isfinite(r["theta_err"])
    by = {(r["every"], r["window"]): r for r in t.rows}
    assert by[(20, 1.0)]["nu_err"] < by[(20, 0.4)]["nu_err"]  # longer windows average more


# -- hydrodynamics --------------------------------------------------------------------------
def test_restrict_and_errors():
    fine = np.arange(8.0)
    assert np.allclose(hydro.restrict(fine, 4), [0.5, 2.5, 4.5, 6.5])
    with pytest.raises(ValueError):
        hydro.restrict(fine, 3)
    a = {"nu": np.full(4, 0.1), "theta": np.full(4, 1.0)}
    b = {"nu": np.full(8, 0.12), "theta": np.full(8, 2.0)}
    assert hydro.field_errors(a, b) == pytest.approx((0.02, 0.5))


def test_hydro_error_shrinks_with_h():
    t = hydro.hydro_table(height=16.0, hs=(4.0, 2.0, 1.0), models=("full",), t_out=1.0, steady=False, variants={})
    rows = [r for r in t.rows if r["setting"].startswith("h =")]
    assert [r["h"] for r in rows] == [4.0, 2.0, 1.0]
    assert all(r["status"] == "ok" for r in rows), rows
    # θ carries the early transient (ν hardly moves from the uniform start by t = 1)
    err = [r["theta_err_t"] for r in rows]
    assert err[0] > err[1] > err[2] > 0
    assert rows[2]["nu_err_t"] < min(r["nu_err_t"] for r in rows[:2])
    from shearstudy.theory.hydro.solve import Settings

    assert all(r["default"] == (r["h"] == Settings().h) for r in rows)  # the package's default mesh is marked
    assert t.rows[-1]["status"] == "reference"


@pytest.mark.full
def test_hydro_stress_cases_report_outcomes_and_no_nan(tmp_path):
    base = stress.stress_specs((0.121,), (0.85,), height=16.0, h=4.0, extremes=False)[0]
    specs = [dict(base, id="cold", initial="cold"), dict(base, id="cluster", initial="cluster")]
    t = stress.stress_table(tmp_path, specs, cap_s=25.0)
    assert len(t.rows) == 2
    for r in t.rows:
        assert r["outcome"] in ("steady", "stopped", "cap"), r
        assert r["nan_in_output"] in (False, None), r  # None: nothing written yet
        if r["outcome"] == "steady":
            assert r["admissible"] and 0 < r["nu_max"] < 0.82 and r["theta_min"] > 0
        if r["outcome"] == "stopped":
            assert r["message"]
        if r["outcome"] == "cap":
            assert "still running after 25 s" in r["message"]
        if r.get("admissible") is not None:
            assert r["admissible"]  # every state the model wrote obeys its own guards
    summary = stress.stress_summary(t)
    assert summary["cases"] == 2 and summary["nan_in_output"] == 0 and summary["crash"] == 0


def test_initial_states_keep_the_mean():
    y = np.linspace(-15, 15, 61)[:-1] + 0.25
    c = stress.initial_state("cluster", y, 0.121, 30.0)
    assert c["nu"].max() == pytest.approx(0.95 * 0.82, rel=0.02) and c["nu"].mean() == pytest.approx(0.121)
    assert c["nu"].min() > 0
    cold = stress.initial_state("cold", y, 0.121, 30.0)
    assert cold["theta"].min() == 1e-6 and cold["theta"].max() == 1.0


# -- the runner -----------------------------------------------------------------------------
@pytest.mark.full
def test_bench_runner_prints_and_writes_tables(tmp_path):
    out = subprocess.run([sys.executable, str(BENCHMARKS / "run.py"), "--quick", "--only", "dem_stress", "steady", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "### DEM stress cases" in out.stdout and "### Steady solvers" in out.stdout
    doc = json.loads((tmp_path / "bench.json").read_text())
    assert [t["name"] for t in doc["tables"]] == ["dem_stress", "steady_solvers"]
    assert doc["machine"]["suite"] == "quick"
    assert not (tmp_path / "work").exists()
    assert "| δt = 4e-4 (shipped), U = 1 | finished |" in (tmp_path / "bench.md").read_text()
