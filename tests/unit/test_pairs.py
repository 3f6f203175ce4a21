"""Pairs at contact in snapshots (shearstudy.study.local.pairs): hand-computed configurations, the ideal gas
(g = 1 at every distance) and uncorrelated Gaussian velocities (R₂ = R₃ = 1), the periodic boundary, the
extrapolation to contact, and slabs that leave the channel."""

import math

import numpy as np
import pytest

from shearstudy import lees_edwards
from shearstudy.dem.band import Centreline
from shearstudy.errors import InputError
from shearstudy.study.local import pairs

L, H = 100.0, 40.0
EDGES = np.arange(-10.0, 10.5, 2.0)  # ỹ-slabs 2σ wide


def test_one_approaching_pair_by_hand():
    # four disks at y = 0.3 (ỹ-slab [0, 2) and 1σ slab [0, 1)): A, B head-on at distance 1.005, C, D at rest far away
    x = np.array([10.0, 11.005, 50.0, 90.0])
    y = np.full(4, 0.3)
    u = 0.2
    vx = np.array([u, -u, 0.0, 0.0])
    s = pairs.snapshot_sums(x, y, vx, np.zeros(4), L, H, Centreline.flat(0.0, L, H), EDGES)
    k = 5  # the slab [0, 2)
    assert s.n_disks[k] == 4 and s.n_disks.sum() == 4
    assert s.area[k] == pytest.approx(2.0 * L)
    assert s.counts[k, 0] == 1 and s.counts.sum() == 1  # one pair, in the bin [1.00, 1.01)σ
    # mean flow 0; T = Σ½|c|²/(n − 1) = u²/3; g_n = −2u; 2T̄ = 2u²/3
    var = 2 * u * u / 3
    assert s.n_app[k] == 1
    assert s.s2[k] == pytest.approx(4 * u * u / var)  # = 6
    assert s.s3[k] == pytest.approx(8 * u**3 / (2 * math.sqrt(2 / math.pi) * var**1.5))
    # g of the first bin: 1 / (½ N n A), N = 4, n = 4/(2L), A = π(1.01² − 1)
    cp = pairs.combine_sums([s])
    a = math.pi * (1.01**2 - 1.0)
    assert cp.g_r[k, 0] == pytest.approx(1.0 / (0.5 * 4 * (4 / (2 * L)) * a))
    assert cp.nu[k] == pytest.approx(4 * math.pi / 4 / (2 * L))
    assert math.isnan(cp.R2[k]) and math.isnan(cp.g_contact[k])  # one pair is fewer than MIN_PAIRS


def test_a_receding_pair_is_counted_but_not_as_approaching():
    x = np.array([10.0, 11.005, 50.0, 90.0])
    s = pairs.snapshot_sums(x, np.full(4, 0.3), np.array([-0.2, 0.2, 0, 0]), np.zeros(4), L, H,
                            Centreline.flat(0.0, L, H), EDGES)
    assert s.counts.sum() == 1 and s.n_app.sum() == 0 and s.counts_in.sum() == 0


def test_a_pair_across_the_periodic_boundary_is_the_same_pair():
    x = np.array([10.0, 11.005, 50.0, 90.0])
    y, vx, vy = np.full(4, 0.3), np.array([0.2, -0.2, 0, 0]), np.zeros(4)
    a = pairs.snapshot_sums(x, y, vx, vy, L, H, Centreline.flat(0.0, L, H), EDGES)
    shift = L - 10.5  # A at 99.5, B across the boundary at 0.505
    b = pairs.snapshot_sums(np.mod(x + shift, L), y, vx, vy, L, H, Centreline.flat(0.0, L, H), EDGES)
    for name in ("counts", "n_app", "s2", "s3", "n_disks"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12)


