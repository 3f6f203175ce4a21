"""Pairs at contact in snapshots (shearstudy.study.local.pairs): hand-computed configurations, the ideal gas
(g = 1 at every distance) and uncorrelated Gaussian velocities (R₂ = R₃ = 1), the periodic boundary, the
extrapolation to contact, and slabs that leave the channel."""

import math

import numpy as np
import pytest

from shearstudy.dem.band import Centreline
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
    assert s.counts.sum() == 1 and s.n_app.sum() == 0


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
