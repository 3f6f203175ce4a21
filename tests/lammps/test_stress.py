"""The local stress and heat-flux measurement (measure.stress) against values computed by hand.

Small configurations are built in real LAMMPS with the shear decks' own stress lines
(``deck._stress_lines``) and fed through the measurement class the worker uses, so the numbers tested are
the ones a run writes.  Hand values: Hooke forces K_n δ n of static overlaps (no damping, no tangential
history), the Irving–Kirkwood slab form (each contact's F ⊗ r shared by the fraction of its branch inside a
slab), and the kinetic moments of free disks.
"""

import math

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.engine import new_lammps
from shearstudy.dem.measurements.protocol import Frame, RunContext
from shearstudy.dem.band import BandFrameAccumulator, Centreline
from shearstudy.dem.measurements.stress import Stress, StressBand
from shearstudy.dem.measurements.windows import load
from shearstudy.dem.sampling import gather
from shearstudy.runfolder import RunFolder
from small_systems import KN, disks, needs_plugin


def _scene(height=6.0, band=False, compiled=False):
    # sample_every = 1, so one step's forces are one sample; tangential forces off for pure Hooke
    return scene_mod.shipped("quick").with_values({
        "measure.band": band, "measure.compiled": compiled, "box.height": height, "particles.n": 4, "box.nubar": 0.01, "time.t_end": 0.002, "measure.window": 0.002,
        "measure.sample_every": 1, "measure.blocks": 2, "measure.stress": True, "contact.eta_n": 0.0,
        "contact.eta_t": 0.0, "contact.tangential": False, "measure.contacts": False, "measure.wall_forces": False})


def _measure(s, lmp, tmp_path, steps=2, centreline=None):
    """Run ``steps`` samples of one step each through the Stress measurement (the band-frame one binned in
    ``centreline``, handed to it as the frame's fitted centreline); return its one window."""
    ctx = RunContext(lmp=lmp, scene=s, folder=RunFolder(tmp_path), root=True)
    m = Stress(ctx) if centreline is None else StressBand(ctx)
    m.prepare(None)
    n = gather(lmp, "x", 1, 3).shape[0]
    frame = None
    if centreline is not None:  # the sample before the first interval: it sets the frame in LAMMPS
        steps += 1
        lmp.command("run 0 post no")
    first = True
    for k in range(steps):
        if frame is not None or centreline is None:
            lmp.command(f"run 1 pre {'yes' if first else 'no'} post no")
            first = False
        frame = Frame(step=k + 1, t=0.0, x=gather(lmp, "x", 1, 3), v=gather(lmp, "v", 1, 3), omega=None,
                      mobile=np.ones(n, bool))
        if centreline is not None:
            frame.derived["centreline"] = centreline
        m.sample(frame)
    m.close_window(0.0, 1.0)
    m.save()
    return load(tmp_path / m.path)


def _measure_disks(s, xy, v, tmp_path):
    """The stress measurement's one window of disks at ``xy`` moving with ``v`` (two samples of one step)."""
    lmp = disks(s, xy, v)
    try:
        return _measure(s, lmp, tmp_path, steps=2)
    finally:
        lmp.close()


def _hand_ik(xy, edges, L, coord=None):
    """Irving–Kirkwood slab stress of Hooke contacts, by hand: (P_xy with F_x r_y, P_yy, P_xx), force/length.

    ``coord`` maps the disks to the coordinate the slabs are cut in (default y): each contact's force is
    shared along its branch's extent in that coordinate."""
    xy = np.asarray(xy, float)
    yq = xy[:, 1] if coord is None else coord(xy)
    out = np.zeros((3, edges.size - 1))
    half = np.zeros((3, edges.size - 1))  # the same r ⊗ F split half to each partner's slab
    for i in range(len(xy)):
        for j in range(i + 1, len(xy)):
            r = xy[i] - xy[j]
            d = math.hypot(*r)
            if d >= 1.0:
                continue
            F = KN * (1.0 - d) * r / d  # on i from j
            dq = yq[i] - yq[j]
            w = np.array([F[0] * dq, F[1] * dq, F[0] * r[0]])
            lo, hi = sorted((yq[i], yq[j]))
            for k in range(edges.size - 1):
                a, b = max(lo, edges[k]), min(hi, edges[k + 1])
                if b > a:
                    out[:, k] += w * (b - a) / (hi - lo)
            for y in (yq[i], yq[j]):
                half[:, np.searchsorted(edges, y, side="right") - 1] += 0.5 * np.array([F[0] * r[1], F[1] * r[1],
                                                                                       F[0] * r[0]])
    h = np.diff(edges)
    return out / (L * h), half / (L * h)


