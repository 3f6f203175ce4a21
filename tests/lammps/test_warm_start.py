"""Warm starts (initial.profile): the disks placed and moving as a steady profile says (shearstudy.dem.initial).

Placement is checked on the shipped paper profiles (no overlaps, inside the crests, exactly N, the profile's
density), the scene refuses a profile it cannot read, and a real small run started warm from a cold run's
steady state begins in that state: its first windows' ν, u_x and θ against the cold run's steady means.
"""

import filecmp

import numpy as np
import pytest
from scipy.spatial import cKDTree

from repo_paths import ANALYSIS
from shearstudy import scene as scene_mod
from shearstudy.dem.deck import shear_deck
from shearstudy.dem.initial import ROW_GAP, place, profile_for, velocities
from shearstudy.dem.order import smoothed
from shearstudy.dem.run import run_scene
from shearstudy.errors import SceneError
from shearstudy.profiles import SHIPPED_STEADY, Profiles, shipped_steady_path
from shearstudy.runfolder import RunFolder


@pytest.mark.parametrize("case", ["nonrotational", "rotational"])
def test_shipped_profiles_are_the_committed_studys(case):
    assert f"paper-{case}" in SHIPPED_STEADY
    committed = ANALYSIS / "study" / "profiles" / f"{case}-steady-band-channel.npz"
    assert filecmp.cmp(shipped_steady_path(f"paper-{case}"), committed, shallow=False)


@pytest.mark.parametrize("case", ["nonrotational", "rotational"])
def test_placement_of_the_paper_band(case):
    s = scene_mod.shipped(f"paper-{case}-fast").with_values({"initial.profile": f"paper-{case}"})
    prof = profile_for(s.initial.profile)
    xy = place(s, prof, np.random.default_rng(5))
    n, L, H = s.particles.n, s.length, s.box.height
    assert xy.shape == (n, 2)
    assert np.all(np.abs(xy[:, 1]) <= H / 2 - 0.5 + 1e-12) and np.all((xy[:, 0] >= 0) & (xy[:, 0] < L))
    tree = cKDTree(np.column_stack([xy[:, 0], xy[:, 1] + H]), boxsize=[L, 10 * H])
    d, _ = tree.query(np.column_stack([xy[:, 0], xy[:, 1] + H]), k=2)
    assert d[:, 1].min() >= ROW_GAP - 1e-9  # no two disks closer than a diameter, across the periodic edge too
    # the number of disks below each height follows the profile's to within one row of disks (rows lie
    # ~1.06σ apart in the band, so 1σ slabs alias; the cumulative count does not)
    edges = prof["y_edges"]
    target = n * np.concatenate([[0.0], np.cumsum(prof["nu"])]) / prof["nu"].sum()
    below = np.searchsorted(np.sort(xy[:, 1]), edges)
    assert np.max(np.abs(below - target)) <= L / ROW_GAP + 1
    # and the dense band sits where the profile has it, as dense: ν over its central 20σ
    core = np.abs(xy[:, 1]) < 10
    want = np.mean(prof["nu"][np.abs(0.5 * (edges[1:] + edges[:-1])) < 10])
    assert core.sum() * np.pi / 4 / (L * 20) == pytest.approx(want, abs=0.03)
    v, w = velocities(s, prof, xy[:, 1], np.random.default_rng(6))
    assert v.shape == (n, 2) and np.all(np.isfinite(v)) and np.all(np.isfinite(w))
    assert (np.any(w != 0)) == s.contact.tangential


def test_a_profile_the_scene_cannot_read_is_refused(tmp_path):
    base = scene_mod.shipped("quick")
    (tmp_path / "empty").mkdir()
    (tmp_path / "bad.npz").write_text("not a profile")
    for given, why in (("nowhere", "no such profile"), (str(tmp_path / "empty"), "has no profiles.npz"),
                       (str(tmp_path / "bad.npz"), "is not a profiles file")):
        with pytest.raises(SceneError, match=f"initial.profile = .*{why}"):
            base.with_values({"initial.profile": given})


def test_a_warm_deck_reads_its_disks():
    """A cold start's deck is the paper's; a warm one reads its disks instead of creating them at random."""
    base = scene_mod.shipped("quick")
    assert "create_atoms    1 random" in shear_deck(base).text
    warm = shear_deck(base.with_values({"initial.profile": "paper-nonrotational"})).text
    assert "read_data       initial.data add append" in warm and "create_atoms    1 random" not in warm
    assert "velocity        mobile create" not in warm


@pytest.mark.full  # two runs (about 7 s)
def test_a_warm_start_begins_in_the_state_it_was_given(tmp_path):
    base = {"particles.n": 200, "box.height": 24.0, "box.nubar": 0.2, "contact.target_e": 0.8,
            "time.t_end": 80.0, "measure.window": 4.0, "time.seed": 3}
    run_scene(scene_mod.shipped("quick").with_values(base), tmp_path / "cold", progress=False)
    warm = scene_mod.shipped("quick").with_values({**base, "initial.profile": str(tmp_path / "cold"),
                                                   "time.t_end": 8.0, "time.seed": 4})
    summary = run_scene(warm, tmp_path / "warm", progress=False)
    assert summary["status"] == "finished" and summary["N"] == 200
    # the run holds what it read: its recorded scene still loads once the source is gone
    (tmp_path / "cold").rename(tmp_path / "cold-moved")
    assert RunFolder(tmp_path / "warm").scene().initial.profile == str(tmp_path / "cold")
    (tmp_path / "cold-moved").rename(tmp_path / "cold")
    cold, w = Profiles.load(tmp_path / "cold" / "profiles.npz"), Profiles.load(tmp_path / "warm" / "profiles.npz")
    steady = cold.t_start >= 72.0 - 1e-9  # profile_for takes the cold run's last tenth
    for name, tol in (("nu", 0.05), ("ux", 0.15), ("theta", 0.02)):
        a = np.nanmean(getattr(cold, name)[steady], axis=0)
        b = np.nanmean(getattr(w, name)[:2], axis=0)  # its first 8 time units
        ok = np.isfinite(a) & np.isfinite(b) & (np.abs(cold.y) < 12.0 - 2.0)  # the bulk: 2σ off each wall crest
        got = smoothed(np.where(ok, b, 0), 1.0, 5.0)[ok]
        want = smoothed(np.where(ok, a, 0), 1.0, 5.0)[ok]
        assert np.max(np.abs(got - want)) < tol, name
