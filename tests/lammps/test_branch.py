"""Branches from a restart in real LAMMPS: a continuation at the same δt, a new δt, fresh velocities.

A branch (``shearstudy.dem.run.branch_run``) keeps the particles of another run's restart and starts its own
clock.  Checked here on a small sheared scene: at the same δt the branch repeats the parent's own samples
(same physics, same state), the walls carry on at ±U/2 at any δt (the motion is re-issued, not restored from
its reference), and fresh velocities keep every slab's mean flow and temperature while the trajectory departs.

The three checks on real runs (a parent and four branches, about 6 s) are marked ``full``; the default suite
branches a real run through the study (tests/lammps/test_measurement_branch.py).
"""

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.refresh import permute_fluctuations
from shearstudy.dem.run import branch_run, run_scene
from shearstudy.runfolder import RunFolder

SMALL = {"particles.n": 200, "box.height": 20.0, "time.t_end": 20.0, "time.checkpoint": 10.0,
         "measure.window": 2.0, "measure.sample_every": 100}


@pytest.fixture(scope="module")
def parent(tmp_path_factory):
    s = scene_mod.shipped("quick").with_values(SMALL)
    d = tmp_path_factory.mktemp("parent") / "run"
    run_scene(s, d, progress=False)
    f = RunFolder(d)
    step = round(10.0 / s.time.dt)
    assert step in f.restarts(), f.restarts()
    return s, f, f.restarts()[step]


def _branch(parent, tmp_path, name, fresh=None, **values):
    s, _, restart = parent
    b = s.with_values({"time.t_end": 4.0, **values})
    branch_run(b, restart, tmp_path / name, progress=False, fresh=fresh)
    return RunFolder(tmp_path / name)


@pytest.mark.full
def test_a_branch_at_the_same_time_step_repeats_the_parent(parent, tmp_path):
    """The first samples after the restart agree with the parent's at the same times (before round-off grows)."""
    s, pf, _ = parent
    br = _branch(parent, tmp_path, "same")
    p, b = pf.timeseries(), br.timeseries()
    t_p = p["t"] - 10.0
    first = slice(0, 5)  # 5 samples = 500 steps = 0.2 time units
    for col in ("E", "fx_top", "fy_bot"):
        ref = np.interp(b["t"][first], t_p, p[col])
        assert np.allclose(b[col][first], ref, rtol=1e-6, atol=1e-9), col


def _wall_x(restart, top: bool) -> np.ndarray:
    """x of the top (or bottom) wall disks in a restart file, by atom ID (LAMMPS length units)."""
    from shearstudy.dem.deck import WALL
    from shearstudy.dem.engine import new_lammps
    from shearstudy.dem.sampling import gather

    lmp = new_lammps(["-log", "none", "-screen", "none"])
    try:
        lmp.command("atom_modify map array")
        lmp.command(f"read_restart {restart}")
        kind, x = gather(lmp, "type", 0, 1), gather(lmp, "x", 1, 3)
    finally:
        lmp.close()
    walls = kind == WALL
    side = x[:, 1] > 0 if top else x[:, 1] < 0
    return x[walls & side, 0]


@pytest.mark.full
def test_the_walls_keep_moving_at_half_U_at_a_new_time_step(parent, tmp_path):
    """At 2 δt the wall disks advance by ±(U/2) t over the branch (a restored fix move would put them back)."""
    s, _, restart = parent
    t_branch = 4.0
    br = _branch(parent, tmp_path, "dt2", **{"time.dt": 2 * s.time.dt, "measure.sample_every": 50,
                                             "time.checkpoint": 2.0})
    assert br.summary()["status"] == "finished"
    end = br.restarts()[max(br.restarts())]
    L = s.length
    for top, v in ((True, s.units.wall_velocity[0]), (False, s.units.wall_velocity[1])):
        moved = (_wall_x(end, top) - _wall_x(restart, top)) % L
        expect = (v * t_branch * s.time_unit) % L
        assert np.allclose(moved, expect, atol=1e-6 * L), (top, moved[:3], expect)


