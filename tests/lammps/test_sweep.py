"""Sweeps on tiny scenes, and the clustering order parameters on profiles of known shape."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from repo_paths import ANALYSIS

from shearstudy import scene as scene_mod
from shearstudy.errors import SceneError, ShearstudyError
from shearstudy.dem.order import order_parameters, smoothed
from shearstudy.profiles import Profiles
from shearstudy.dem.sweep import parse_vary, points, run_sweep, summarize
from shearstudy.runfolder import Claimed, RunFolder

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")

TINY = {"name": "tiny", "particles": {"n": 60}, "box": {"height": 10.0, "nubar": 0.1},
        "time": {"t_end": 4.0}, "measure": {"window": 2.0}}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    base = scene_mod.from_dict(TINY)
    vary = parse_vary(["walls.spacing=1.0,1.4", "initial.theta=2"])  # a one-valued key is a parameter too
    results = run_sweep(base, vary, seeds=2, out=out, jobs=2, progress=False)
    return base, vary, out, results


def test_sweep_runs_every_point_in_its_hashed_folder(sweep):
    base, vary, out, results = sweep
    assert len(results) == 4 and all(r["status"] == "finished" and not r["skipped"] for r in results)
    pts = points(base, vary, 2)
    assert len({p.key for p in pts}) == 4
    for p, r in zip(pts, results):
        folder = out / p.key
        sp = json.loads((folder / "statepoint.json").read_text())
        assert sp["seed"] == p.seed and sp["overrides"] == p.overrides
        got = scene_mod.load(folder / "scene.toml")
        assert got.walls.spacing == p.overrides["walls.spacing"] and got.time.seed == p.seed
        assert r["run_dir"] == str(folder)


def test_sweep_summary_groups_over_seeds(sweep):
    _, _, out, _ = sweep
    table = summarize(out)
    assert table["params"] == ["walls.spacing", "initial.theta"]
    assert len(table["points"]) == 4 and len(table["groups"]) == 2
    for g in table["groups"]:
        assert g["n_seeds"] == 2
        members = [r for r in table["points"]
                   if r["walls.spacing"] == g["walls.spacing"] and r["initial.theta"] == g["initial.theta"]]
        a, b = (m["nu_peak"] for m in members)
        assert g["nu_peak"] == pytest.approx((a + b) / 2)
        assert g["nu_peak_sem"] == pytest.approx(abs(a - b) / 2)  # s.e. of two values: |a − b|/2
        assert g["wall_s"] > 0


def test_rerun_skips_finished_points(sweep):
    base, vary, out, _ = sweep
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    again = run_sweep(base, vary, seeds=2, out=out, jobs=2, progress=False)
    assert all(r["skipped"] for r in again)
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == stamps


def test_bad_sweeps_are_refused_before_anything_runs(tmp_path):
    base = scene_mod.from_dict(TINY)
    with pytest.raises(ShearstudyError, match="SECTION.KEY=V1,V2"):
        parse_vary(["spacing=1,2"])
    with pytest.raises(SceneError, match="walls.spacing = 3.0: the gap between wall disks"):
        run_sweep(base, parse_vary(["walls.spacing=1.0,3.0"]), seeds=1, out=tmp_path / "s", progress=False)
    assert not list((tmp_path).glob("s/*/summary.json"))


def _profile(nu_rows, height=40.0):
    nu_rows = np.atleast_2d(nu_rows)
    edges = np.linspace(-height / 2, height / 2, nu_rows.shape[1] + 1)
    n = nu_rows.shape[0]
    z = np.zeros_like(nu_rows)
    return Profiles(y_edges=edges, t_start=np.arange(n) * 10.0, t_end=np.arange(1, n + 1) * 10.0,
                    nu=nu_rows, ux=z, uy=z, theta=z + 1)


def test_order_parameters_of_a_known_cluster():
    """A central top-hat cluster: peak, centre band, width and the time it reaches the target."""
    y = np.linspace(-19.5, 19.5, 40)
    base = 0.1
    rows = []
    for amp in (0.0, 0.2, 0.5):
        nu = np.full(40, base)
        nu[np.abs(y) < 4] += amp  # 8 slabs wide
        rows.append(nu)
    op = order_parameters(_profile(rows), nubar=0.1, smooth=1.0, band=5.0, factor=1.5, nu_target=0.3)
    assert op["nu_peak"] == pytest.approx([0.1, 0.3, 0.6])
    assert abs(op["y_peak"][-1]) < 4
    assert op["nu_centre"] == pytest.approx([0.1, 0.1 + 0.2 * 8 / 10, 0.1 + 0.5 * 8 / 10])
    assert op["cluster_width"] == pytest.approx([0.0, 8.0, 8.0])
    assert op["t_reach"] == 30.0  # centre band 0.26 at t = 20, 0.5 at t = 30


def test_smoothing_preserves_a_constant_and_averages_a_spike():
    assert np.allclose(smoothed(np.full(11, 0.2), 1.0, 5.0), 0.2)
    spike = np.zeros(11)
    spike[5] = 1.0
    assert smoothed(spike, 1.0, 5.0)[5] == pytest.approx(0.2)
    # a channel narrower than the smoothing width: one value per slab, the middle one the channel mean
    narrow = smoothed(np.array([0.1, 0.4, 0.1]), 1.0, 5.0)
    assert narrow.shape == (3,) and narrow[1] == pytest.approx(0.2) and np.allclose(narrow[[0, 2]], 0.25)


def test_zipped_keys_vary_together_as_one_axis():
    base = scene_mod.from_dict(TINY)
    pts = points(base, parse_vary(["initial.theta=0.5,2"]), 2,
                 zipped=parse_vary(["walls.diameter=0.5,1.5", "walls.spacing=0.5,1.5"], flag="--zip"))
    assert len(pts) == 2 * 2 * 2 and len({p.key for p in pts}) == 8
    for p in pts:  # touching wall disks at both diameters, crossed with both temperatures
        assert p.scene.walls.diameter == p.scene.walls.spacing == p.overrides["walls.diameter"]
    assert {(p.overrides["walls.diameter"], p.overrides["initial.theta"]) for p in pts} == \
        {(0.5, 0.5), (0.5, 2), (1.5, 0.5), (1.5, 2)}
    with pytest.raises(ShearstudyError, match="equal numbers of values"):
        points(base, {}, 1, zipped={"walls.diameter": [0.5, 1.5], "walls.spacing": [0.5]})


# -- a seed is a scene value like any other (time.seed given with --vary/--zip) ----------------------------
def test_a_varied_seed_is_validated_written_hashed_and_run(tmp_path):
    base = scene_mod.from_dict(TINY)
    results = run_sweep(base, parse_vary(["time.seed=2,3"]), None, tmp_path, jobs=2, progress=False)
    assert [r["status"] for r in results] == ["finished", "finished"] and not any(r["skipped"] for r in results)
    folders = sorted({r["run_dir"] for r in results})
    assert len(folders) == 2  # two seeds, two folders
    first = {}
    for folder in map(Path, folders):
        seed = scene_mod.load(folder / "scene.toml").time.seed
        assert json.loads((folder / "statepoint.json").read_text())["seed"] == seed
        deck = (folder / "deck.lmp").read_text()
        assert f"random 60 {seed} inner" in deck
        assert any(line.startswith("velocity") and f" {seed} dist gaussian" in line for line in deck.splitlines())
        first[seed] = RunFolder(folder).timeseries()["E"][0]
    assert sorted(first) == [2, 3] and first[2] != first[3]  # different seeds, different first samples


def test_seed_values_are_refused_as_the_scene_refuses_them():
    base = scene_mod.from_dict(TINY)
    for bad, why in (("1.5", "whole number"), ("0", "allowed range is \\[1, 2147483647\\]"), ("nan", "whole number"),
                     ("true", "whole number"), ("'2'", "whole number")):
        with pytest.raises(SceneError, match=f"time.seed = .*{why}"):
            points(base, parse_vary([f"time.seed={bad}"]))
    with pytest.raises(ShearstudyError, match="--seeds 2 and time.seed"):
        points(base, parse_vary(["time.seed=2,3"]), 2)
    with pytest.raises(SceneError, match="gives the same scene"):
        points(base, parse_vary(["time.seed=2,2.0"]))
    with pytest.raises(ShearstudyError, match="--seeds = 0: allowed range"):
        points(base, {}, 0)


def test_seeds_count_up_from_the_scenes_own_seed():
    base = scene_mod.from_dict({**TINY, "time": {**TINY["time"], "seed": 7}})
    assert [p.seed for p in points(base, {}, 3)] == [7, 8, 9]
    assert [p.seed for p in points(scene_mod.from_dict(TINY), {}, 2)] == [1, 2]  # the committed sweeps' seeds
    assert [p.seed for p in points(base, {})] == [7]


@pytest.mark.full  # the array line, run task by task (about 4 s); the Slurm test runs it on a scheduler
def test_the_cluster_array_line_gives_one_point_per_task(tmp_path):
    """analysis/benchmarks/CLUSTER.md's array line (the `exec` of ensemble.sbatch), run for three task IDs at once
    into one folder; tests/e2e/test_slurm.py runs it under a real Slurm."""
    text = (ANALYSIS / "benchmarks" / "CLUSTER.md").read_text()
    lines = [ln.strip().removeprefix("exec ") for ln in text.splitlines()]
    line = next(ln for ln in lines if "SLURM_ARRAY_TASK_ID" in ln and ln.startswith(".venv/bin/shearstudy sweep"))
    scene_file = tmp_path / "tiny.toml"
    scene_file.write_text(scene_mod.to_toml(TINY))
    words = line.split()
    assert words[:3] == [".venv/bin/shearstudy", "sweep", "inputs/paper-rotational.toml"]
    out = tmp_path / "ensemble"
    args = [SHEARSTUDY, "sweep", str(scene_file), *[w for w in words[3:] if w != "runs/ensemble"]]
    args[args.index("--out") + 1:args.index("--out") + 1] = [str(out)]
    procs = [subprocess.Popen([a.replace("$SLURM_ARRAY_TASK_ID", str(task)) for a in args], text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for task in (1, 2, 3)]
    for p in procs:
        stdout, stderr = p.communicate(timeout=300)
        assert p.returncode == 0, stderr[-2000:]
        assert "None" not in stdout and "1 points: 1 run" in stdout
    table = summarize(out)
    assert sorted(r["seed"] for r in table["points"]) == [1, 2, 3]
    assert all(r["status"] == "finished" for r in table["points"])
    manifest = json.loads((out / "sweep.json").read_text())
    assert sorted(manifest["points"]) == sorted(r["hash"] for r in table["points"])  # every task's point recorded
    summary = subprocess.run([SHEARSTUDY, "sweep-summary", str(out), "--json"], capture_output=True, text=True)
    assert summary.returncode == 0 and sorted(r["seed"] for r in json.loads(summary.stdout)["points"]) == [1, 2, 3]
    groups = json.loads(summary.stdout)["groups"]
    assert len(groups) == 1 and groups[0]["n_seeds"] == 3  # one ensemble, averaged over the tasks' seeds
    # and the gathering line CLUSTER.md gives after the array (`shearstudy sweep-summary runs/ensemble`)
    gather = re.search(r"`shearstudy (sweep-summary)\s+runs/ensemble`", (ANALYSIS / "benchmarks" / "CLUSTER.md").read_text())
    table_text = subprocess.run([SHEARSTUDY, gather.group(1), str(out)], capture_output=True, text=True, timeout=120)
    assert table_text.returncode == 0, table_text.stderr[-1500:]
    header, *rows = table_text.stdout.splitlines()
    col = header.split().index("n_seeds")
    assert sum(int(r.split()[col]) for r in rows) == 3  # every task's run counted once


def test_a_claim_not_yet_named_is_reported_plainly(tmp_path):
    folder = RunFolder(tmp_path / "point")
    (folder.path / ".claim").mkdir(parents=True)  # another process made the claim, has not written claim.json
    with pytest.raises(Claimed) as exc:
        with folder.claim():
            pass
    assert "None" not in str(exc.value) and "claimed by another process" in str(exc.value)


@pytest.mark.full  # six tiny runs in two waves (about 12 s); parents() is checked by hand in test_sweep_warm.py
def test_a_warm_sweep_continues_each_point_from_its_nearest_finished_one(tmp_path):
    """--warm neighbour on a tiny wall-speed sweep: the middle point runs cold, its two neighbours start from its
    last frame (same N and channel); on a ν̄ sweep, whose channels differ in length, from its profile."""
    from shearstudy.dem.sweep_warm import parents, run_warm_sweep

    base = scene_mod.from_dict({**TINY, "measure": {"window": 2.0, "snapshots": "2"}})
    vary = parse_vary(["walls.U=0.8,1.0,1.2"])
    results = run_warm_sweep(base, vary, None, tmp_path / "u", jobs=2, progress=False)
    assert [r["status"] for r in results] == ["finished"] * 3
    pts = points(base, vary)
    assert parents(pts) == [1, None, 1]
    root = tmp_path / "u" / pts[1].key
    for i in (0, 2):
        sp = json.loads((tmp_path / "u" / pts[i].key / "statepoint.json").read_text())
        assert sp["warm_from"] == pts[1].key
        ran = RunFolder(tmp_path / "u" / pts[i].key).scene()
        assert ran.initial.state == str(root) and ran.walls.U == pts[i].scene.walls.U
        # the child's disks start where the parent's last frame has them
        text = (tmp_path / "u" / pts[i].key / "initial.data").read_text().split("Atoms # sphere")[1]
        rows = [r.split() for r in text.split("Velocities")[0].strip().splitlines()]
        xy = np.array([[float(r[4]), float(r[5])] for r in rows])
        frame = np.load(root / "snapshots.npz")
        assert np.allclose(xy[:, 0], frame["x"][-1] % ran.length) and np.array_equal(xy[:, 1], frame["y"][-1])
    assert "warm_from" not in json.loads((root / "statepoint.json").read_text())
    assert RunFolder(root).scene().initial.state == ""
    # a sweep whose points have other channels continues from the profile instead
    nu = run_warm_sweep(scene_mod.from_dict(TINY), parse_vary(["box.nubar=0.09,0.1,0.11"]), None, tmp_path / "nu",
                        jobs=2, progress=False)
    assert [r["status"] for r in nu] == ["finished"] * 3
    pts = points(scene_mod.from_dict(TINY), parse_vary(["box.nubar=0.09,0.1,0.11"]))
    for i in (0, 2):
        ran = RunFolder(tmp_path / "nu" / pts[i].key).scene()
        assert ran.initial.profile == str(tmp_path / "nu" / pts[1].key) and ran.initial.state == ""
