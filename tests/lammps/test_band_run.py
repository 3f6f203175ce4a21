"""The band measurement (measure.band) in a box too short for the default centreline fit.

At ν̄ = 0.35 the quick scene's box is L ≈ 22σ long: four 6σ columns, which resolve one Fourier mode of the
centreline, not the default three (the ν̄ sweep of the local constitutive test stopped there at its first
sample).  A real run must finish with the band measurement on, and in such a box the centreline fit with the
modes the box resolves must still find a band and its tilt."""

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem import band as band_mod
from shearstudy.dem.run import run_scene
from shearstudy.runfolder import RunFolder


def test_a_run_with_the_band_measurement_in_a_short_box_finishes(tmp_path):
    s = scene_mod.shipped("quick").with_values({"box.nubar": 0.35, "time.t_end": 6.0, "measure.window": 2.0,
                                                "measure.band": True})
    assert s.length < (2 * band_mod.DEFAULTS["modes"] + 1) * band_mod.DEFAULTS["column"]
    assert band_mod.resolvable_modes(s.length) == 1
    run_scene(s, tmp_path / "run", progress=False)
    rf = RunFolder(tmp_path / "run")
    assert rf.summary()["status"] == "finished"
    line = np.load(tmp_path / "run" / "band_line.npz", allow_pickle=False)
    assert line["t"].size == rf.timeseries()["t"].size  # one centreline per sample


def test_centreline_of_a_tilted_band_in_a_short_box():
    """A band of 600 disks, 4σ thick, whose centre follows 3 + 2 cos(2πx/L) in a 22σ box: one mode recovers
    its mean height and amplitude."""
    rng = np.random.default_rng(5)
    L, H = 22.4, 30.0
    x = rng.uniform(0, L, 600)
    y = 3.0 + 2.0 * np.cos(2 * np.pi * x / L) + rng.uniform(-2.0, 2.0, x.size)
    gas_x, gas_y = rng.uniform(0, L, 60), rng.uniform(-H / 2 + 1, H / 2 - 1, 60)
    cl = band_mod.centreline(np.r_[x, gas_x], np.r_[y, gas_y], L, H, modes=band_mod.resolvable_modes(L))
    assert cl.has_band
    assert cl.mean == pytest.approx(3.0, abs=0.5) and cl.amplitude == pytest.approx(2.0, abs=0.6)


def test_a_run_with_every_local_measurement_in_the_band_frame_finishes(tmp_path):
    """Stress, dissipation and band on together: the deck's band-frame lines run in LAMMPS, and a gas with no
    band yet (this short run) writes no band-frame window rather than windows of a frame that does not exist."""
    from shearstudy.runfolder import DISSIPATION_BAND_PROFILES, STRESS_BAND_PROFILES, STRESS_PROFILES

    s = scene_mod.shipped("quick").with_values({"box.nubar": 0.35, "time.t_end": 4.0, "measure.window": 2.0,
                                                "measure.band": True, "measure.stress": True,
                                                "measure.dissipation": True})
    run_scene(s, tmp_path / "run", progress=False)
    rf = RunFolder(tmp_path / "run")
    assert rf.summary()["status"] == "finished"
    line = np.load(tmp_path / "run" / "band_line.npz", allow_pickle=False)
    assert not np.any(line["has_band"] > 0)
    assert rf.file(STRESS_PROFILES).exists()
    assert not rf.file(STRESS_BAND_PROFILES).exists() and not rf.file(DISSIPATION_BAND_PROFILES).exists()