#: both ways the deck sums the stress: LAMMPS atom-style variables, and shearstudy's compiled plugin
SUMS = [pytest.param(False, id="variables"), pytest.param(True, id="compiled", marks=needs_plugin)]


@pytest.mark.parametrize("compiled", SUMS)
@pytest.mark.parametrize("xy", [
    [(2.0, -0.3), (2.5, 0.45)],  # two disks, branch crossing the slab edge at y = 0
    [(2.0, -0.3), (2.5, 0.45), (3.3, 0.2)],  # three disks, two contacts
    [(2.0, 0.2), (2.9, 0.6)],  # one contact inside one slab
])
def test_collisional_stress_is_the_irving_kirkwood_slab_form(xy, compiled, tmp_path):
    s = _scene(compiled=compiled)
    lmp = disks(s, [(x, y) for x, y in xy])
    try:
        res = _measure(s, lmp, tmp_path)
    finally:
        lmp.close()
    edges = res["y_edges"]
    ik, half = _hand_ik(xy, edges, s.length)
    unit = s.units.stress
    assert np.allclose(res["Pxy_c"][0] * unit, ik[0], atol=1e-9 * KN)
    assert np.allclose(res["Pyy_c"][0] * unit, ik[1], atol=1e-9 * KN)
    # P_xx comes from the per-atom virial: half of each contact to each partner's slab
    assert np.allclose(res["Pxx_c"][0] * unit, half[2], atol=1e-9 * KN)
    assert ik[1].sum() == pytest.approx(half[1].sum(), rel=1e-12)  # both share the same total
    # method of planes at the slab edges: the force across each plane, per length
    crossing = res["Pyy_plane"][0] * unit
    for k, Y in enumerate(edges):
        expect = 0.0
        for i in range(len(xy)):
            for j in range(len(xy)):
                r = np.subtract(xy[i], xy[j])
                d = math.hypot(*r)
                if i != j and d < 1.0 and xy[j][1] < Y < xy[i][1]:
                    expect += KN * (1.0 - d) * r[1] / d / s.length
        assert crossing[k] == pytest.approx(expect, abs=1e-9 * KN)
    assert np.nanmax(np.abs(res["Pxy_k"][0])) < 1e-15  # static disks (dt = 1e-12): no kinetic stress


def _ytilde(cl):
    """The band frame's coordinate by hand: the normal distance (y − y_c)/√(1 + y_c′²)."""
    def coord(xy):
        yc, dy = cl.evaluate_with_slope(xy[:, 0])
        return (xy[:, 1] - yc) / np.sqrt(1.0 + dy**2)
    return coord


@pytest.mark.parametrize("compiled", SUMS)
@pytest.mark.parametrize("modes", [[], [-0.8j], [0.5, 0.3 + 0.2j]], ids=["flat", "sine", "two-modes"])
def test_band_frame_collisional_stress_is_the_slab_form_in_the_distance_from_the_centreline(modes, compiled,
                                                                                            tmp_path):
    """The deck's band frame (atom variables, or the compiled plugin) against the slab form computed by hand
    in ỹ: each contact's force shared along its branch's extent in ỹ (P_xy, P_yy), half of each r ⊗ F to each
    partner's ỹ slab (P_xx)."""
    s = _scene(height=10.0, band=True, compiled=compiled)
    xy = [(2.0, -0.3), (2.5, 0.45), (3.3, 0.2), (20.0, 0.9), (20.6, 1.6)]
    cl = Centreline.from_modes(0.37, modes, s.length, s.box.height)
    lmp = disks(s, xy)
    try:
        res = _measure(s, lmp, tmp_path, centreline=cl)
    finally:
        lmp.close()
    edges = res["y_edges"]
    assert np.allclose(np.diff(edges), s.measure.bin) and abs(edges[0] / s.measure.bin - round(edges[0])) < 1e-12
    ik, half = _hand_ik(xy, edges, s.length, coord=_ytilde(cl))
    unit = s.units.stress
    got = np.isfinite(res["Pyy_c"][0])
    assert got.sum() >= 4 and np.all(ik[1][~got] == 0.0)  # every loaded slab is inside the channel
    assert np.allclose(res["Pxy_c"][0][got] * unit, ik[0][got], atol=1e-9 * KN)
    assert np.allclose(res["Pyy_c"][0][got] * unit, ik[1][got], atol=1e-9 * KN)
    assert np.allclose(res["Pxx_c"][0][got] * unit, half[2][got], atol=1e-9 * KN)
    assert np.abs(ik[1]).max() > 1.0  # the contacts load the slabs tested


