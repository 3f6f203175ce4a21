"""The cluster recipe on a real Slurm: ``analysis/benchmarks/ensemble.sbatch``, byte for byte, as a job array.

A single-node Slurm (Debian's slurm-wlm with munge, installed with apt-get when missing, started as root in a
temporary folder by :mod:`slurm_local`) runs the script for three seeds of a tiny scene sharing one sweep folder.
The script is submitted from a stand-in checkout: ``.venv/bin/shearstudy`` is this test's own shearstudy and
``inputs/paper-rotational.toml`` the tiny scene.  One task's time limit is cut to Slurm's minimum once it has
checkpointed; the script's own ``--signal=B:TERM@120`` then stops it (within one time-limit check of slurmctld,
every 30 s), and resubmitting the whole array skips the two finished points and resumes that one from its
checkpoint.  The test checks that every point ran once, that no sample was lost or taken twice, and that
``shearstudy sweep-summary`` gathers the three seeds.

The scene's length is set from the machine's measured speed so that one task runs about RUN_S seconds: long
enough that the stop always comes before the end.  Skipped where there is no root or (with Slurm missing) no
apt-get.
"""

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import slurm_local
from repo_paths import BENCHMARKS

from shearstudy import scene as scene_mod
from shearstudy.dem.sampling import read_timeseries
from shearstudy.dem.sweep import points
from shearstudy.profiles import Profiles
from shearstudy.runfolder import RunFolder

SCRIPT = BENCHMARKS / "ensemble.sbatch"
SHEARSTUDY = Path(sys.executable).parent / "shearstudy"
SEEDS = (1, 2, 3)
KILLED = 2
#: wall seconds one uninterrupted task should take (the stop comes at most ~35 s in)
RUN_S = 75.0


def _script_commands() -> list[str]:
    """The script less its comment lines (the shebang and the #SBATCH directives stay)."""
    return [ln for ln in SCRIPT.read_text().splitlines()
            if ln.strip() and not (ln.startswith("#") and not ln.startswith(("#!", "#SBATCH")))]


def test_cluster_md_shows_the_array_script_as_it_is():
    text = (BENCHMARKS / "CLUSTER.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)```", text, re.S)
    shown = next(b for b in blocks if "#SBATCH --array" in b and "SLURM_ARRAY_TASK_ID" in b)
    assert shown.strip().splitlines() == _script_commands()
    assert "analysis/benchmarks/ensemble.sbatch" in text


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    why = slurm_local.unavailable()
    if why and os.environ.get("CI"):  # CI runs as root with apt: a Slurm it cannot have is a break, not a skip
        pytest.fail(f"no local Slurm in CI: {why}")
    if why:
        pytest.skip(f"no local Slurm: {why}")
    try:
        slurm_local.install()
    except RuntimeError as exc:
        pytest.fail(f"installing Slurm failed: {exc}")
    cluster = slurm_local.LocalSlurm(tmp_path_factory.mktemp("slurm"))
    try:
        cluster.start()
        yield cluster
    finally:
        cluster.stop()


def _tiny(window: float) -> dict:
    """60 disks in a channel of height 10 at nubar 0.1: 100 windows, a checkpoint every 5."""
    return {"name": "tiny-ensemble", "particles": {"n": 60}, "box": {"height": 10.0, "nubar": 0.1},
            "time": {"t_end": 100 * window, "checkpoint": 5 * window}, "measure": {"window": window}}


