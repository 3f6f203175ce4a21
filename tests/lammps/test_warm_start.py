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


@pytest.fixture(scope="module")
def steady_small(tmp_path_factory):
    """A small frictional channel run to t = 40 with snapshots, whose last frame is a configuration to start from."""
    folder = tmp_path_factory.mktemp("state") / "source"
    values = {"particles.n": 200, "box.height": 24.0, "box.nubar": 0.2, "contact.target_e": 0.8,
              "contact.tangential": True, "contact.mu": 0.2, "time.t_end": 40.0, "measure.window": 4.0,
              "measure.snapshots": "20", "time.seed": 3}
    run_scene(scene_mod.shipped("quick").with_values(values), folder, progress=False)
    return folder, values


def _slab_moments(y, v, slab=1.0):
    """Per 1σ slab (from the lowest disk, as the permutation cuts them): count, mean and sorted deviations."""
    index = np.floor((y - y.min()) / slab).astype(int)
    out = {}
    for s in np.unique(index):
        rows = index == s
        out[s] = (rows.sum(), v[rows].mean(axis=0), np.sort(v[rows] - v[rows].mean(axis=0), axis=0))
    return out


def test_a_start_from_a_configuration_keeps_it_and_draws_new_collisions(steady_small):
    from shearstudy import runfolder, states
    from shearstudy.dem.initial import state_start
    from shearstudy.states import load_state

    assert states.SNAPSHOTS == runfolder.SNAPSHOTS  # the one file name states.py may not import

    folder, values = steady_small
    scene = scene_mod.shipped("quick").with_values({**values, "initial.state": str(folder), "time.seed": 9})
    st = load_state(str(folder))
    snap = np.load(folder / "snapshots.npz")
    assert st["t"] == pytest.approx(40.0, abs=0.2) and np.array_equal(st["x"], snap["x"][-1])  # the last frame
    xy, v, w = state_start(scene, st, np.random.default_rng(9))
    # the disks stay where they were ...
    assert np.allclose(xy[:, 0], st["x"] % scene.length) and np.array_equal(xy[:, 1], st["y"])
    # ... every slab keeps its flow and its multiset of velocity and spin deviations exactly ...
    v_old = np.column_stack([st["ux"], st["uy"]]) * scene.walls.U / 2
    for name, new, old in (("v", v, v_old), ("omega", w[:, None], st["omega"][:, None])):
        a, b = _slab_moments(xy[:, 1], new), _slab_moments(xy[:, 1], old)
        assert a.keys() == b.keys()
        for s in a:
            assert a[s][0] == b[s][0]
            assert np.allclose(a[s][1], b[s][1], atol=1e-12) and np.allclose(a[s][2], b[s][2], atol=1e-12), name
    # ... so the energy is the same to round-off, and still each disk carries another disk's fluctuation
    assert 0.5 * np.sum(v**2) == pytest.approx(0.5 * np.sum(v_old**2), rel=1e-12)
    assert np.mean(np.all(np.isclose(v, v_old), axis=1)) < 0.2
    # another seed, another microstate of the same state
    _, v2, _ = state_start(scene, st, np.random.default_rng(10))
    assert not np.allclose(v2, v)


def test_a_run_from_a_configuration_continues_the_steady_state(steady_small, tmp_path):
    folder, values = steady_small
    scene = scene_mod.shipped("quick").with_values({**values, "initial.state": str(folder), "time.t_end": 8.0,
                                                    "time.seed": 9, "measure.snapshots": ""})
    deck = shear_deck(scene).text
    assert "read_data       initial.data add append" in deck and "velocity        mobile create" not in deck
    summary = run_scene(scene, tmp_path / "warm", progress=False)
    assert summary["status"] == "finished" and summary["N"] == 200
    src, new = Profiles.load(folder / "profiles.npz"), Profiles.load(tmp_path / "warm" / "profiles.npz")
    # its first window is the source's last one's state: the same band and temperature, within the window noise
    last, first = src.t_start >= 36.0 - 1e-9, slice(0, 1)
    bulk = np.abs(src.y) < 12.0 - 2.0
    for name, tol in (("nu", 0.06), ("theta", 0.03)):
        a = smoothed(np.nan_to_num(np.nanmean(getattr(src, name)[last], axis=0)), 1.0, 5.0)[bulk]
        b = smoothed(np.nan_to_num(np.nanmean(getattr(new, name)[first], axis=0)), 1.0, 5.0)[bulk]
        assert np.max(np.abs(a - b)) < tol, name