def test_band_frame_follows_a_moving_disk_along_the_centreline_tangent_across_the_periodic_boundary(tmp_path):
    """Between samples LAMMPS continues each atom's centreline along its tangent: after the disks moved (one
    across x = L), its ỹ is (y − y_c(x₀) − y_c′(x₀)(x − x₀)) / √(1 + y_c′(x₀)²) with x unwrapped, within
    ½|y_c″|Δx² of the exact normal distance."""
    s = _scene(height=10.0, band=True)
    L = s.length
    xy, v = [(L - 0.3, 0.4), (5.0, -0.2)], [(2.0, 0.1), (-1.0, 0.3)]
    cl = Centreline.from_modes(0.3, [-0.8j, 0.2], L, s.box.height)
    lmp = disks(s, xy, v)
    ctx = RunContext(lmp=lmp, scene=s, folder=RunFolder(tmp_path), root=True)
    m = StressBand(ctx)
    try:
        m.prepare(None)
        lmp.command("timestep 0.01")
        lmp.command("run 0 post no")
        m._set_frame(cl)
        lmp.command("run 100 post no")  # 1 time unit: Δx = 2 and −1 σ
        ids = np.array(lmp.numpy.extract_atom("id")[:2])
        got = np.array(lmp.numpy.extract_fix("sbyt", 1, 1)[:2])[np.argsort(ids)]  # local order -> by ID
        x_end = gather(lmp, "x", 1, 3)
    finally:
        lmp.close()
    x0 = np.array([p[0] for p in xy])
    dx = np.array([p[0] for p in v])
    assert x_end[0, 0] < 2.0  # the first disk crossed the periodic boundary
    yc, slope = cl.evaluate_with_slope(x0)
    y = x_end[:, 1]
    assert got == pytest.approx((y - yc - slope * dx) / np.sqrt(1 + slope**2), abs=1e-9)
    exact = _ytilde(cl)(x_end[:, :2])
    k2 = (2 * np.pi / L) ** 2 * (0.8 + 4 * 0.2)  # a bound on |y_c″|
    assert np.all(np.abs(got - exact) <= 0.5 * k2 * dx**2 + 0.01)


def test_band_frame_slabs_that_leave_the_channel_are_not_reported(tmp_path):
    """A curve ỹ = const that leaves −Δ/2 ≤ y ≤ Δ/2 somewhere would cut the wall disks: its slabs are NaN."""
    s = _scene(height=10.0, band=True)
    cl = Centreline.from_modes(1.0, [-0.8j], s.length, s.box.height)
    lmp = disks(s, [(2.0, -0.3), (2.5, 0.45)])
    try:
        res = _measure(s, lmp, tmp_path, centreline=cl)
    finally:
        lmp.close()
    mid = 0.5 * (res["y_edges"][:-1] + res["y_edges"][1:])
    ok = np.isfinite(res["Pyy_c"][0])
    half = s.box.height / 2
    # the channel seen from the centreline: ỹ from about −Δ/2 − ȳ + A to Δ/2 − ȳ − A (A = 0.8, slopes small)
    assert np.all(mid[ok] > -half - 1.0 + 0.8 - 1) and np.all(mid[ok] < half - 1.0 - 0.8 + 1)
    assert ok.sum() == pytest.approx(s.box.height - 2 * 0.8, abs=2)


def test_band_frame_kinetic_stress_of_free_disks_by_hand(tmp_path):
    """Free disks in a tilted frame: P^k_ab = Σ m c_a c_b / (slab's accessible area), binned in ỹ."""
    s = _scene(height=10.0, band=True)
    xy = [(1.0, 0.3), (8.0, 0.5), (15.0, 0.6), (22.0, 0.4)]
    v = [(0.3, -0.2), (-0.1, 0.4), (0.5, 0.1), (0.2, -0.3)]
    cl = Centreline.from_modes(0.1, [-0.3j], s.length, s.box.height)
    lmp = disks(s, xy, v)
    try:
        res = _measure(s, lmp, tmp_path, steps=2, centreline=cl)
    finally:
        lmp.close()
    yt = _ytilde(cl)(np.array(xy))
    edges = res["y_edges"]
    k = np.searchsorted(edges, yt, side="right") - 1
    acc = BandFrameAccumulator(s.box.height, s.length, bin=s.measure.bin, span=-edges[0])
    area = acc.accessible_area(cl)
    for slab in set(k):
        c = np.array(v)[k == slab]
        c = c - c.mean(axis=0)
        assert res["Pyy_k"][0][slab] * s.units.stress == pytest.approx(np.sum(c[:, 1] ** 2) / area[slab], rel=1e-9)
        assert res["Pxy_k"][0][slab] * s.units.stress == pytest.approx(np.sum(c[:, 0] * c[:, 1]) / area[slab],
                                                                     rel=1e-9, abs=1e-15)
        assert res["nu"][0][slab] == pytest.approx((k == slab).sum() * math.pi / 4 / area[slab], rel=1e-12)