def _window_for(tmp_path: Path) -> float:
    """The window length (a whole number) that makes one task take about RUN_S s here, from a short run."""
    probe = scene_mod.from_dict({**_tiny(2.0), "name": "probe", "time": {"t_end": 20.0}})
    path = tmp_path / "probe.toml"
    path.write_text(probe.to_toml())
    p = subprocess.run([str(SHEARSTUDY), "run", str(path), "--out", str(tmp_path / "probe"), "--no-progress"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    speed = json.loads((tmp_path / "probe" / "summary.json").read_text())["steps_per_s"] * probe.time.dt
    return float(max(1, round(speed * RUN_S / 100)))


def _out(project: Path, job: str, task: int) -> str:
    return (project / f"slurm-{job}_{task}.out").read_text(errors="replace")


def _wait_for_checkpoints(folder: RunFolder, slurm, project: Path, job: str, n: int = 2, timeout: float = 180):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if len(folder.restarts()) >= n:
            return
        if not slurm.jobs_left(f"{job}_{KILLED}") and time.time() - t0 > 10:
            break
        time.sleep(0.5)
    raise AssertionError(f"task {KILLED} wrote no {n} checkpoints in {timeout:g} s; "
                         f"its log:\n{_out(project, job, KILLED)[-2000:]}")


@pytest.mark.slurm
def test_an_array_task_stopped_at_its_time_limit_resumes_when_the_array_is_resubmitted(slurm, tmp_path):
    window = _window_for(tmp_path)
    base = scene_mod.from_dict(_tiny(window))
    project = tmp_path / "checkout"  # what the script expects in its submit folder
    (project / ".venv" / "bin").mkdir(parents=True)
    (project / ".venv" / "bin" / "shearstudy").symlink_to(SHEARSTUDY)
    (project / "inputs").mkdir()
    (project / "inputs" / "paper-rotational.toml").write_text(base.to_toml())
    sweep = project / "runs" / "ensemble"
    key = {s: points(base, {"time.seed": [s]})[0].key for s in SEEDS}
    folder = {s: RunFolder(sweep / key[s]) for s in SEEDS}
    S, dt = base.measure.sample_every, base.time.dt
    n_steps = base.n_steps

    # -- the array, one task of which meets a time limit cut to the minimum after it has checkpointed --------
    job = slurm.sbatch(SCRIPT, "--array=1-3", cwd=project)
    _wait_for_checkpoints(folder[KILLED], slurm, project, job)
    slurm.run("scontrol", "update", f"JobId={job}_{KILLED}", "TimeLimit=1")
    slurm.wait(job, timeout=900)

    killed = slurm.job(f"{job}_{KILLED}")
    log = _out(project, job, KILLED)
    stopped = folder[KILLED].summary()
    assert stopped["status"] == "interrupted", (stopped, log[-2000:])
    assert stopped["steps"] < n_steps, "the task ended before its time limit came: raise RUN_S"
    assert "SIGTERM received" in stopped["reason"], stopped["reason"]  # passed on by the sweep: Slurm's B:TERM
    assert killed["ExitCode"] == "143:0" and killed["JobState"] in ("FAILED", "TIMEOUT"), killed
    assert "sweep interrupted: 1 point(s) stopped" in log
    assert f"continue with: shearstudy run --resume runs/ensemble/{key[KILLED]}" in log
    assert not (folder[KILLED].path / ".claim").exists()  # released: a rerun on any node may take the point
    checkpoint = max(folder[KILLED].restarts())
    assert 0 < checkpoint < stopped["steps"]
    before = folder[KILLED].series_file.read_text().splitlines()
    for s in SEEDS:
        if s != KILLED:
            assert slurm.job(f"{job}_{s}")["JobState"] == "COMPLETED"
            assert "1 points: 1 run, 0 already finished" in _out(project, job, s)
            assert folder[s].summary()["status"] == "finished"
    finished_first = {s: folder[s].summary_file.read_bytes() for s in SEEDS if s != KILLED}

    # -- the same array again: the finished points are skipped, the stopped one resumes -----------------------
    again = slurm.sbatch(SCRIPT, "--array=1-3", cwd=project)
    slurm.wait(again, timeout=900)
    for s in SEEDS:
        task = slurm.job(f"{again}_{s}")
        assert task["JobState"] == "COMPLETED" and task["ExitCode"] == "0:0", (task, _out(project, again, s))
        said = "1 points: 1 run, 0 already finished" if s == KILLED else "1 points: 0 run, 1 already finished"
        assert said in _out(project, again, s)
        if s != KILLED:
            assert folder[s].summary_file.read_bytes() == finished_first[s]  # not run again

    resumed = folder[KILLED].summary()
    assert resumed["status"] == "finished" and resumed["steps"] == n_steps
    assert resumed["resumed"] is True and resumed["resumed_from_step"] == checkpoint
    lammps_log = folder[KILLED].file("log.lammps").read_text()
    assert re.search(rf"^read_restart\s+\S*/{key[KILLED]}/restart\.{checkpoint}$", lammps_log, re.M)  # appended

    # every point once, in its own folder, each sample once: the time column of an unbroken run
    assert sorted(p.name for p in sweep.iterdir() if p.is_dir()) == sorted(key.values())
    assert sorted(json.loads((sweep / "sweep.json").read_text())["points"]) == sorted(key.values())
    expected_t = np.arange(1, n_steps // S + 1) * S * dt
    for s in SEEDS:
        ts = read_timeseries(folder[s].path)
        assert np.array_equal(ts["step"], np.arange(1, n_steps // S + 1) * S), f"seed {s}: samples lost or repeated"
        np.testing.assert_allclose(ts["t"], expected_t, rtol=0, atol=1e-9)
        prof = Profiles.load(folder[s].profiles_file)
        np.testing.assert_allclose(prof.t_end, np.arange(1, 101) * window, atol=1e-9)  # every window once
    after = folder[KILLED].series_file.read_text().splitlines()
    kept = [ln for ln in before[1:] if int(ln.split(",")[0]) <= checkpoint]
    assert after[0] == before[0] and after[1:len(kept) + 1] == kept  # the samples up to the checkpoint, untouched
    assert len({folder[s].summary()["E_final"] for s in SEEDS}) == 3  # three seeds, three trajectories

    table = subprocess.run([str(SHEARSTUDY), "sweep-summary", str(sweep), "--json"], capture_output=True, text=True,
                           timeout=120)
    assert table.returncode == 0, table.stderr
    table = json.loads(table.stdout)
    assert sorted(p["seed"] for p in table["points"]) == list(SEEDS)
    assert all(p["status"] == "finished" for p in table["points"])
    assert len(table["groups"]) == 1 and table["groups"][0]["n_seeds"] == 3
