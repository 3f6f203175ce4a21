"""The new measurements (snapshots, direct dissipation) on small real runs, and the ensemble/steadiness/Bagnold analysis."""

import math

import numpy as np
import pytest

from shearstudy.theory import kinetic

from shearstudy import scene as scene_mod
from shearstudy.errors import SceneError
from shearstudy.profiles import Profiles
from shearstudy.dem.run import run_scene
from shearstudy.study import measurements as dem


@pytest.fixture(scope="module")
def frictionless(tmp_path_factory):
    out = tmp_path_factory.mktemp("diss")
    s = scene_mod.shipped("quick").with_values({
        "contact.tangential": False, "time.t_end": 20.0, "measure.sample_every": 10, "measure.window": 2.0,
        "measure.dissipation": True, "measure.snapshots": "1, 10.5"})
    run_scene(s, out, force=True, progress=False)
    return dem.load_run(out)


def test_direct_dissipation_closes_the_energy_balance(frictionless):
    """Frictionless: wall power − d(E_kin + E_el)/dt equals the sampled normal-dashpot power."""
    r = frictionless
    ts, ds = r.ts, r.dissipation
    k = ts["t"] > 5.0
    dt = ts["t"][1] - ts["t"][0]
    U = r.scene.walls.U
    P = -(ts["fx_top"] - ts["fx_bot"]) * U / 2 * r.scene.time_unit / (0.5 * U * U)
    E = ts["E"] + ds["E_el"]
    work = P[k].sum() * dt - (E[k][-1] - E[k][0])
    D = (ds["D_pp"] + ds["D_pw"])[k].sum() * dt
    assert D > 0 and work == pytest.approx(D, rel=0.04)
    assert ds["n_pw"].sum() > 0 and ds["n_pp"].sum() > 0
    # the per-slab profile sums to the bulk series (same samples, window means)
    prof = r.dissipation_profiles
    assert prof["D"].shape == (10, 30)
    assert prof["D"].sum(axis=1).mean() == pytest.approx(ds["D_pp"].mean(), rel=1e-9)
    eb = dem.energy_balance(r, 5.0)
    assert abs(eb["residual"]) < 3 * eb["residual_err"] + 0.05 * eb["dissipation"]


def test_snapshots_are_the_sampled_state(frictionless):
    r = frictionless
    s = r.snapshots
    # the asked-for times, then the run's last frame
    assert list(s["t"]) == [1.0, 10.5, 20.0] and list(s["label"]) == ["t", "t", "end"] and s["x"].shape == (3, 300)
    assert np.all(np.abs(s["y"]) < r.scene.wall_y)
    for j, t in enumerate(s["t"]):  # E = Σ (c/U)² = Σ (u_x² + u_y²)/4 without rotation
        row = int(np.argmin(np.abs(r.ts["t"] - t)))
        assert np.sum(s["ux"][j] ** 2 + s["uy"][j] ** 2) / 4 == pytest.approx(r.ts["E"][row], rel=1e-9)


def test_wall_stress_matches_the_kinetic_pressure(frictionless):
    """p from the wall forces (π F/(L U²)) against Σ p(ν)θ of the measured profiles: the unit conversion."""
    r = frictionless
    st = dem.wall_stresses(r, 5.0)
    prof = dem.ensemble([r], 6.0, 20.0)
    bulk = np.abs(prof.y) < 10
    p_local = kinetic.p(prof.nu[0][bulk], 0.885) * prof.theta[0][bulk]
    assert st["p"] == pytest.approx(float(np.mean(p_local)), rel=0.3)
    assert st["tau"] < 0 and abs(st["fx_net"]) < 3 * st["fx_net_err"] + 0.05 * abs(st["tau"])


def test_snapshot_times_are_validated():
    with pytest.raises(SceneError, match="measure.snapshots"):
        scene_mod.shipped("quick").with_values({"measure.snapshots": "10, soon"})


def _synthetic(n_windows, drift, seed, width=1.0):
    rng = np.random.default_rng(seed)
    edges = np.linspace(-10, 10, 21)
    y = 0.5 * (edges[1:] + edges[:-1])
    t0 = np.arange(n_windows) * width
    base = 0.2 + 0.1 * np.cos(np.pi * y / 20)
    nu = base + drift * (t0[:, None] / t0[-1]) + 0.01 * rng.standard_normal((n_windows, y.size))
    theta = 1.0 + 0.01 * rng.standard_normal((n_windows, y.size))
    zeros = np.zeros((n_windows, y.size))
    return Profiles(y_edges=edges, t_start=t0, t_end=t0 + width, nu=nu, ux=zeros + y / 10, uy=zeros, theta=theta,
                    nu_err=np.full_like(nu, 0.01), theta_err=np.full_like(nu, 0.01))


class _R:  # the two attributes of dem.Run the profile functions use
    def __init__(self, prof, seed):
        self.profiles, self.seed = prof, seed
        self.scene = scene_mod.shipped("quick")

    @property
    def t_end(self):
        return float(self.profiles.t_end[-1])