def test_half_split_differs_from_the_slab_form_where_a_branch_crosses_a_slab_edge(tmp_path):
    """Why P_xy, P_yy use the exact route: binned stress/atom puts half of a crossing contact in each slab."""
    xy = [(2.0, -0.3), (2.5, 0.45)]
    ik, half = _hand_ik(xy, np.linspace(-3, 3, 7), _scene().length)
    k = 2  # the slab holding the lower disk: IK gets 0.3/0.75 of the branch, the half split 1/2
    assert ik[1][k] == pytest.approx(half[1][k] * 0.3 / 0.75 / 0.5, rel=1e-12)
    assert abs(ik[1][k] - half[1][k]) > 0.1 * abs(ik[1][k])


def test_kinetic_stress_and_heat_flux_of_free_disks_by_hand(tmp_path):
    """Four disks far apart in one slab: P^k_ab = Σ m c_a c_b/(L h), q^k_y = Σ ½ m |c|² c_y/(L h)."""
    s = _scene()
    xy = [(1.0, 0.3), (4.0, 0.5), (7.0, 0.6), (10.0, 0.4)]
    v = [(0.3, -0.2), (-0.1, 0.4), (0.5, 0.1), (0.2, -0.3)]
    res = _measure_disks(s, xy, v, tmp_path)
    V = np.array(v)
    c = V - V.mean(axis=0)
    k = int(np.searchsorted(res["y_edges"], 0.45, side="right") - 1)
    area = s.length * 1.0
    assert res["Pxy_k"][0][k] * s.units.stress == pytest.approx(np.sum(c[:, 0] * c[:, 1]) / area, rel=1e-9)
    assert res["Pyy_k"][0][k] * s.units.stress == pytest.approx(np.sum(c[:, 1] ** 2) / area, rel=1e-9)
    assert res["qy_k"][0][k] * s.units.heat_flux == pytest.approx(
        np.sum(0.5 * (c**2).sum(axis=1) * c[:, 1]) / area, rel=1e-9)
    # ν of four disks in one slab: 4 π/4 / (L h)
    assert res["nu"][0][k] == pytest.approx(math.pi / area, rel=1e-12)
    # the kinetic stress is the νθ/2 of Table I's ideal part: θ of Eq. (11) from the same velocities
    theta = 8 * 0.5 * np.mean((c**2).sum(axis=1)) / s.walls.U**2
    assert res["Pyy_k"][0][k] + res["Pxx_k"][0][k] == pytest.approx(res["nu"][0][k] * theta, rel=1e-9)


def test_pair_local_force_is_not_the_force_lammps_applies(tmp_path):
    """The rejected route: ``compute pair/local`` re-evaluates a frictional contact with end-of-step
    velocities, so its force differs from the one LAMMPS integrated; the per-atom forces the measurement
    sums are the applied ones."""
    rows = ["units lj", "dimension 2", "atom_style sphere", "atom_modify map array", "boundary f f p",
            "comm_modify vel yes", "region box block -5 5 -5 5 -0.5 0.5 units box", "create_box 1 box",
            "create_atoms 1 single 0 0 0 units box", "create_atoms 1 single 1.05 0.6 0 units box",
            "set type 1 diameter 1.0", "set type 1 mass 1.0", "pair_style gran/hooke/history 3000 750 6 3 0.2 1",
            "pair_coeff * *", "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes", "timestep 0.0008",
            "set atom 1 vx 0.5 vy 0.0", "set atom 2 vx -0.5 vy 0.0", "fix 1 all nve/sphere disc",
            "fix 2 all enforce2d", "compute pl all pair/local fx fy p1 p2", "run 0 post no"]
    lmp = new_lammps()
    worst = 0.0
    try:
        lmp.commands_string("\n".join(rows))
        for _ in range(400):
            lmp.command("run 1 pre no post no")
            pl = lmp.numpy.extract_compute("pl", 2, 2)
            if pl is None or len(np.atleast_2d(pl)) == 0:
                continue
            a = np.atleast_2d(np.array(pl))[0]
            f = gather(lmp, "f", 1, 3)[0, :2]
            if np.hypot(*f) > 5.0:
                worst = max(worst, float(np.hypot(a[0] + a[2] - f[0], a[1] + a[3] - f[1]) / np.hypot(*f)))
    finally:
        lmp.close()
    assert 1e-4 < worst < 0.05


