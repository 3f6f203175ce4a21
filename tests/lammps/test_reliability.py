"""Reliability of real runs: kill -9 and resume, monitors, determinism, Eq. (8) walls."""

import os
import signal
import subprocess
import time

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.errors import RunAborted, ShearstudyError
from shearstudy.profiles import Profiles
from shearstudy.dem.run import prepare, resume_run, run_scene, worker_command
from shearstudy.dem.sampling import read_timeseries
from shearstudy.runfolder import RunFolder


def _quick(**over):
    return scene_mod.shipped("quick").with_values(over)


def test_sigkill_and_resume_lose_and_duplicate_nothing(tmp_path):
    """A run killed with SIGKILL mid-way resumes from its last checkpoint to the planned end:
    every sample step appears exactly once, windows before the checkpoint are untouched, and the
    resumed trajectory continues the uninterrupted one (to rounding at first, then statistically)."""
    s = _quick(**{"time.t_end": 20.0, "measure.window": 4.0, "time.checkpoint": 4.0,
                  "measure.stress": True, "measure.stress_pairs": True})
    ref = run_scene(s, tmp_path / "ref", progress=False)
    run_dir = prepare(s, tmp_path / "killed")
    proc = subprocess.Popen(worker_command(run_dir, progress=False), start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        time.sleep(0.05)
        if (run_dir / "timeseries.csv").exists():
            ts = read_timeseries(run_dir)
            if ts["t"].size and ts["t"][-1] > 10.0:  # halfway between the checkpoints at 8 and 12
                break
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (run_dir / "summary.json").exists()
    killed_at = read_timeseries(run_dir)["t"][-1]
    assert 10.0 < killed_at < 20.0
    with pytest.raises(ShearstudyError, match="already finished"):
        resume_run(tmp_path / "ref")
    done = resume_run(run_dir, progress=False)
    assert done["steps"] == s.n_steps and done["resumed"]
    A, B = read_timeseries(tmp_path / "ref"), read_timeseries(run_dir)
    S = s.measure.sample_every
    np.testing.assert_array_equal(B["step"], np.arange(S, s.n_steps + 1, S))  # none lost, none twice
    # the newest checkpoint (every 4) covered by the samples when killed: 8, or 12 or 16 if the worker got there
    # (at the very sample it was killed after, if a checkpoint fell on it)
    resumed_from = done["resumed_from_step"] * s.time.dt
    assert resumed_from in (8.0, 12.0, 16.0) and resumed_from <= killed_at
    before = A["t"] <= resumed_from
    np.testing.assert_array_equal(B["E"][before], A["E"][before])
    # the restart re-runs LAMMPS's setup (forces recomputed, neighbour lists rebuilt in a new order),
    # a perturbation of ~1e-7..1e-5 in E one sample later; an independent trajectory differs by ~1e-2
    first_after = np.flatnonzero(~before)[0]
    assert B["E"][first_after] == pytest.approx(A["E"][first_after], rel=1e-3)
    pa, pb = Profiles.load(tmp_path / "ref"), Profiles.load(run_dir)
    np.testing.assert_array_equal(pb.t_end, pa.t_end)
    early = pa.t_end <= resumed_from
    np.testing.assert_array_equal(pb.nu[early], pa.nu[early])
    # after the checkpoint: the same statistics (chaos separates the trajectories)
    late = ~early
    assert abs(pb.ux[late].mean(0)[-1] - pa.ux[late].mean(0)[-1]) < 0.15
    assert B["E"][~before].mean() == pytest.approx(A["E"][~before].mean(), rel=0.1)
    assert ref["n_samples"] == len(A["step"])
    # the resumed run applies the contact law it started with: every contact LAMMPS lists carries the force the
    # disks feel, before and after the restart (a restart drops gran/hooke's limit_damping flag unless the deck
    # issues the pair settings again; the attractive end of a contact then vanishes at random)
    pairs = np.load(run_dir / "stress-pairs.npz")
    for k in ("Pxy_c", "Pyy_c"):
        a, b = pairs[k], pairs[k + "_atoms"]
        # with friction the rebuilt tangential force moves its damping to the half step: ~1e-5 of the stress here
        # (tests/lammps/test_stress_pairs.py); a dropped attractive end of a contact is 1e-2 to 1 of a slab's
        assert np.nanmax(np.abs(a - b)) <= 1e-3 * np.nanmax(np.abs(b))


def test_a_run_killed_between_two_saves_resumes_from_the_checkpoint_every_file_holds(tmp_path):
    """At a checkpoint the measurements write their window files one after another, the x-profiles last
    (worker.saving_order), because their last window picks the checkpoint a resume starts from.  A run killed
    after the stress file was written but before the profiles were is emulated here: the profiles hold the
    windows of the checkpoint before, the stress file one more.  The resume then starts from that earlier
    checkpoint, drops the stress file's extra window and takes it again, so every file ends with each window
    once, the ones before the checkpoint those of the unbroken run."""
    from shearstudy.dem.measurements import RunContext, measurements_for
    from shearstudy.dem.measurements.profiles import XProfiles
    from shearstudy.dem.measurements.windows import load
    from shearstudy.dem.worker import saving_order

    s = _quick(**{"time.t_end": 8.0, "measure.window": 2.0, "time.checkpoint": 4.0, "measure.stress": True})
    ctx = RunContext(lmp=None, scene=s, folder=RunFolder(tmp_path / "unused"), root=True)
    order = saving_order(measurements_for(ctx))
    assert isinstance(order[-1], XProfiles) and not any(isinstance(m, XProfiles) for m in order[:-1])
    ref = tmp_path / "ref"
    run_scene(s, ref, progress=False)
    run = tmp_path / "killed"
    run_scene(s, run, progress=False)
    # the state of a kill at t = 8 after stress.npz was saved, before profiles.npz was: the run's last
    # restart (8) written, its profiles as saved at the checkpoint t = 4, no summary
    prof = Profiles.load(run)
    prof.select(prof.t_end <= 4.0 + 1e-9).save(run / "profiles.npz")
    (run / "summary.json").unlink()
    assert sorted(RunFolder(run).restarts()) == [round(4.0 / s.time.dt), round(8.0 / s.time.dt)]  # t = 4 and 8
    assert load(run / "stress.npz")["t_end"].tolist() == [2.0, 4.0, 6.0, 8.0]
    done = resume_run(run, progress=False)
    assert done["resumed_from_step"] * s.time.dt == pytest.approx(4.0)
    a, b = load(ref / "stress.npz"), load(run / "stress.npz")
    assert b["t_end"].tolist() == a["t_end"].tolist() == [2.0, 4.0, 6.0, 8.0]
    early = a["t_end"] <= 4.0
    for k in ("Pxy_c", "Pyy_c", "nu"):
        np.testing.assert_array_equal(b[k][early], a[k][early])
    assert Profiles.load(run).t_end.tolist() == Profiles.load(ref).t_end.tolist()


@pytest.mark.full  # a second resume path (about 6 s); the kill-and-resume test stays in the default suite
def test_a_run_at_its_cap_continues_to_a_raised_cap(tmp_path):
    """``resume_run(DIR, t_end=T)`` (``shearstudy run --resume DIR --t-end T``) continues a run that finished at
    its cap from its newest checkpoint to the new cap: the samples then run on without a gap or a repeat, the
    ones before are untouched, the trajectory continues the unbroken run's, and the folder records both caps."""
    s = _quick(**{"time.t_end": 10.0, "measure.window": 2.0, "time.checkpoint": 4.0})
    ref = s.with_values({"time.t_end": 14.0})
    run_scene(ref, tmp_path / "ref", progress=False)
    run_scene(s, tmp_path / "run", progress=False)
    with pytest.raises(ShearstudyError, match="--t-end"):  # a cap below the sampled end
        resume_run(tmp_path / "run", t_end=6.0, progress=False)
    newest = max(RunFolder(tmp_path / "run").restarts())  # t = 8: the samples after it are taken again
    done = resume_run(tmp_path / "run", t_end=14.0, progress=False)
    assert done["steps"] == ref.n_steps and done["resumed_from_step"] == newest
    A, B = read_timeseries(tmp_path / "ref"), read_timeseries(tmp_path / "run")
    S = s.measure.sample_every
    np.testing.assert_array_equal(B["step"], np.arange(S, ref.n_steps + 1, S))
    before = A["step"] <= newest
    np.testing.assert_array_equal(B["E"][before], A["E"][before])
    first_after = np.flatnonzero(~before)[0]
    assert B["E"][first_after] == pytest.approx(A["E"][first_after], rel=1e-3)
    np.testing.assert_array_equal(Profiles.load(tmp_path / "run").t_end, Profiles.load(tmp_path / "ref").t_end)
    folder = RunFolder(tmp_path / "run")
    assert folder.scene().time.t_end == 14.0 and folder.run_info()["caps"] == [10.0]
    with pytest.raises(ShearstudyError, match="already finished"):  # and at its new cap it is done
        resume_run(tmp_path / "run", progress=False)


def test_monitor_stops_a_run_whose_time_step_is_too_large(tmp_path):
    """Impacts 30× faster than the contact law was tuned for, at 4 steps per contact: the overlap
    monitor stops the run with what, when and where, and keeps the samples taken."""
    s = _quick(**{"walls.U": 30.0, "time.dt": 0.15, "time.t_end": 60.0, "measure.window": 3.0,
                  "measure.sample_every": 4})
    with pytest.raises(RunAborted) as info:
        run_scene(s, tmp_path / "bad", progress=False)
    msg = str(info.value)
    assert "overlap of two disks" in msg and "monitor.max_overlap" in msg and "near x =" in msg and "step 20" in msg
    ts = read_timeseries(tmp_path / "bad")
    np.testing.assert_array_equal(ts["step"], [4, 8, 12, 16, 20])
    assert ts["max_overlap"][-1] > 0.1


def test_energy_monitor(tmp_path):
    s = _quick(**{"time.t_end": 4.0, "measure.window": 2.0, "monitor.max_energy": 0.1})
    with pytest.raises(RunAborted, match=r"kinetic energy per disk .* exceeds monitor.max_energy = 0.1 at step 100 "):
        run_scene(s, tmp_path / "hot", progress=False)
    assert read_timeseries(tmp_path / "hot")["step"].tolist() == [100]


def test_same_scene_and_seed_give_identical_outputs(tmp_path):
    s = _quick(**{"time.t_end": 4.0, "measure.window": 2.0})
    run_scene(s, tmp_path / "a", progress=False)
    run_scene(s, tmp_path / "b", progress=False)
    assert (tmp_path / "a" / "timeseries.csv").read_bytes() == (tmp_path / "b" / "timeseries.csv").read_bytes()
    pa, pb = Profiles.load(tmp_path / "a"), Profiles.load(tmp_path / "b")
    for name in ("nu", "ux", "uy", "theta", "theta_err"):
        np.testing.assert_array_equal(getattr(pa, name), getattr(pb, name))
    other = run_scene(s.with_values({"time.seed": 2}), tmp_path / "c", progress=False)
    assert other["E_final"] != read_timeseries(tmp_path / "a")["E"][-1]


def test_eq8_walls_stay_near_their_speed_and_are_dragged_back(tmp_path):
    """Eq. (8) with M_w = 5e6 m: the walls slow by about F t / M_w ~ 1e-6 (docs/lammps.md), against the drag."""
    s = _quick(**{"walls.dynamics": "eq8", "time.t_end": 20.0})
    run_scene(s, tmp_path / "eq8", progress=False)
    ts = read_timeseries(tmp_path / "eq8")
    top, bot = ts["vwall_top"], ts["vwall_bot"]
    assert np.all(np.abs(top - 0.5) < 1e-4) and np.all(np.abs(bot + 0.5) < 1e-4)
    assert top[-1] < 0.5 and bot[-1] > -0.5  # the gas drags each wall backwards
    # the velocity change equals the impulse of the measured wall force over M_w (explicit Euler, γ_w term tiny)
    dt_chunk = s.measure.sample_every * s.dt_lammps
    impulse = np.sum(ts["fx_top"]) * dt_chunk / s.walls.mass_ratio
    assert top[-1] - 0.5 == pytest.approx(impulse, rel=0.05)


def test_placement_that_cannot_fit_the_disks_says_so(tmp_path):
    """A valid ν̄ in a channel only two disks high: centres must stay half a disk inside the crests,
    so all 60 would have to sit in one row of centres σ apart with ν = 0.8 there, which random placement
    cannot reach; the run stops before it starts, naming the fields."""
    s = _quick(**{"box.height": 2.0, "box.nubar": 0.4, "particles.n": 60, "measure.bin": 1.0})
    with pytest.raises(RunAborted, match=r"random placement fitted only \d+ of particles.n = 60 disks at box.nubar = 0.4"):
        run_scene(s, tmp_path / "dense", progress=False)


def test_overlap_monitor_handles_disks_on_the_periodic_seam():
    """A disk at x = −1e-17 wraps to exactly L under np.mod; the KD-tree must still accept it."""
    from shearstudy.dem.monitors import max_overlap

    s = _quick()
    L = s.length
    pos = np.array([[-1e-17, 0.0], [L - 0.95, 0.0], [10.0, 5.0]])
    ov, x, y = max_overlap(s, pos)
    assert ov == pytest.approx(1.0 - 0.95, abs=1e-9)  # the pair across the seam overlaps by 0.05 σ