def test_ensemble_error_is_the_seed_scatter():
    runs = [_R(_synthetic(40, 0.0, k), k) for k in range(4)]
    e = dem.ensemble(runs, 10.0, 30.0)
    per = np.array([dem.average_windows(r.profiles, (r.profiles.t_start >= 10) & (r.profiles.t_end <= 30))["nu"]
                    for r in runs])
    assert np.allclose(e.nu[0], per.mean(axis=0)) and np.allclose(e.nu_err[0], per.std(axis=0, ddof=1) / 2)
    # 20 windows of noise 0.01 each: the seed mean scatters by about 0.01/sqrt(20)
    assert np.median(e.nu_err[0]) == pytest.approx(0.01 / math.sqrt(20) / 2, rel=0.5)


def test_profile_at_a_time_with_windows_longer_than_its_width():
    """10-unit windows (the -fast presets) have none inside t = 20 ± 4: the profile at t = 20 is then the
    seed mean over the windows that overlap it, [10, 20] and [20, 30]; 2-unit windows keep the ones inside."""
    long = [_R(_synthetic(40, 0.1, k, width=10.0), k) for k in range(3)]
    p = dem.snapshot_profiles(long, 20.0, 8.0)
    per = [dem.average_windows(r.profiles, (r.profiles.t_start >= 10) & (r.profiles.t_end <= 30))["nu"] for r in long]
    assert (p.t_start[0], p.t_end[0]) == (10.0, 30.0) and np.allclose(p.nu[0], np.mean(per, axis=0))
    short = [_R(_synthetic(40, 0.1, k, width=2.0), k) for k in range(3)]
    q = dem.snapshot_profiles(short, 20.0, 8.0)
    assert (q.t_start[0], q.t_end[0]) == (16.0, 24.0)


def test_steadiness_criterion_separates_stationary_from_drifting():
    still = [_R(_synthetic(60, 0.0, k), k) for k in range(3)]
    moving = [_R(_synthetic(60, 0.2, k), k) for k in range(3)]
    a = dem.steady_start(still, t_min=0.0, block=15.0)
    b = dem.steady_start(moving, t_min=0.0, block=15.0)
    assert a["steady"] and a["t_steady"] == 0.0
    assert not b["steady"] and all(c["chi2"] > 2 for c in b["checks"])


def test_block_mean_error_of_white_noise():
    x = np.random.default_rng(3).standard_normal(10000)
    m, e = dem.block_mean(x)
    assert e == pytest.approx(0.01, rel=0.5) and abs(m) < 4 * e


def test_bagnold_spread():
    uniform = _synthetic(2, 0.0, 0)
    assert dem.bagnold(uniform.select([0]), -0.01)["B_spread"] == pytest.approx(1.0)  # smoothing keeps a line
    cubic = uniform.select([0])
    cubic.ux[0] = (cubic.y / 10) ** 3 + 0.1 * cubic.y / 10
    b = dem.bagnold(cubic, -0.01, bulk=9.0, smooth=1)
    y = cubic.y[np.abs(cubic.y) <= 9.0]
    gd = 3 * (y / 10) ** 2 / 10 + 0.01  # exact; central differences add h² u‴/6 = 0.001 everywhere
    assert b["B_spread"] == pytest.approx(((gd.max() + 0.001) / (gd.min() + 0.001)) ** 2, rel=1e-6)
    assert b["gdot_range"][0] == pytest.approx(gd.min() + 0.001, rel=1e-6)


@pytest.mark.full  # a second 20-unit dissipation run; the frictionless one above stays in the default suite
def test_tangential_loss_closes_the_frictional_energy_balance(tmp_path):
    """With friction: wall power − d(E_kin + E_rot + E_el)/dt equals the normal-dashpot plus the tangential
    loss, both measured contact by contact (the tangential part alone is a sizeable share)."""
    s = scene_mod.shipped("quick").with_values({  # (sampled every 20 steps, the balance closes to within 3 %)
        "time.t_end": 20.0, "measure.sample_every": 20, "measure.window": 2.0, "measure.dissipation": True})
    run_scene(s, tmp_path / "run", force=True, progress=False)
    r = dem.load_run(tmp_path / "run")
    ts, ds = r.ts, r.dissipation
    k = ts["t"] > 5.0
    dt = ts["t"][1] - ts["t"][0]
    U = r.scene.walls.U
    P = -(ts["fx_top"] - ts["fx_bot"]) * U / 2 * r.scene.time_unit / (0.5 * U * U)
    E = ts["E"] + ds["E_el"]
    work = P[k].sum() * dt - (E[k][-1] - E[k][0])
    normal = (ds["D_pp"] + ds["D_pw"])[k].sum() * dt
    tangential = (ds["Dt_pp"] + ds["Dt_pw"])[k].sum() * dt
    assert tangential > 0.1 * normal
    assert work == pytest.approx(normal + tangential, rel=0.05)
    assert abs(work - normal) > 0.05 * work  # the normal dashpot alone does not close it