def test_momentum_balance_holds_in_a_small_steady_run(tmp_path):
    """In a steady state P_xy(y) and P_yy(y) are uniform and equal to the stresses on both walls.

    A small, dense, strongly inelastic sheared gas (e = 0.8, no friction) is steady after a few time units;
    windows after t = 10 are averaged, errors from their scatter (walls: batch means).
    """
    from shearstudy import stats
    from shearstudy.dem.run import run_scene

    s = scene_mod.shipped("quick").with_values({
        "particles.n": 100, "box.height": 10.0, "box.nubar": 0.2, "contact.target_e": 0.8,
        "contact.tangential": False, "initial.theta": 0.3, "time.t_end": 60.0, "measure.window": 5.0,
        "measure.stress": True, "time.seed": 3})
    run_scene(s, tmp_path / "run", progress=False)
    folder = RunFolder(tmp_path / "run")
    d, ts = load(folder.file("stress.npz")), folder.timeseries()
    w, k = d["t_start"] >= 10.0, ts["t"] > 10.0
    to_stress = 1.0 / (s.units.stress * s.length)
    for name, col in (("Pxy", "fx"), ("Pyy", "fy")):
        prof = d[name][w]
        mean, err = prof.mean(axis=0), prof.std(axis=0, ddof=1) / math.sqrt(w.sum())
        top, top_err = stats.batch_means(to_stress * ts[col + "_top"][k])
        bot, bot_err = stats.batch_means(-to_stress * ts[col + "_bot"][k])
        assert abs(top - bot) < 3 * math.hypot(top_err, bot_err), (name, top, bot)  # both walls agree
        wall, wall_err = 0.5 * (top + bot), 0.5 * math.hypot(top_err, bot_err)
        z = (mean - wall) / np.hypot(err, wall_err)
        assert math.sqrt(np.mean(z**2)) < 2.0, (name, mean, wall)
        assert abs(wall) > 5 * wall_err  # a real, resolved stress


def test_collisional_heat_flux_is_taken_in_the_slabs_flow_frame(tmp_path):
    """A touching pair and two free disks in one slab: the channel-frame energy flux of the contact is
    J^c_y = ½ r_y F·(v_1 + v_2) (central force), and in the slab's flow frame q^c_y = ½ r_y F·(v_1 + v_2 − 2u)
    with u the slab's mean velocity; the kinetic energy flux and energy density in the channel frame are
    Σ ½m|v|²v_y and Σ ½m|v|² over L h (no spin here)."""
    s = _scene()
    xy = [(2.0, 0.3), (2.8, 0.6), (6.0, 0.5), (9.0, 0.4)]
    v = [(0.3, -0.2), (-0.1, 0.4), (0.5, 0.1), (0.2, -0.3)]
    res = _measure_disks(s, xy, v, tmp_path)
    X, V = np.array(xy), np.array(v)
    r = X[0] - X[1]
    d = math.hypot(*r)
    F = KN * (1.0 - d) * r / d  # on disk 1 from disk 2
    u = V.mean(axis=0)
    area = s.length * 1.0
    k = int(np.searchsorted(res["y_edges"], 0.45, side="right") - 1)
    J = 0.5 * r[1] * F @ (V[0] + V[1])
    q = 0.5 * r[1] * F @ (V[0] + V[1] - 2 * u)
    assert abs(J - q) > 0.1 * abs(J)  # the mean flow carries a real part of the channel-frame flux
    assert res["Jy_c"][0][k] * s.units.heat_flux == pytest.approx(J / area, rel=1e-6)
    assert res["qy_c"][0][k] * s.units.heat_flux == pytest.approx(q / area, rel=1e-6)
    v2 = (V**2).sum(axis=1)
    assert res["Jy_k"][0][k] * s.units.heat_flux == pytest.approx(np.sum(0.5 * v2 * V[:, 1]) / area, rel=1e-9)
    assert res["e"][0][k] * s.units.stress == pytest.approx(np.sum(0.5 * v2) / area, rel=1e-9)
    assert res["Jy"][0][k] == pytest.approx(res["Jy_k"][0][k] + res["Jy_c"][0][k])
