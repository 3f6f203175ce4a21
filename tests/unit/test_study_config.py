"""The study's plan: what ``shearstudy study`` would run, for the literal scenes and for ``--preset fast``."""

import json
from pathlib import Path

import pytest
from repo_paths import REPO

from shearstudy import paper, scene as scene_mod
from shearstudy.study import pipeline

TIMESTEP = REPO / "analysis" / "benchmarks" / "full" / "dem" / "timestep_steady.json"


def _plan(preset: str):
    cfg = pipeline.config(False, preset)
    return cfg, pipeline.dem_plan(cfg, Path("runs"), Path("usweep"))


@pytest.mark.parametrize("preset", ["", "fast", "full"])
def test_every_case_samples_at_its_design_interval_and_stops_at_the_steady_state(preset):
    _, plan = _plan(preset)
    for scene, folder in plan:
        if folder.name.startswith("usweep"):
            continue
        interval = pipeline.FAST_SAMPLE_TIME if preset == "fast" else pipeline.SAMPLE_TIME
        assert scene.measure.sample_every * scene.time.dt == pytest.approx(interval, rel=1e-9)
        assert scene.time.stop == "steady" and scene.measure.stress and scene.measure.band
        assert scene.particles.n == 5000


def test_the_fast_preset_runs_at_the_time_step_the_benchmark_chose():
    chosen = json.loads(TIMESTEP.read_text())["chosen_dt"]
    _, plan = _plan("fast")
    for scene, folder in plan:
        case = folder.name.rsplit("-seed", 1)[0]
        if case in chosen:
            assert scene.time.dt == pytest.approx(chosen[case], rel=1e-12)
            assert scene_mod.shipped(f"paper-{case}-fast").time.dt == pytest.approx(chosen[case], rel=1e-12)


def test_the_fast_plan_averages_the_same_steady_time_per_case_as_the_design_says():
    cfg, plan = _plan("fast")
    per_case = {}
    for scene, folder in plan:
        if "-seed" in folder.name:
            case = folder.name.rsplit("-seed", 1)[0]
            per_case[case] = per_case.get(case, 0.0) + scene.time.average
    assert per_case == {c: pytest.approx(pipeline.FAST_AVERAGE) for c in paper.CASES}
    # the U sweep of the preset is the short constant-U check: no stop at steady, no costly measurements
    usweep = [s for s, f in plan if f.name.startswith("usweep")]
    assert usweep and all(s.time.stop == "end" and not s.measure.stress for s in usweep)


def test_the_warm_fast_plan_spreads_the_same_steady_time_over_four_seeds_each_from_its_own_configuration():
    cfg = pipeline.config(False, "fast", None, "states")
    seeds = [(s, f) for s, f in pipeline.dem_plan(cfg, Path("runs"), Path("usweep")) if "-seed" in f.name]
    for case in paper.CASES:
        mine = [s for s, f in seeds if f.name.rsplit("-seed", 1)[0] == case]
        assert len(mine) == pipeline.FAST_SEEDS_WARM
        assert sum(s.time.average for s in mine) == pytest.approx(pipeline.FAST_AVERAGE)
        assert sorted(s.initial.state for s in mine) == [f"paper-{case}-seed{k}" for k in
                                                         range(1, pipeline.FAST_SEEDS_WARM + 1)]
        for s in mine:  # a whole number of windows and of criterion blocks
            assert (s.time.average / s.measure.window) % 1 == 0 and (s.time.average / s.time.steady_block) % 1 == 0


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_an_ensemble_of_n_seeds_averages_each_seed_for_the_ensemble_time(n):
    # every plan must be valid scenes (time.average a whole number of windows): --seeds 3 once planned 2000/3
    cfg = pipeline.config(False, "fast", n)
    plan = pipeline.dem_plan(cfg, Path("runs"), Path("usweep"))
    seeds = [(s, f) for s, f in plan if "-seed" in f.name]
    assert len(seeds) == 2 * n
    for scene, folder in seeds:
        assert scene.time.average == pytest.approx(pipeline.ENSEMBLE_AVERAGE)
        assert scene.time.seed == int(folder.name.rsplit("seed", 1)[1])


def test_the_full_preset_is_four_seeds_per_case_at_the_literal_time_step_each_averaging_the_ensemble_time():
    _, plan = _plan("full")
    seeds = [(s, f) for s, f in plan if "-seed" in f.name]
    assert sorted(f.name for _, f in seeds) == sorted(f"{c}-seed{k}" for c in paper.CASES
                                                      for k in range(1, pipeline.FULL_SEEDS + 1))
    for scene, folder in seeds:
        assert scene.time.dt == scene_mod.shipped(f"paper-{folder.name.rsplit('-seed', 1)[0]}").time.dt
        assert scene.time.average == pytest.approx(pipeline.ENSEMBLE_AVERAGE)
        assert scene.time.seed == int(folder.name.rsplit("seed", 1)[1])