def test_ideal_gas_with_gaussian_velocities_has_g_one_and_no_velocity_correlation():
    # uncorrelated positions (no excluded volume: g(r) = 1 at every r) and velocities (R₂ = R₃ = 1)
    rng = np.random.default_rng(7)
    n, sums = 40000, []
    for _ in range(4):
        x, y = rng.uniform(0, L, n), rng.uniform(-H / 2, H / 2, n)
        sums.append(pairs.snapshot_sums(x, y, rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), L, H,
                                        Centreline.flat(0.0, L, H), EDGES))
    cp = pairs.combine_sums(sums)
    ok = np.isfinite(cp.g_contact)
    assert ok.sum() == EDGES.size - 1
    for name in ("g_contact", "R2", "R3"):
        v, e = getattr(cp, name)[ok], getattr(cp, name + "_err")[ok]
        pull = (v - 1.0) / e
        assert np.all(np.abs(pull) < 4) and abs(np.mean(pull)) < 1.5, (name, v, e)
        assert np.all(e < 0.15)
    assert cp.nu == pytest.approx(np.full(EDGES.size - 1, n * math.pi / 4 / (L * H)), rel=0.05)


def test_contact_value_is_extrapolated_to_contact():
    # counts that follow g(r) = g0 exp(−k(r − σ)) exactly: the bins' g fall by a fifth per 0.01σ
    g0, k = 20.0, 20.0
    r_edges = 1.0 + np.arange(0.0, pairs.R_MAX + 1e-9, pairs.DR)
    n_disks, area = 500.0, 400.0
    shell = math.pi * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)
    # the exact bin average of exp(−k(r − 1)) weighted by r over each annulus
    rr = np.linspace(r_edges[:-1], r_edges[1:], 2001)
    mean_g = g0 * np.trapezoid(np.exp(-k * (rr - 1)) * rr, rr, axis=0) / np.trapezoid(rr, rr, axis=0)
    counts = mean_g * 0.5 * n_disks * (n_disks / area) * shell
    g_r, got, err = pairs._contact_value(counts, n_disks, area, r_edges)
    assert got == pytest.approx(g0, rel=0.01)
    assert g_r[0] < 0.92 * g0  # the first bin alone understates g(σ⁺)


def test_slabs_whose_curves_leave_the_channel_are_not_reported():
    cl = Centreline.from_modes(0.0, [-5j], L, H)  # y_c = 5 sin(2πx/L)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(0, L, 4000), rng.uniform(-H / 2, H / 2, 4000)
    edges = np.arange(-20.0, 20.5, 2.0)
    s = pairs.snapshot_sums(x, y, rng.normal(size=4000), rng.normal(size=4000), L, H, cl, edges)
    centres = 0.5 * (edges[1:] + edges[:-1])
    assert np.all(np.isnan(s.area[np.abs(centres) > 14]))  # 5σ amplitude + 1σ half-slab + the 20σ half-height
    assert np.all(np.isfinite(s.area[np.abs(centres) < 13]))
    cp = pairs.combine_sums([s], slab=2.0)
    assert np.all(np.isnan(cp.g_contact[np.abs(centres) > 14]))


# --- the Lees–Edwards box (pairs.box_snapshot_sums): the sheared images across the y boundary ---------------------

LX, LY, TILT, RATE = 30.0, 12.0, 7.3, 0.4  # box [σ], its xy tilt [σ], ∂_y u_x [velocity unit per σ]


def test_image_separation_by_hand():
    # j 0.2σ below the top, i 0.3σ above the bottom: the image of j one box down is at (x_j − tilt, y_j − L_y)
    dx, dy, dvx = lees_edwards.image_separation([5.0 - 2.0], [-5.7 - 5.8], [0.1], LX, LY, TILT, RATE)
    assert dy[0] == pytest.approx(-5.7 - (5.8 - LY))  # = 0.5
    assert dx[0] == pytest.approx(3.0 + TILT - LX * round((3.0 + TILT) / LX))  # 10.3 folded to 10.3
    assert dvx[0] == pytest.approx(0.1 + RATE * LY)  # j's image moves γ̇L_y slower: i gains it


