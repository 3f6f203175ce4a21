"""Real LAMMPS runs of small scenes: the default run from the CLI, its physics, both profile sources, MPI."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.dumps import profiles_from_run_dump
from shearstudy.errors import ShearstudyError
from shearstudy.profiles import Profiles
from shearstudy.dem.run import SUMMARY_KEYS, prepare, resume_run, run_scene
from shearstudy.dem.sampling import read_timeseries

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`shearstudy run --json` with no scene, as a newcomer runs it (no LD_LIBRARY_PATH)."""
    cwd = tmp_path_factory.mktemp("newcomer")
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    out = subprocess.run([SHEARSTUDY, "run", "--json"], cwd=cwd, env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    summary = json.loads(out.stdout)
    return summary, Path(cwd) / summary["run_dir"], out.stderr


def test_default_run_writes_the_run_folder(default_run):
    summary, run_dir, stderr = default_run
    for k in SUMMARY_KEYS:
        assert k in summary
    assert run_dir.parent.name == "runs" and run_dir.name.startswith("quick-")
    for name in ("scene.toml", "deck.lmp", "log.lammps", "summary.json", "profiles.npz", "timeseries.csv", "run.json"):
        assert (run_dir / name).exists(), name
    s = scene_mod.load(run_dir / "scene.toml")
    assert summary["steps"] == s.n_steps and summary["t_end"] == pytest.approx(s.time.t_end)
    assert summary["n_samples"] == s.n_steps // s.measure.sample_every
    assert summary["nubar"] == 0.121 and summary["E_final"] > 0
    assert "step" in stderr  # the progress bar
    # the sampling loop is part of the run, so it took less time and went at least as fast
    assert 0 < summary["loop_s"] < summary["wall_s"]
    assert summary["loop_steps_per_s"] == pytest.approx(summary["steps"] / summary["loop_s"])
    assert summary["loop_steps_per_s"] > summary["steps_per_s"] == pytest.approx(summary["steps"] / summary["wall_s"])
    assert "shearstudy" in json.loads((run_dir / "run.json").read_text())["command_line"]


def test_profiles_conserve_mass(default_run):
    """Σ ν h over the channel equals ν̄ Δ in every window (every disk is counted once)."""
    summary, run_dir, _ = default_run
    p = Profiles.load(run_dir)
    mass = (p.nu * p.h).sum(axis=1)
    assert np.allclose(mass, 0.121 * 30.0, rtol=1e-12)
    assert summary["mean_nu"] == pytest.approx(0.121, rel=1e-12)


def _late_mean(p: Profiles, name: str, t_from: float = 30.0):
    """Mean over the windows starting at ``t_from`` or later, standard error from the window scatter."""
    a = getattr(p, name)[p.t_start >= t_from]
    return a.mean(axis=0), a.std(axis=0, ddof=1) / np.sqrt(a.shape[0])


def test_profiles_are_symmetric_and_walls_drag_the_gas(default_run):
    """ν(y) = ν(−y), u_x(y) = −u_x(−y) to statistical error; u_x next to the walls moves toward ±1.

    The error of a 7-window mean comes from 6 degrees of freedom, and the windows are correlated
    (slow drifts of a 300-disk gas), so z is t-distributed and somewhat wide: median |z| must stay
    below 2.5 and RMS z below 4 (seen over four seeds: median <= 1.9, RMS <= 2.9).  A sign error
    in u_x or a shifted slab gives z of order 10.
    """
    _, run_dir, _ = default_run
    p = Profiles.load(run_dir)
    nu, nu_e = _late_mean(p, "nu")
    ux, ux_e = _late_mean(p, "ux")
    z_nu = (nu - nu[::-1]) / np.hypot(nu_e, nu_e[::-1])
    z_ux = (ux + ux[::-1]) / np.hypot(ux_e, ux_e[::-1])
    for z in (z_nu, z_ux):
        assert np.median(np.abs(z)) < 2.5
        assert np.sqrt(np.mean(z**2)) < 4
    assert ux[-1] > 0.3 and ux[0] < -0.3  # started at rest, dragged toward +1 (top) and −1 (bottom)
    assert ux[-1] > 10 * ux_e[-1] and -ux[0] > 10 * ux_e[0]
    assert p.ux[-1, -1] > p.ux[-1, p.ux.shape[1] // 2]
    # granular temperature is positive wherever there are disks, and the errors are finite
    assert np.all(p.theta[-1] > 0) and np.all(np.isfinite(p.theta_err[-1]))


def test_energy_and_wall_forces_are_recorded(default_run):
    _, run_dir, _ = default_run
    ts = read_timeseries(run_dir)
    s = scene_mod.load(run_dir / "scene.toml")
    # first sample: Maxwellian at θ = 1 → E/(mU²/2) = Σ c²/U² ≈ N · 2 T/U² = N θ/4 (2D), plus little rotation
    assert ts["E"][0] == pytest.approx(s.particles.n * s.initial.theta / 4, rel=0.15)
    # the gas pushes the top wall up and the bottom wall down, on average
    assert ts["fy_top"].mean() > 0 and ts["fy_bot"].mean() < 0
    # the gas drags the top wall backwards (−x) and the bottom wall forwards: the walls do work on it
    assert ts["fx_top"].mean() < 0 and ts["fx_bot"].mean() > 0
    assert np.all((ts["contact_frac"] >= 0) & (ts["contact_frac"] <= 1))


def test_finished_run_is_not_overwritten(default_run):
    _, run_dir, _ = default_run
    with pytest.raises(ShearstudyError, match="--force"):
        prepare(scene_mod.load(run_dir / "scene.toml"), run_dir)


def test_dump_and_on_the_fly_profiles_agree(tmp_path):
    """The MDAnalysis dump reader and the live sampler give the same profiles on the same frames."""
    s = scene_mod.shipped("quick").with_values(
        {"particles.n": 200, "box.height": 20.0, "time.t_end": 6.0, "measure.window": 2.0,
         "measure.dump_every": 100})
    run_scene(s, tmp_path / "run", progress=False)
    live = Profiles.load(tmp_path / "run")
    dumped = profiles_from_run_dump(tmp_path / "run")
    assert dumped.n_windows == live.n_windows == 3
    np.testing.assert_array_equal(dumped.nu, live.nu)  # counts are exact
    for name in ("ux", "uy", "theta", "theta_err"):
        np.testing.assert_allclose(getattr(dumped, name), getattr(live, name), rtol=2e-5, atol=2e-6)


@pytest.mark.full  # two MPI ranks busy-wait for each other: on a shared two-core machine the slowest run here
def test_two_mpi_ranks_give_the_serial_trajectory(tmp_path):
    """Same placement and velocities on 2 ranks: E(t) equals serial to rounding until chaos amplifies it."""
    s = scene_mod.shipped("quick").with_values({"time.t_end": 10.0})
    a = run_scene(s, tmp_path / "serial", progress=False)
    b = run_scene(s, tmp_path / "mpi", np=2, progress=False)
    assert a["n_samples"] == b["n_samples"]
    A, B = read_timeseries(tmp_path / "serial"), read_timeseries(tmp_path / "mpi")
    early = A["t"] <= 5.0
    np.testing.assert_allclose(B["E"][early], A["E"][early], rtol=1e-9)
    assert B["E"].mean() == pytest.approx(A["E"].mean(), rel=0.03)
    pa, pb = Profiles.load(tmp_path / "serial"), Profiles.load(tmp_path / "mpi")
    np.testing.assert_allclose(pb.nu[0], pa.nu[0], atol=1e-12)  # first window still identical


@pytest.mark.full  # two OpenMP threads on a shared two-core machine took from 4 s to 24 s, as MPI above
def test_openmp_threads_use_the_omp_styles_and_the_same_physics(tmp_path):
    """--threads 2 runs the OPENMP granular style (-sf omp) and follows the serial trajectory early on.

    This caught nve/sphere/omp ignoring 'disc' (sphere inertia): the deck keeps the plain fix."""
    s = scene_mod.shipped("quick").with_values({"time.t_end": 2.0, "measure.window": 1.0})
    run_scene(s, tmp_path / "serial", progress=False)
    run_scene(s, tmp_path / "omp", threads=2, progress=False)
    log = (tmp_path / "omp" / "log.lammps").read_text()
    assert "pair gran/hooke/history/omp" in log
    assert "suffix          off" in (tmp_path / "omp" / "deck.lmp").read_text()
    A, B = read_timeseries(tmp_path / "serial"), read_timeseries(tmp_path / "omp")
    np.testing.assert_allclose(B["E"], A["E"], rtol=1e-6)


def test_wall_forces_sampled_every_tenth_of_a_contact_match_every_step(tmp_path):
    """The wall-force average is a measurement only: the same scene and seed give the same trajectory whether
    the forces are evaluated every step or every 5th (a tenth of the contact duration, the default), and the
    two averages of the shear force on each wall over the run differ by far less than its sample-to-sample
    error of the mean (each contact's force pulse is seen about ten times)."""
    from shearstudy.dem.deck import wall_every

    base = scene_mod.shipped("quick").with_values({"time.t_end": 10.0})
    assert wall_every(base) == 5
    ts = {}
    for k in (1, 0):
        run_scene(base.with_values({"measure.wall_every": k}), tmp_path / f"every{k}", progress=False)
        ts[k] = read_timeseries(tmp_path / f"every{k}" / "timeseries.csv")
    assert np.array_equal(ts[1]["E"], ts[0]["E"])  # the trajectory does not see the measurement
    late = ts[1]["t"] > 5.0
    for col in ("fx_top", "fx_bot"):
        a, b = ts[1][col][late], ts[0][col][late]
        err = a.std(ddof=1) / np.sqrt(a.size)
        assert abs(a.mean() - b.mean()) < 0.2 * err
        assert not np.array_equal(a, b)  # the samples differ: the sub-sampled average is a different estimate


def test_the_run_stops_by_the_verdict_the_study_gives_on_its_files(tmp_path):
    """One criterion, one E: the stop rule of a run with its contacts' elastic energy measured judges each block's
    energy balance with E_el included, as the study does when it judges the run folder afterwards
    (steadiness.of_run): every block's dE/dt, loss and verdict agree, and so does the onset."""
    from shearstudy.dem import steadiness
    from shearstudy.runfolder import RunFolder

    values = {"particles.n": 200, "box.height": 20.0, "time.t_end": 30.0, "measure.window": 1.0,
              "measure.sample_every": 50, "time.checkpoint": 10.0, "measure.dissipation": True,
              "time.stop": "steady", "time.average": 20.0, "time.steady_block": 5.0, "initial.theta": 0.25,
              "time.seed": 2}
    summary = run_scene(scene_mod.shipped("quick").with_values(values), tmp_path / "run", progress=False)
    folder = RunFolder(tmp_path / "run")
    E, ts = steadiness.criterion_energy(folder), folder.timeseries()
    assert np.all(E >= ts["E"]) and np.mean(E > ts["E"]) > 0.2  # contacts often hold energy, and it is counted
    v = steadiness.of_run(folder)
    live = summary["steadiness"]["blocks"]
    assert len(live) == len(v.blocks) >= 5
    for a, b in zip(live, v.blocks):
        assert (a["t0"], a["t1"], a["energy_ok"]) == (b.t0, b.t1, b.energy_ok)
        assert a["dEdt"] == pytest.approx(b.dEdt, rel=1e-9, abs=1e-12) and a["loss"] == pytest.approx(b.loss, rel=1e-9)
    assert summary["t_steady"] == v.t_steady
    # judged without E_el the blocks' slopes differ: the elastic energy is not a rounding of E
    without = steadiness.tracker_for(folder.scene()).update(**{**steadiness.run_inputs(folder), "E": ts["E"]})
    assert max(abs(a.dEdt - b.dEdt) for a, b in zip(without.blocks, v.blocks)) > 0


@pytest.mark.full  # three small runs (about 9 s): behind the CI marker, the default suite's budget is spent
def test_a_run_folder_whose_path_has_spaces_quotes_hash_and_dollar_runs_and_resumes(tmp_path):
    """LAMMPS splits words at spaces, ends a line at ``#`` and substitutes ``$x``: the worker hands it every file
    (log, dump, checkpoints) as one quoted word, so such a folder holds the same trajectory as a plain one, and
    a resume from its checkpoint reads the restart back."""
    from shearstudy.dem.deck import lammps_path

    assert lammps_path("/tmp/plain/restart.*") == "/tmp/plain/restart.*"  # the shipped decks' paths stay bare
    s = scene_mod.shipped("quick").with_values(
        {"particles.n": 200, "box.height": 20.0, "time.t_end": 4.0, "measure.window": 2.0, "time.checkpoint": 2.0,
         "measure.dump_every": 100})
    odd = tmp_path / "my runs" / "it's $HOME #1"
    run_scene(s, tmp_path / "plain", progress=False)
    run_scene(s.with_values({"time.t_end": 2.0}), odd, progress=False)
    assert (odd / "log.lammps").stat().st_size > 0 and (odd / "dump.lammpstrj").stat().st_size > 0
    done = resume_run(odd, progress=False, t_end=4.0)
    assert done["resumed"] and done["steps"] == s.n_steps
    # the resumed session's rate counts the steps it ran (from its checkpoint), not the run's whole length
    this_session = done["steps"] - done["resumed_from_step"]
    assert 0 < this_session < done["steps"]
    assert done["steps_per_s"] == pytest.approx(this_session / done["wall_s"])
    assert done["loop_steps_per_s"] == pytest.approx(this_session / done["loop_s"])
    plain, again = read_timeseries(tmp_path / "plain"), read_timeseries(odd)
    np.testing.assert_array_equal(again["step"], plain["step"])
    first = plain["t"] <= 2.0
    np.testing.assert_array_equal(again["E"][first], plain["E"][first])  # the same run up to the checkpoint
    assert again["E"][~first][0] == pytest.approx(plain["E"][~first][0], rel=1e-3)  # then resumed from it