def test_the_literal_plan_keeps_four_seeds_of_the_literal_scenes():
    _, plan = _plan("")
    seeds = [f.name for _, f in plan if "-seed" in f.name]
    assert len(seeds) == 8
    assert all(s.time.dt == paper.DT for s, f in plan)


def test_a_study_killed_before_its_results_can_be_run_again_into_its_folder(tmp_path):
    """A study writes its start marker before anything else, so a SIGKILLed one leaves a folder it accepts."""
    from shearstudy.errors import ShearstudyError

    killed = tmp_path / "killed"
    for sub in ("profiles", "figures"):
        (killed / sub).mkdir(parents=True)
    (killed / pipeline.STARTED).write_text("{}\n")
    assert pipeline._prepare_out(killed) is False  # accepted, and not removed on a later failure
    stranger = tmp_path / "stranger"
    (stranger / "profiles").mkdir(parents=True)
    with pytest.raises(ShearstudyError, match="holds no study"):
        pipeline._prepare_out(stranger)


def test_a_study_analyses_its_own_finished_seeds_of_a_shared_runs_folder(tmp_path):
    # a runs folder shared with a larger ensemble: seeds 1, 2 finished, 3 interrupted, 4 still running, 10
    # finished; a study of 2 seeds analyses 1 and 2; one that runs no DEM analyses every finished seed
    for seed, status in ((1, "finished"), (2, "finished"), (3, "interrupted"), (10, "finished")):
        (tmp_path / f"rotational-seed{seed}").mkdir()
        (tmp_path / f"rotational-seed{seed}" / "summary.json").write_text(json.dumps({"status": status}))
    (tmp_path / "rotational-seed4").mkdir()
    (tmp_path / "rotational-seed4" / "timeseries.csv").write_text("t\n0\n")
    lines = []
    got = pipeline.case_folders(tmp_path, "rotational", (1, 2), lines.append)
    assert [p.name for p in got] == ["rotational-seed1", "rotational-seed2"] and not lines
    got = pipeline.case_folders(tmp_path, "rotational", (1, 2, 3, 4), lines.append)
    assert [p.name for p in got] == ["rotational-seed1", "rotational-seed2"]
    assert "rotational-seed3 (interrupted)" in lines[0] and "rotational-seed4 (running)" in lines[0]
    got = pipeline.case_folders(tmp_path, "rotational", None, lines.append)
    assert [p.name for p in got] == ["rotational-seed1", "rotational-seed2", "rotational-seed10"]


def test_a_warm_study_needs_a_preset_and_a_shipped_configuration_for_every_seed(monkeypatch):
    from shearstudy import states
    from shearstudy.errors import ShearstudyError

    with pytest.raises(ShearstudyError, match="--warm states: applies to a --preset study"):
        pipeline.config(False, "", warm="states")
    with pytest.raises(ShearstudyError, match="--warm 'tepid': must be one of none, states"):
        pipeline.config(False, "fast", warm="tepid")
    monkeypatch.setattr(states, "SHIPPED_STATES", ("paper-rotational-seed1", "paper-nonrotational-seed1"))
    with pytest.raises(ShearstudyError, match="no shipped steady configuration paper-rotational-seed2, .*"
                                              "paper-nonrotational-seed4 "):
        pipeline.config(False, "fast", warm="states")  # the warm design runs four seeds of each case
    cfg = pipeline.config(False, "fast", 1, warm="states")
    for case in paper.CASES:  # each seed starts from its own case's configuration of the same number
        assert cfg.overrides_of(case, 1)["initial.state"] == f"paper-{case}-seed1"
        assert "initial.state" not in cfg.overrides_of(case)  # what every seed of the case shares: no start
    assert "initial.state" not in pipeline.config(False, "fast", 1).overrides_of("rotational", 1)


def test_a_run_folder_that_started_otherwise_is_never_reused(tmp_path):
    from shearstudy.errors import ShearstudyError

    cold = scene_mod.shipped("quick")
    folder = tmp_path / "rotational-seed1"
    folder.mkdir()
    (folder / "scene.toml").write_text(cold.to_toml())
    pipeline._same_start(cold, folder)  # the same start: fine
    warm = cold.with_values({"initial.profile": "paper-rotational"})
    with pytest.raises(ShearstudyError, match=r"started otherwise than this study plans \(initial.profile: "
                                              r"planned 'paper-rotational', ran ''\)"):
        pipeline._same_start(warm, folder)