def test_a_configuration_the_scene_cannot_start_from_is_refused(steady_small, tmp_path):
    folder, values = steady_small
    base = scene_mod.shipped("quick").with_values(values)
    (tmp_path / "empty").mkdir()
    (tmp_path / "bad.npz").write_text("not a state")
    for given, why in (("nowhere", "no such configuration"), (str(tmp_path / "empty"), "has no snapshots.npz"),
                       (str(tmp_path / "bad.npz"), "is not a snapshots or state"),
                       (str(folder / "profiles.npz"), "lacks")):
        with pytest.raises(SceneError, match=f"initial.state = .*{why}"):
            base.with_values({"initial.state": given})
    with pytest.raises(SceneError, match="holds 200 disks; particles.n = 150"):
        base.with_values({"initial.state": str(folder), "particles.n": 150})
    with pytest.raises(SceneError, match="box.height"):
        base.with_values({"initial.state": str(folder), "box.height": 30.0})
    with pytest.raises(SceneError, match="one source"):
        base.with_values({"initial.state": str(folder), "initial.profile": "paper-rotational"})


def test_a_shipped_configuration_is_the_runs_last_frame(steady_small, tmp_path):
    """analysis/warm/ship_states.py writes a seed's last frame in the compact form the package ships; read back,
    it is that frame (velocities to float32) with the run's channel and wall speed."""
    import importlib.util

    from shearstudy.states import load_state

    folder, values = steady_small
    seed_dir = tmp_path / "rotational-seed3"
    folder_copy = __import__("shutil").copytree(folder, seed_dir)
    spec = importlib.util.spec_from_file_location("ship_states", ANALYSIS / "warm" / "ship_states.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    path = mod.ship(folder_copy, tmp_path / "states", "test")
    assert path.name == "paper-rotational-seed3.npz"
    a, b = load_state(str(path)), load_state(str(folder))
    assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["y"], b["y"])
    for k in ("ux", "uy", "omega"):
        assert np.allclose(a[k], b[k], rtol=1e-6, atol=1e-7)
    assert (a["L"], a["height"], a["U"], a["t"]) == (b["L"], b["height"], 1.0, b["t"])
    # a scene of the run's own N and channel starts from it
    scene = scene_mod.shipped("quick").with_values({**values, "initial.state": str(path)})
    assert scene.initial.state == str(path)


def test_kept_velocities_continue_the_configuration(steady_small):
    """``initial.velocities = "kept"``: every disk starts with the velocity and spin the configuration stored (its
    trajectory continued, to the file's precision); without a configuration the field is refused."""
    from shearstudy.dem.initial import state_start
    from shearstudy.states import load_state

    folder, values = steady_small
    scene = scene_mod.shipped("quick").with_values({**values, "initial.state": str(folder),
                                                    "initial.velocities": "kept"})
    st = load_state(str(folder))
    xy, v, w = state_start(scene, st, np.random.default_rng(9))
    assert np.array_equal(v, np.column_stack([st["ux"], st["uy"]]) * scene.walls.U / 2)
    assert np.array_equal(w, st["omega"] * scene.walls.U / st["U"])
    assert "each with its stored velocity" in shear_deck(scene).text
    with pytest.raises(SceneError, match="initial.velocities = 'kept'.*initial.state"):
        scene_mod.shipped("quick").with_values({"initial.velocities": "kept"})