def _box_pair(rate=RATE, tilt=TILT):
    """Two disks in contact (r = 1.005σ, branch at 60° from x) across the y boundary, approaching, and two far away."""
    r, phi = 1.005, math.radians(60.0)
    xj, yj = 4.0, 0.5 * LY - 0.1  # j just below the top
    xi, yi = xj - tilt + r * math.cos(phi), yj - LY + r * math.sin(phi)  # i next to j's image below
    c = 0.3  # i moves at −c along the branch relative to j's image (approaching), in the frame about the shear
    vj = np.array([rate * yj, 0.0])
    vi = vj - np.array([rate * LY, 0.0]) - c * np.array([math.cos(phi), math.sin(phi)]) \
        + np.array([rate * (yi - (yj - LY)), 0.0])  # the image's velocity, the mean shear across the branch, −c
    x = np.array([xi % LX, xj, 15.0, 25.0])
    y = np.array([yi, yj, 0.0, -2.0])
    vx = np.array([vi[0], vj[0], rate * 0.0, rate * -2.0])
    vy = np.array([vi[1], vj[1], 0.0, 0.0])
    return x, y, vx, vy, r, phi, c


def test_a_pair_across_the_sheared_boundary_by_hand():
    x, y, vx, vy, r, phi, c = _box_pair()
    s = pairs.box_snapshot_sums(x, y, vx, vy, LX, LY, TILT, RATE)
    assert s.n_disks[0] == 4 and s.area[0] == pytest.approx(LX * LY)
    assert s.counts.sum() == 1 and s.counts[0, 0] == 1  # the one pair, in [1.00, 1.01)σ
    assert s.n_app[0] == 1 and s.counts_in[0, 0] == 1
    # its true normal speed: −c plus the mean shear across the branch, γ̇ r_x r_y / r
    gn = -c + RATE * r * math.cos(phi) * math.sin(phi)
    cx = vx - RATE * y
    cx, cy = cx - cx.mean(), vy - vy.mean()
    two_T = float(np.mean(cx**2 + cy**2))
    assert s.s2[0] == pytest.approx(gn**2 / two_T, rel=1e-12)
    assert s.s3[0] == pytest.approx(abs(gn) ** 3 / (2 * math.sqrt(2 / math.pi) * two_T**1.5), rel=1e-12)
    # about the imposed shear (the channel's convention): the same pair, g_n = −c
    about = pairs.box_snapshot_sums(x, y, vx, vy, LX, LY, TILT, RATE, mean_shear=False)
    assert about.n_app[0] == 1 and about.s2[0] == pytest.approx(c**2 / two_T, rel=1e-12)
    np.testing.assert_array_equal(about.counts, s.counts)
    # without the image's x offset the two disks are not in contact
    assert pairs.box_snapshot_sums(x, y, vx, vy, LX, LY, 0.0, RATE).counts.sum() == 0