@pytest.mark.full
def test_fresh_velocities_keep_the_energy_and_change_the_trajectory(parent, tmp_path):
    plain = _branch(parent, tmp_path, "plain")
    fresh = _branch(parent, tmp_path, "fresh", fresh=7)
    info = fresh.summary()["fresh_velocities"]
    assert info["seed"] == 7 and info["ke_after"] == pytest.approx(info["ke_before"], rel=1e-12)
    a, b = plain.timeseries(), fresh.timeseries()
    # the same kinetic energy at the start, a different sequence of collisions after
    assert b["E"][0] == pytest.approx(a["E"][0], rel=2e-2)
    assert np.max(np.abs(a["fx_top"] - b["fx_top"])) > 1e-3 * np.max(np.abs(a["fx_top"]))


def test_permuted_fluctuations_keep_each_slab_mean_and_spread():
    """Hand-made slabs: the means and the sorted deviations of each slab are unchanged, the order is not."""
    rng = np.random.default_rng(3)
    y = np.array([0.1, 0.4, 0.7, 1.2, 1.5, 1.9, 2.2])
    v = np.array([[1.0, 0.0], [2.0, 1.0], [6.0, -1.0], [0.0, 5.0], [1.0, 7.0], [-4.0, 0.0], [9.0, 9.0]])
    out = permute_fluctuations(y, v, 1.0, rng)
    for rows in ([0, 1, 2], [3, 4, 5]):
        assert np.allclose(out[rows].mean(0), v[rows].mean(0))
        assert np.allclose(np.sort(out[rows] - out[rows].mean(0), axis=0), np.sort(v[rows] - v[rows].mean(0), axis=0))
    assert np.allclose(out[6], v[6])  # a slab of one keeps its disk's velocity
    moved = [permute_fluctuations(y, v, 1.0, np.random.default_rng(k)) for k in range(5)]
    assert any(not np.allclose(m, v) for m in moved)
    assert np.isclose((out ** 2).sum(), (v ** 2).sum())


@pytest.mark.full
def test_a_branch_restores_the_contact_history_only_in_a_process_of_its_own(parent, tmp_path):
    """The parent's restart holds each contact's tangential spring (the frictional quick scene).  A branch run as
    shearstudy runs it, in a worker process of its own, restores it; driven in a process that has already made a
    granular pair style, LAMMPS leaves it unused (the fix ID counts the pair styles of the process), and the
    worker stops with a one-line reason instead of running on from relaxed springs."""
    from shearstudy.dem.checkpoints import history_left_behind
    from shearstudy.dem.engine import new_lammps
    from shearstudy.dem.run import prepare
    from shearstudy.dem.worker import drive

    s, _, restart = parent
    assert s.contact.tangential
    own = _branch(parent, tmp_path, "own-process")
    log = (own.path / "log.lammps").read_text()
    assert "Resetting peratom fix info from restart file:\n  fix style: NEIGH_HISTORY" in log
    assert not history_left_behind(log)
    lmp = new_lammps(["-log", "none", "-screen", "none"])  # a granular pair style made in this process first
    lmp.commands_string("units lj\natom_style sphere\ndimension 2\nregion b block 0 4 0 4 -0.5 0.5\n"
                        "create_box 1 b\npair_style gran/hooke/history 1000 0 0 0 0 0")
    lmp.close()
    folder = prepare(s.with_values({"time.t_end": 4.0}), tmp_path / "in-process", force=True, command=["test"])
    summary = drive(folder, progress=False, branch=str(restart))
    assert summary["status"] == "stopped" and "contact history was not restored" in summary["reason"]
    assert "\n" not in summary["reason"]
    assert history_left_behind((folder / "log.lammps").read_text())
