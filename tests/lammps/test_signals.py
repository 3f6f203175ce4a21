"""What a user does to a run: Ctrl-C, kill -TERM, killing the parent, two sweeps over the same points."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.run import check_out_folder, resume_run
from shearstudy.dem.sampling import read_timeseries
from shearstudy.errors import ShearstudyError
from shearstudy.runfolder import RunFolder

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")


def _scene_file(tmp_path, t_end=20.0):
    """The quick scene to t = 20 with checkpoints every 2: the signals below arrive from t ≈ 2 on, with most of
    the run (about a second of LAMMPS on an idle core) still to go."""
    s = scene_mod.shipped("quick").with_values({"time.t_end": t_end, "time.checkpoint": 2.0, "measure.window": 1.0})
    path = tmp_path / "long.toml"
    path.write_text(s.to_toml())
    return path


def _worker_pids(run_dir) -> list[int]:
    out = subprocess.run(["pgrep", "-f", f"shearstudy.dem.worker {run_dir}"], capture_output=True, text=True)
    return [int(x) for x in out.stdout.split()]


def _wait_for_samples(run_dir, n=3, timeout=60):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if RunFolder(run_dir).restarts():
            ts = run_dir / "timeseries.csv"
            if ts.exists() and len(ts.read_text().splitlines()) > n:
                return
        time.sleep(0.2)
    raise AssertionError("the run did not start sampling")


def _check_rows(run_dir, scene):
    ts = read_timeseries(run_dir)
    steps = ts["step"]
    S = scene.measure.sample_every
    assert list(steps) == list(range(S, int(steps[-1]) + 1, S))  # none lost, none twice


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130),
                                       pytest.param(signal.SIGTERM, 143, marks=pytest.mark.full)])  # the same path, a second signal
def test_a_signal_to_the_run_stops_every_worker_keeps_samples_and_resumes(tmp_path, sig, code):
    scene_path = _scene_file(tmp_path)
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([SHEARSTUDY, "run", str(scene_path), "--out", str(run_dir), "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_samples(run_dir)
    proc.send_signal(sig)
    t0 = time.time()
    out, err = proc.communicate(timeout=30)
    while _worker_pids(run_dir) and time.time() - t0 < 5:
        time.sleep(0.1)
    assert not _worker_pids(run_dir), "the worker outlived the signal by 5 s"
    assert proc.returncode == code, err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"shearstudy run --resume {run_dir}" in lines[0]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and signal.Signals(sig).name in summary["reason"]
    scene = scene_mod.load(run_dir / "scene.toml")
    # the command the message names, as the user types it (README and CLUSTER.md name it too)
    again = subprocess.run([SHEARSTUDY, "run", "--resume", str(run_dir), "--no-progress"], capture_output=True,
                           text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert json.loads((run_dir / "summary.json").read_text())["status"] == "finished"
    _check_rows(run_dir, scene)


def test_a_worker_whose_parent_is_killed_stops_by_itself(tmp_path):
    scene_path = _scene_file(tmp_path)
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([SHEARSTUDY, "run", str(scene_path), "--out", str(run_dir), "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    _wait_for_samples(run_dir)
    proc.kill()  # SIGKILL: the parent cannot forward anything
    proc.wait()
    t0 = time.time()
    while _worker_pids(run_dir) and time.time() - t0 < 10:
        time.sleep(0.1)
    assert not _worker_pids(run_dir), "orphaned worker kept running"
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "parent" in summary["reason"]
    assert resume_run(run_dir, progress=False)["status"] == "finished"
    _check_rows(run_dir, scene_mod.load(run_dir / "scene.toml"))


def test_out_folders_of_the_wrong_kind_are_refused(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(ShearstudyError, match="is a file"):
        check_out_folder(f)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ShearstudyError, match="not empty and is not a run folder"):
        check_out_folder(other)
    assert check_out_folder(other, force=True).path == other
    assert check_out_folder(tmp_path / "new").path == tmp_path / "new"
    p = subprocess.run([SHEARSTUDY, "run", "--out", str(other)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert sorted(x.name for x in other.iterdir()) == ["notes.txt"]  # nothing written into it


@pytest.mark.full  # two sweep processes and their eight runs (the array test of test_sweep.py shares a folder too)
def test_two_concurrent_sweeps_never_run_a_point_twice(tmp_path):
    s = scene_mod.shipped("quick").with_values({"particles.n": 60, "box.height": 10.0, "time.t_end": 4.0,
                                               "measure.window": 1.0})
    base = tmp_path / "base.toml"
    base.write_text(s.to_toml())
    cmd = [SHEARSTUDY, "sweep", str(base), "--seeds", "2", "--vary", "walls.spacing=1.0,1.5", "--jobs", "1",
           "--out", str(tmp_path / "sweep")]
    a = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    b = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out_a, _ = a.communicate(timeout=300)
    out_b, _ = b.communicate(timeout=300)
    assert a.returncode == 0 and b.returncode == 0
    runs = []
    for line in (out_a + out_b).splitlines():
        if line.startswith("4 points:"):
            runs.append(int(line.split(":")[1].split()[0]))
    assert sum(runs) == 4, (out_a, out_b)  # every point ran exactly once between the two sweeps
    for folder in (tmp_path / "sweep").glob("*/"):
        if (folder / "statepoint.json").exists():
            assert RunFolder(folder).finished or (folder / ".claim").exists() is False
            info = json.loads((folder / "run.json").read_text())
            assert info["started"]
            assert not (folder / ".claim").exists()
            _check_rows(folder, scene_mod.load(folder / "scene.toml"))


def test_oversubscription_warns(tmp_path, capsys, monkeypatch):
    from shearstudy.dem import run as run_mod

    monkeypatch.setattr(run_mod, "usable_cores", lambda: 2)
    run_mod._check_resources(3, 1)
    assert "exceeds the 2 usable core(s)" in capsys.readouterr().err
    run_mod._check_resources(2, 1)
    assert capsys.readouterr().err == ""


def test_a_study_interrupted_while_resuming_a_run_keeps_its_samples(tmp_path):
    """The study resumes an unfinished run of its plan; a signal during that resume must leave every sample the
    run had, ready to resume again, never a folder wiped for a fresh start."""
    scene_path = _scene_file(tmp_path)
    run_dir = tmp_path / "run"
    first = subprocess.Popen([SHEARSTUDY, "run", str(scene_path), "--out", str(run_dir), "--no-progress"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_samples(run_dir)
    first.send_signal(signal.SIGINT)
    first.communicate(timeout=30)
    before = len(read_timeseries(run_dir)["step"])
    script = ("import sys; from pathlib import Path; from shearstudy import scene; "
              "from shearstudy.study.pipeline import _run_one; "
              f"_run_one(scene.load({str(scene_path)!r}), Path({str(run_dir)!r}), print)")
    again = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
    _wait_for_samples(run_dir, n=before + 2)  # the resumed run samples beyond where the first one stopped
    os.killpg(again.pid, signal.SIGINT)  # Ctrl-C at a terminal: the whole process group
    again.communicate(timeout=60)
    assert again.returncode != 0
    kept = read_timeseries(run_dir)
    assert len(kept["step"]) >= before - 1  # at most the samples after the checkpoint it resumed from
    _check_rows(run_dir, scene_mod.load(run_dir / "scene.toml"))
    assert resume_run(run_dir, progress=False)["status"] == "finished"


def test_sigterm_to_a_sweep_stops_its_run_releases_the_claim_and_a_rerun_resumes(tmp_path):
    """A scheduler signals the sweep process itself (Slurm's --signal=B:TERM, or kill PID): the sweep forwards it,
    the worker stops at its next sample, the claim is released (a rerun elsewhere is not blocked by it) and the
    same sweep, run again, resumes the point from its checkpoint."""
    scene_path = _scene_file(tmp_path)
    out = tmp_path / "sweep"
    cmd = [SHEARSTUDY, "sweep", str(scene_path), "--vary", "time.seed=2", "--jobs", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not list(out.glob("*/timeseries.csv")) and time.time() - t0 < 60:
        time.sleep(0.1)
    run_dir = next(out.glob("*/timeseries.csv")).parent
    _wait_for_samples(run_dir)
    proc.send_signal(signal.SIGTERM)  # to the sweep only, not its worker
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    last = [ln for ln in err.strip().splitlines() if ln.strip()][-1]
    assert last.startswith("shearstudy sweep: error: sweep interrupted: 1 point(s) stopped"), err
    assert "Traceback" not in err and f"shearstudy run --resume {run_dir}" in last
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "SIGTERM received" in summary["reason"]
    assert not (run_dir / ".claim").exists()
    checkpoint = max(RunFolder(run_dir).restarts())
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "1 points: 1 run" in again.stdout, again.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["resumed_from_step"] == checkpoint
    _check_rows(run_dir, scene_mod.load(run_dir / "scene.toml"))