def test_moving_the_box_origin_across_the_sheared_boundary_changes_nothing():
    """Every disk moved up by 4σ, those that leave the top put back at the bottom by the Lees–Edwards rule
    (x − tilt, y − L_y, v_x − γ̇L_y), in a box now from −L_y/2 + 4σ to L_y/2 + 4σ: the same configuration, the
    same pairs and sums (the sums never ask where the box's boundary is, only its period and tilt)."""
    rng = np.random.default_rng(11)
    n = 600
    x, y = rng.uniform(0, LX, n), rng.uniform(-LY / 2, LY / 2, n)
    vx, vy = RATE * y + rng.normal(0, 0.3, n), rng.normal(0, 0.3, n)
    a = pairs.box_snapshot_sums(x, y, vx, vy, LX, LY, TILT, RATE)
    y2, x2, vx2 = y + 4.0, x.copy(), vx + RATE * 4.0  # the shear's flow moves with the origin
    out = y2 >= LY / 2
    x2[out], y2[out], vx2[out] = np.mod(x2[out] - TILT, LX), y2[out] - LY, vx2[out] - RATE * LY
    b = pairs.box_snapshot_sums(x2, y2, vx2, vy, LX, LY, TILT, RATE)
    assert a.counts.sum() > 50 and a.n_app[0] > 10
    for name in ("counts", "n_app", "n_disks"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    for name in ("s2", "s3", "q2", "q3"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-9)


def _sheared_ideal_gas_expectation(rate: float, s2: float):
    """R₂, R₃ of the approaching pairs of an ideal gas (uniform positions, Gaussian velocities of variance s2/2
    per component about the shear u_x = γ̇y) in the shell σ ≤ r < (1 + SHELL)σ: their normal speed is
    g_n = X + γ̇ r sinφ cosφ, X ~ N(0, s2), over r uniform in the annulus and φ uniform (the truncated Gaussian
    moments of Y = X + a below 0 by quadrature)."""
    from scipy.stats import norm

    s = math.sqrt(s2)
    r = np.sqrt(np.linspace(1.0, (1 + pairs.SHELL) ** 2, 41))[:, None]  # uniform in area
    phi = np.linspace(0, 2 * math.pi, 721, endpoint=False)[None, :]
    a = rate * r * np.sin(phi) * np.cos(phi)
    m = -a  # Z = −Y ~ N(m, s²) above 0
    p0 = norm.cdf(m / s)
    m2 = (m * m + s2) * p0 + m * s * norm.pdf(m / s)
    m3 = (m**3 + 3 * m * s2) * p0 + s * (m * m + 2 * s2) * norm.pdf(m / s)
    return float(m2.mean() / (p0.mean() * s2)), float(m3.mean() / (p0.mean() * 2 * math.sqrt(2 / math.pi) * s**3))


@pytest.mark.parametrize("rate", [0.0, 1.0])
def test_sheared_ideal_gas_has_g_one_and_the_shear_s_normal_speeds(rate):
    """An ideal gas in a short sheared box (a tenth of its pairs cross the y boundary): g(σ⁺) = 1, and R₂, R₃ those
    of uncorrelated Gaussian velocities plus the mean shear across each branch, 1 without shear (R₂ = 1.04 at
    γ̇σ = 0.6 √(2T)).  A missed image shift would leave out or misplace the pairs across the boundary (g below 1)
    and give them γ̇L_y = 7 √(2T) of relative speed (R₂ far above)."""
    rng = np.random.default_rng(5)
    n, lx, ly, sd = 40000, 4000.0, 10.0, math.sqrt(0.5)  # 2T = 2 sd² = 1
    sums = []
    for k in range(6):
        x, y = rng.uniform(0, lx, n), rng.uniform(-ly / 2, ly / 2, n)
        vx, vy = rate * y + rng.normal(0, sd, n), rng.normal(0, sd, n)
        sums.append(pairs.box_snapshot_sums(x, y, vx, vy, lx, ly, 333.3 * (k + 1), rate))
    cp = pairs.combine_sums(sums)
    R2, R3 = _sheared_ideal_gas_expectation(rate, 1.0)
    if rate == 0:
        assert (R2, R3) == (pytest.approx(1.0, abs=1e-9), pytest.approx(1.0, abs=1e-9))
    else:
        assert R2 > 1.1
    # half the pairs approach at every distance without collisions: the pre-collisional χ is g too
    for name, expected, largest_err in (("g_contact", 1.0, 0.025), ("g_contact_in", 1.0, 0.035), ("R2", R2, 0.025),
                                        ("R3", R3, 0.04)):
        v, e = float(getattr(cp, name)[0]), float(getattr(cp, name + "_err")[0])
        assert abs(v - expected) < 3.5 * e and e < largest_err, (name, v, e, expected)
    assert cp.nu[0] == pytest.approx(n * math.pi / 4 / (lx * ly))


def test_box_sums_refuse_a_box_shorter_than_twice_the_pair_range():
    with pytest.raises(InputError, match="height"):
        pairs.box_snapshot_sums([0.0, 1.0], [0.0, 0.0], [0, 0], [0, 0], 10.0, 2.0, 0.0, 0.1)