def test_band_frame_dissipation_bins_each_pair_at_its_midpoints_distance_from_the_centreline(tmp_path):
    """Colliding disks in real LAMMPS through the Dissipation measurement, with a tilted centreline: the
    band-frame slabs hold the same pairs' power as the x-averaged ones (their sums agree), each pair in the
    slab of its midpoint's ỹ computed by hand."""
    from shearstudy.dem import deck
    from shearstudy.dem.measurements import Frame, RunContext
    from shearstudy.dem.measurements.dissipation import Dissipation
    from shearstudy.dem.measurements.windows import load
    from shearstudy.dem.sampling import gather
    from shearstudy.runfolder import DISSIPATION_BAND_PROFILES
    from small_systems import disks

    s = scene_mod.shipped("quick").with_values({
        "box.height": 10.0, "particles.n": 6, "box.nubar": 0.02, "measure.sample_every": 1, "measure.blocks": 2,
        "measure.band": True, "measure.dissipation": True, "contact.tangential": False})
    xy = [(2.0, -0.3), (2.5, 0.45), (9.0, 2.0), (9.9, 2.3), (15.0, -2.0), (15.4, -1.2)]
    v = [(0.2, 0.3), (-0.2, -0.3), (0.4, 0.0), (-0.4, 0.1), (0.0, 0.5), (0.1, -0.5)]
    cl = band_mod.Centreline.from_modes(0.4, [-1.5j, 0.3], s.length, s.box.height)
    lc = deck.lammps_contact(s)
    lmp = disks(s, xy, v, pair=f"pair_style gran/hooke {lc.Kn!r} 0 {lc.gamma_n!r} 0 0 0",
                extra=deck.dissipation_lines(s))
    m = Dissipation(RunContext(lmp=lmp, scene=s, folder=RunFolder(tmp_path), root=True))
    try:
        m.prepare(None)
        lmp.command("run 1 post no")
        x, vel = gather(lmp, "x", 1, 3), gather(lmp, "v", 1, 3)
        frame = Frame(step=1, t=0.0, x=x, v=vel, omega=None, mobile=np.ones(len(xy), bool))
        frame.derived["centreline"] = cl
        m.sample(frame)
        m.close_window(0.0, 1.0)
        m.save()
        m.conclude()
    finally:
        lmp.close()
    lab = np.load(tmp_path / "dissipation.npz", allow_pickle=False)
    band = load(tmp_path / DISSIPATION_BAND_PROFILES)
    assert band["meta"]["frame"] == "band"
    assert np.sum(band["D"][0]) == pytest.approx(np.sum(lab["D"][0]), rel=1e-12)
    assert np.sum(band["D"][0]) > 0
    acc = band_mod.BandFrameAccumulator(s.box.height, s.length, bin=s.measure.bin)
    expect = np.zeros(band["D"][0].size)
    for i, j in ((0, 1), (2, 3), (4, 5)):
        mid = 0.5 * (x[i, :2] + x[j, :2])
        n = (x[i, :2] - x[j, :2]) / np.hypot(*(x[i, :2] - x[j, :2]))
        vn = np.dot(vel[i, :2] - vel[j, :2], n)
        power = 0.5 * lc.gamma_n * vn * vn / s.units.power  # m_eff = m/2
        yt = acc.ytilde(mid[:1], mid[1:], cl)[0]
        expect[np.searchsorted(band["y_edges"], yt, side="right") - 1] += power
    assert np.allclose(band["D"][0], expect, rtol=1e-9, atol=1e-12 * expect.max())
    assert np.sum(band["area"][0]) == pytest.approx(s.length * s.box.height, rel=1e-9)


def test_the_band_frame_momentum_balance_closes_across_the_moving_curves(tmp_path):
    """A band placed by a warm start (N = 400, Δ = 30σ, a dense central layer that moves and spreads): across the
    curves ỹ = const the flux with what their moves relabel, plus the change of the content between them, equals
    the walls' stresses slab by slab (docs/physics.md §8); without the storage term it does not."""
    from shearstudy.profiles import Profiles
    from shearstudy.study import local

    H = 30.0
    edges = np.linspace(-H / 2, H / 2, 31)
    y = 0.5 * (edges[1:] + edges[:-1])
    nu = 0.03 + 0.7 * np.exp(-y**2 / (2 * 2.0**2))
    nu *= 0.15 / nu.mean()
    Profiles(y_edges=edges, t_start=np.array([0.0]), t_end=np.array([1.0]), nu=nu[None], ux=0.9 * np.tanh(y / 6)[None],
             uy=np.zeros((1, y.size)), theta=(0.05 * np.abs(y) / 15)[None]).save(tmp_path / "band.npz")
    s = scene_mod.shipped("quick").with_values({
        "particles.n": 400, "box.height": H, "box.nubar": 0.15, "contact.target_e": 0.6,
        "initial.profile": str(tmp_path / "band.npz"), "time.t_end": 10.0, "measure.window": 1.0,
        "measure.band": True, "measure.stress": True})
    run_scene(s, tmp_path / "run", progress=False)
    line = np.load(tmp_path / "run" / "band_line.npz", allow_pickle=False)
    assert np.all(line["has_band"][1:] > 0)  # a band in every sample after the first window
    sr = local.steady_run(tmp_path / "run", 1.0, frame="band")
    mb = local.momentum_balance([sr])
    assert mb.pxy_rms_over_err < 2.0 and mb.pyy_rms_over_err < 2.0, (mb.pxy_rms_over_err, mb.pyy_rms_over_err)
    assert mb.pxy_storage_rms > 2 * mb.pxy_residual_rms  # the content between the curves moved: S matters
    # the balance stands on the curves inside the channel in every window, and on all of them
    st = np.load(tmp_path / "run" / "stress-band.npz")
    w = st["t_start"] >= 1.0 - 1e-9
    inside = np.all(np.isfinite(st["Fxy_curve"][w]) & np.isfinite(st["Mx_split"][w]), axis=0)
    k = np.searchsorted(st["y_edges"], 0.5 * (sr.y_edges[:-1] + sr.y_edges[1:])) - 1
    assert np.array_equal(np.isfinite(sr.Fxy + sr.Sxy), inside[k])
    assert inside[k].sum() >= 10 and not inside.all()  # some curves leave the channel in some window
