"""Tests of ``shearstudy.dem.steadiness`` on synthetic runs with known energy, order-parameter and profile histories."""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from shearstudy.dem import steadiness as st
from shearstudy.errors import InputError
from shearstudy.profiles import Profiles

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_stats import ar1  # noqa: E402

DT, WINDOW, WPB = 0.1, 4.0, 10  # sample spacing, window length (2σ/U), windows per block
BLOCK = WINDOW * WPB
Y = np.linspace(-89.5, 89.5, 180)  # slab centres for the synthetic profiles


def synthetic_run(rng, T, E=lambda t: 100.0 + 0 * t, P=lambda t: 1.0 + 0 * t, e_noise=1.0, p_noise=0.1,
                  order=None, amp=lambda t: 0.6 + 0 * t, y_band=lambda t: 0 * t, prof_noise=0.01):
    """Samples of E, P every DT, windows of WINDOW with order parameters and ν, θ profiles.

    E has AR(1) noise of standard deviation ``e_noise`` (φ = 0.9: τ_int ≈ 10 samples, 1 time unit);
    profiles: ν = 0.05 + amp(t) exp(−(y − y_band)²/(2·8²)), θ = 1 − ν, each with white noise."""
    t = DT * np.arange(int(round(T / DT)) + 1)
    En = E(t) + e_noise * ar1(0.9, t.size, 1, rng)[0]
    Pn = P(t) + p_noise * rng.standard_normal(t.size)
    we = WINDOW * np.arange(1, int(round(T / WINDOW)) + 1)
    tm = we - WINDOW / 2
    ops = {name: f(tm) + s * rng.standard_normal(tm.size) for name, (f, s) in (order or {}).items()}
    nu = 0.05 + amp(tm)[:, None] * np.exp(-((Y[None, :] - y_band(tm)[:, None]) ** 2) / (2 * 8.0**2))
    nu = nu + prof_noise * rng.standard_normal(nu.shape)
    theta = 1.0 - nu + prof_noise * rng.standard_normal(nu.shape)
    return t, En, Pn, we, ops, {"nu": nu, "theta": theta}


STATIONARY_OPS = {"nu_peak": (lambda t: 0.65 + 0 * t, 0.02), "y_peak": (lambda t: 3.0 + 0 * t, 1.0),
                  "width": (lambda t: 25.0 + 0 * t, 1.0)}


@pytest.fixture
def rng():
    return np.random.default_rng(2007)


def test_exact_energy_balance_of_a_noise_free_linear_energy():
    """E = a + b t, P = p without noise: dE/dt = b, loss = p − b exactly, errors 0; (a) passes iff
    |b| ≤ 0.1 (p − b)."""
    t = DT * np.arange(4001)
    we = WINDOW * np.arange(1, 101)
    for b, ok in ((0.05, True), (-0.05, True), (0.2, False)):
        res = st.steadiness(t, 50.0 + b * t, np.full(t.size, 1.0), we)
        assert len(res.blocks) == 10
        for r in res.blocks:
            assert r.dEdt == pytest.approx(b, abs=1e-10) and r.dEdt_err == pytest.approx(0, abs=1e-9)
            assert r.power == pytest.approx(1.0) and r.power_err == pytest.approx(0, abs=1e-12)
            assert r.loss == pytest.approx(1.0 - b) and r.energy_ok is ok
            assert r.t1 - r.t0 == pytest.approx(BLOCK) and r.n_samples == 401
        assert res.steady is ok
        if ok:
            assert res.t_steady == 0.0
            assert res.energy_ratio == pytest.approx(abs(b) / (1 - b), rel=1e-8)
            assert res.energy_ratio_err == pytest.approx(0.0, abs=1e-8)
        else:
            assert res.t_steady is None and math.isnan(res.energy_ratio)


def test_chi2_of_block_profiles_exact():
    """Block profiles from a callable: consecutive blocks differ in ν by r·e with errors e in every slab
    and θ agrees, so the reduced χ² over the ν and θ slabs is (r²/2)/2 exactly; (c) fails above 2."""
    t = DT * np.arange(2001)
    we = WINDOW * np.arange(1, 51)
    e = 0.01
    for r in (1.0, 2.5, 4.0):
        def block(t0, t1, r=r):
            k = int(round(t0 / BLOCK))
            return {"nu": np.full(50, 0.3 + (k % 2) * r * e), "nu_err": np.full(50, e),
                    "theta": np.full(50, 2.0), "theta_err": np.full(50, e)}

        res = st.steadiness(t, np.full(t.size, 7.0), np.ones(t.size), we, profiles=block)
        assert np.allclose([b.chi2 for b in res.blocks[:-1]], r**2 / 4)
        assert all(b.chi2_ok is (r**2 / 4 <= 2) for b in res.blocks[:-1])
        assert math.isnan(res.blocks[-1].chi2)
        assert (res.t_steady == 0.0) is (r**2 / 4 <= 2)


def test_slowly_relaxing_energy_is_unsteady_until_late(rng):
    """E = E∞ + A e^{−t/τ} (τ = 500 ≫ a 40-unit block), P = 1: |dE/dt| = (A/τ) e^{−t/τ} and the loss is
    1 + |dE/dt|, so (a) first holds where |dE/dt| = (0.1 + 2 err)/0.9, at a block centre
    t* = τ ln(0.9 A/(τ (0.1 + 2 err))) ≈ 1640; noise near the threshold can delay t_steady further."""
    A, tau = 2000.0, 500.0
    run = synthetic_run(rng, 3000, E=lambda t: 500 + A * np.exp(-t / tau), order=STATIONARY_OPS)
    res = st.steadiness(*run[:4], order=run[4], profiles=run[5])
    err = float(np.median([b.dEdt_err for b in res.blocks]))
    t_star = tau * math.log(0.9 * A / (tau * (0.1 + 2 * err))) - BLOCK / 2  # start of that block
    first_ok = next(b.t0 for b in res.blocks if b.energy_ok)
    assert abs(first_ok - t_star) <= 3 * BLOCK
    assert res.steady and t_star - 3 * BLOCK <= res.t_steady <= 2000, (res.t_steady, t_star)
    assert not any(b.energy_ok for b in res.blocks if b.t1 < t_star - 3 * BLOCK)
    # the measured slopes follow the exponential within their (batch-residual) errors
    z = np.array([(b.dEdt + A / tau * math.exp(-0.5 * (b.t0 + b.t1) / tau)) / b.dEdt_err for b in res.blocks])
    assert np.sqrt(np.mean(z**2)) < 1.6 and np.mean(np.abs(z) > 3) < 0.1
    assert res.energy_ratio < 0.1 and res.energy_ratio_err < 0.01
    assert "0.1·loss" in res.criterion and "≤ 2" in res.criterion  # the thresholds are printed


def test_stationary_run_is_steady_from_the_start(rng):
    run = synthetic_run(rng, 2000, order=STATIONARY_OPS)
    res = st.steadiness(*run[:4], order=run[4], profiles=run[5])
    assert res.t_steady == 0.0 and res.steady
    assert all(r.energy_ok and r.chi2_ok for r in res.blocks)
    assert res.energy_ratio < 3 * res.energy_ratio_err  # |dE/dt| consistent with 0
    assert res.loss == pytest.approx(1.0, abs=3 * res.loss_err + 1e-3)
    # over independent realisations: steady from the first block in most, never later than 3 blocks
    starts = []
    for seed in range(12):
        other = synthetic_run(np.random.default_rng(seed), 2000, order=STATIONARY_OPS)
        r = st.steadiness(*other[:4], order=other[4], profiles=other[5])
        starts.append(r.t_steady)
    # (b) at 2σ on 3 order parameters is a ≈ 10 % false alarm per stretch (measured: 10.5 % over 200
    # realisations); a false alarm only delays t_steady
    assert all(s is not None for s in starts)
    assert sum(s == 0.0 for s in starts) >= 8 and np.median(starts) <= BLOCK


def test_drifting_band_position_is_reported_and_the_profiles_judge_it(rng):
    """The band's position is reported by (b) but not judged (a steady band wanders): a band drifting 0.8σ per
    block with a steady structure passes (b), and the x-averaged profiles, which move with it, fail (c)."""
    ops = dict(STATIONARY_OPS, y_peak=(lambda t: 10.0 + 0.02 * t, 0.3))  # 0.8σ per block, 0.3σ per window
    run = synthetic_run(rng, 2000, order=ops, y_band=lambda t: 10.0 + 0.02 * t)
    res = st.steadiness(*run[:4], order=run[4])  # order parameters only: (c) not applied
    assert all(r.energy_ok for r in res.blocks)
    for r in res.blocks[:-1]:
        change, err = r.trend["y_peak"]
        span = res.blocks[-1].t0 - r.t0
        assert change == pytest.approx(0.02 * span, abs=4 * err)
        assert abs(change) > 2 * err or r.index >= len(res.blocks) - 3  # a resolved drift, reported
    assert res.t_steady is not None
    assert "χ² test not applied" in res.criterion
    # the profiles see it: the band moves by 0.8σ per block, its error is 0.01/√5
    res_p = st.steadiness(*run[:4], order=run[4], profiles=run[5])
    assert res_p.t_steady is None and all(r.chi2 > 2 for r in res_p.blocks[:-1])


def test_a_drifting_band_of_steady_structure_is_steady_in_its_own_frame(rng):
    """The band moves by 0.8σ per block while its peak and width hold still: unsteady in the channel (its
    x-averaged profiles move), steady in the band's frame, whose criterion watches the structure only
    (``structure_order``, ``frame="band"``) and the band-frame profiles, which do not move."""
    ops = dict(STATIONARY_OPS, y_peak=(lambda t: 10.0 + 0.02 * t, 0.3))
    run = synthetic_run(rng, 2000, order=ops, y_band=lambda t: 10.0 + 0.02 * t)
    assert st.steadiness(*run[:4], order=run[4], profiles=run[5]).t_steady is None
    own = st.structure_order(run[4])
    assert set(own) == set(run[4]) - set(st.POSITION_NAMES) and own
    res = st.steadiness(*run[:4], order=own)
    assert res.steady and res.t_steady is not None and res.t_steady <= 2 * BLOCK


def test_early_transient_ends_at_the_right_block(rng):
    """ν_peak and the profile amplitude grow linearly to t = 400 then stay (E relaxes by t ≈ 100):
    t_steady is the end of the transient within one block."""
    ramp = lambda t: 0.3 + 0.5 * np.clip(t / 400.0, 0, 1)  # noqa: E731
    ops = dict(STATIONARY_OPS, nu_peak=(ramp, 0.02))
    run = synthetic_run(rng, 2000, E=lambda t: 100 + 50 * np.exp(-t / 40), order=ops, amp=ramp)
    res = st.steadiness(*run[:4], order=run[4], profiles=run[5])
    assert res.steady and abs(res.t_steady - 400.0) <= BLOCK
    assert not res.blocks[0].energy_ok  # |dE/dt| ≈ 1.1 ≫ 0.1 loss in the first block


def test_t_min_and_window_start_select_the_blocks(rng):
    run = synthetic_run(rng, 800, order=STATIONARY_OPS)
    res = st.steadiness(*run[:4], order=run[4], t_min=100.0)
    assert res.blocks[0].t0 == pytest.approx(100.0) and res.blocks[0].windows == (25, 35)
    assert len(res.blocks) == (800 - 100) // BLOCK
    ws = run[3] - WINDOW
    same = st.steadiness(*run[:4], order=run[4], window_start=ws)
    assert [b.t0 for b in same.blocks] == [b.t0 for b in st.steadiness(*run[:4], order=run[4]).blocks]
    # a Profiles object is accepted in place of the arrays
    p = Profiles(y_edges=np.linspace(-90, 90, 181), t_start=ws, t_end=run[3], nu=run[5]["nu"],
                 ux=0 * run[5]["nu"], uy=0 * run[5]["nu"], theta=run[5]["theta"])
    a = st.steadiness(*run[:4], profiles=p)
    b = st.steadiness(*run[:4], profiles=run[5])
    assert [r.chi2 for r in a.blocks] == pytest.approx([r.chi2 for r in b.blocks], nan_ok=True)
    json.dumps(a.as_dict())  # the record is JSON-serialisable


def test_incremental_tracker_matches_stateless_and_is_cheap(rng):
    """500 windows of 4 time units (20 000 energy samples, 3 order parameters, 180-slab profiles)."""
    run = synthetic_run(rng, 2000, order=STATIONARY_OPS)
    t, E, P, we, ops, prof = run
    tracker = st.SteadinessTracker()

    def upto(n):
        m = int(np.searchsorted(t, we[n - 1], side="right"))
        return (t[:m], E[:m], P[:m], we[:n], {k: v[:n] for k, v in ops.items()},
                {k: v[:n] for k, v in prof.items()})

    for n in range(20, 481, 20):  # the worker's earlier calls fill the cache
        tracker.update(*upto(n)[:4], order=upto(n)[4], profiles=upto(n)[5])
    for n in range(481, 501):
        args = upto(n)
        inc = tracker.update(*args[:4], order=args[4], profiles=args[5])
    full = st.steadiness(t, E, P, we, order=ops, profiles=prof)
    assert inc.t_steady == full.t_steady and len(inc.blocks) == len(full.blocks) == 50
    for a, b in zip(inc.blocks, full.blocks):
        assert (a.t0, a.dEdt, a.chi2, a.steady) == pytest.approx((b.t0, b.dEdt, b.chi2, b.steady), nan_ok=True)
        assert {k: pytest.approx(v) for k, v in a.trend.items()} == b.trend
    assert inc.energy_ratio == pytest.approx(full.energy_ratio)
    # (its cost is measured in analysis/benchmarks, not asserted here)


def test_trend_test_vectorised_matches_direct_weighted_fits(rng):
    """The suffix-sum trend test equals a direct weighted fit of blocks k … K−1 with errors √(V_k/n_j),
    V_k the pooled within-block variance, and the Birge factor when χ²/dof > 1."""
    tc = np.arange(8) * 40.0 + 20
    m = 1.0 + 0.01 * tc + rng.normal(0, 0.2, 8)
    v = rng.uniform(0.1, 0.5, 8)
    n = rng.integers(6, 12, 8).astype(float)
    change, err = st.SteadinessTracker()._trends(tc, m, v, n)
    for k in range(7):
        x, y, nk, vk = tc[k:], m[k:], n[k:], v[k:]
        V = np.sum((nk - 1) * vk) / np.sum(nk - 1)
        w = nk / V
        A = np.vstack([np.ones_like(x), x]).T
        cov = np.linalg.inv(A.T @ (w[:, None] * A))
        coef = cov @ A.T @ (w * y)
        dof = x.size - 2
        chi2 = np.sum(w * (y - A @ coef) ** 2)
        scale = max(1.0, math.sqrt(chi2 / dof)) if dof >= 1 else 1.0
        assert change[k] == pytest.approx(coef[1] * (x[-1] - x[0]), rel=1e-9)
        assert err[k] == pytest.approx(math.sqrt(cov[1, 1]) * scale * (x[-1] - x[0]), rel=1e-9)


def test_trend_test_is_calibrated_on_white_noise(rng):
    """Stationary white order parameters: change/error over the whole run has unit spread, and about
    5 % of the |z| exceed 2 (the false-alarm rate of (b) per order parameter)."""
    zs = []
    tracker = st.SteadinessTracker()
    tc = BLOCK * (np.arange(50) + 0.5)
    for _ in range(400):
        w = rng.standard_normal((50, 10))
        c, e = tracker._trends(tc, w.mean(axis=1), w.var(axis=1, ddof=1), np.full(50, 10.0))
        zs.append(c[0] / e[0])
    zs = np.array(zs)
    assert 0.85 < np.std(zs) < 1.1
    assert 0.02 < np.mean(np.abs(zs) > 2) < 0.08


@pytest.mark.parametrize("kw, word", [
    ({"windows_per_block": 1}, "windows_per_block"),
    ({"n_batches": 2}, "n_batches"),
    ({"energy_tol": -0.1}, "energy_tol"),
    ({"chi2_max": 0}, "chi2_max"),
    ({"E": np.ones(5)}, "E"),
    ({"window_end": [4.0, 4.0, 8.0]}, "window_end"),
    ({"order": {"nu_peak": np.ones(3)}}, "nu_peak"),
    ({"profiles": {"nu": np.ones((2, 4)), "theta": np.ones((2, 4))}}, "profiles"),
    ({"profiles": {"rho": 1}}, "profiles"),
])
def test_bad_input_raises_input_error(kw, word):
    t = DT * np.arange(201)
    args = {"t": t, "E": np.ones(t.size), "P": np.ones(t.size), "window_end": WINDOW * np.arange(1, 6)}
    args.update(kw)
    with pytest.raises(InputError, match=word) as exc:
        st.steadiness(**args)
    assert "\n" not in str(exc.value)


def test_slowly_fluctuating_steady_state_is_steady_once_errors_count_the_correlation(rng):
    """A stationary run whose energy, order parameters and profiles fluctuate on times comparable to a block
    (E: AR(1) with τ_int ≈ 100 time units; window series: AR(1) with τ_int ≈ 5 windows), as the paper scenes'
    steady state does.  With the errors scaled for the correlation it is steady from early on; with the
    independent-sample errors the same run looks unsteady almost everywhere."""
    T = 4000.0
    t = DT * np.arange(int(round(T / DT)) + 1)
    phi_E = 1.0 - DT / 50.0  # τ_int = (1+φ)/(2(1−φ)) samples ≈ 100 time units
    E = 100.0 + 3.0 * ar1(phi_E, t.size, 1, rng)[0]
    P = 1.0 + 0.1 * rng.standard_normal(t.size)
    we = WINDOW * np.arange(1, int(round(T / WINDOW)) + 1)
    phi_w = 9.0 / 11.0  # τ_int = 5 windows
    ops = {"nu_peak": 0.65 + 0.02 * ar1(phi_w, we.size, 1, rng)[0],
           "y_peak": 3.0 + 1.0 * ar1(phi_w, we.size, 1, rng)[0]}
    slow = ar1(phi_w, we.size, Y.size, rng).T  # (windows, slabs), each slab its own correlated series
    nu = 0.05 + 0.6 * np.exp(-(Y[None, :] ** 2) / (2 * 8.0**2)) + 0.01 * slow
    theta = 1.0 - nu + 0.01 * ar1(phi_w, we.size, Y.size, rng).T
    prof = {"nu": nu, "theta": theta}
    corrected = st.steadiness(t, E, P, we, order=ops, profiles=prof)
    naive = st.SteadinessTracker(correlated=False).update(t, E, P, we, order=ops, profiles=prof)
    g = corrected.settings["inflation"]
    assert 4 < g["order"]["nu_peak"] < 20 and 4 < g["profiles"] < 20  # 2τ_int ≈ 10 windows
    assert corrected.steady and corrected.t_steady <= 0.5 * T
    assert naive.t_steady is None or naive.t_steady > corrected.t_steady
    assert sum(b.steady for b in naive.blocks) < 0.5 * sum(b.steady for b in corrected.blocks)
    assert corrected.energy_ratio < 2 * corrected.energy_ratio_err + 0.1  # |dE/dt| consistent with 0


def test_the_last_blocks_are_judged_with_the_scatter_of_the_slopes_too():
    """A stationary run whose kinetic energy wanders so slowly that single 100-unit blocks show slopes of ±15 %
    of the loss (the paper scenes do), while their batch errors are a few per cent.  Its last blocks must be
    judged like the others, by the scatter of the block slopes about their trend: the run is steady from early
    on in (nearly) every realisation, instead of only when its last three blocks happen to be flat."""
    T, hits, ratios = 3000.0, 0, []
    for seed in range(12):
        rng = np.random.default_rng(100 + seed)
        t = DT * np.arange(int(round(T / DT)) + 1)
        phi = 1.0 - DT / 40.0  # E: AR(1), correlation time ~ 40 time units
        E = 100.0 + 8.0 * ar1(phi, t.size, 1, rng)[0]
        P = 1.0 + 0.1 * rng.standard_normal(t.size)
        we = WINDOW * np.arange(1, int(round(T / WINDOW)) + 1)
        res = st.steadiness(t, E, P, we)
        slopes = np.array([b.dEdt for b in res.blocks])
        ratios.append(np.std(slopes) / np.mean([b.loss for b in res.blocks]))
        hits += bool(res.steady and res.t_steady <= 0.5 * T)
    assert np.median(ratios) > 0.1  # the block slopes do scatter beyond the 10 % tolerance
    assert hits >= 11, hits


def test_a_band_that_widens_then_narrows_is_not_steady_until_it_stops(rng):
    """The band's width rises and falls back (a band that forms, then straightens): a straight line from the
    start of the rise has no slope, yet the second half still narrows.  t_steady comes late in the narrowing
    (its last blocks change by less than their errors), not at the start of the rise (400) or at the peak
    (1000); a band that only wanders in position stays steady."""
    bump = lambda t: 25.0 + 6.0 * np.sin(np.pi * np.clip((t - 400.0) / 1200.0, 0, 1))  # noqa: E731
    ops = dict(STATIONARY_OPS, width=(bump, 0.3))
    run = synthetic_run(rng, 2400, order=ops)
    res = st.steadiness(*run[:4], order=run[4])
    assert res.steady and res.t_steady >= 1400.0
    wander = lambda t: 3.0 + 1.5 * np.sin(2 * np.pi * t / 900.0)  # noqa: E731  position only, ±1.5σ
    ops = dict(STATIONARY_OPS, y_peak=(wander, 0.3))
    res = st.steadiness(*synthetic_run(rng, 2400, order=ops)[:4], order=synthetic_run(rng, 2400, order=ops)[4])
    assert res.steady and res.t_steady <= 2400 / 2


def test_momentum_order_by_hand():
    """Four slabs of 1σ, ν = 0.5, u_x = (−3, −1, 1, 3): ν u h = (−1.5, −0.5, 0.5, 1.5), so M_below(0) = −2,
    M_above(0) = +2 and ½(M_below − M_above) = −2; an odd slab count puts the centre inside a slab."""
    from shearstudy.dem.steadiness import MOMENTUM_NAME, momentum_order
    from shearstudy.profiles import Profiles

    def prof(u):
        u = np.atleast_2d(u)
        z = np.zeros_like(u)
        n = u.shape[1]
        return Profiles(y_edges=np.linspace(-n / 2, n / 2, n + 1), t_start=np.arange(len(u)) * 1.0,
                        t_end=np.arange(1, len(u) + 1) * 1.0, nu=z + 0.5, ux=u, uy=z, theta=z + 1)

    got = momentum_order(prof([[-3.0, -1.0, 1.0, 3.0], [-1.0, -1.0, 1.0, 1.0]]))[MOMENTUM_NAME]
    assert got == pytest.approx([-2.0, -1.0])
    # three slabs, u = (−2, 0, 2): the centre slab holds none, M_below(0) = −1 − 0 = −1, M_above = +1
    assert momentum_order(prof([-2.0, 0.0, 2.0]))[MOMENTUM_NAME] == pytest.approx([-1.0])


def _wandering_run(rng, T=6000.0, tau_windows=150.0, amp=2.0):
    """A steady state whose band centre wanders: AR(1) of correlation time ``tau_windows`` windows (600 time
    units, as the paper scenes' 700–1100) and standard deviation ``amp`` σ; energy and structure stationary."""
    run = synthetic_run(rng, T, order=STATIONARY_OPS)
    phi = math.exp(-1.0 / tau_windows)
    run[4]["y_peak"] = 3.0 + amp * ar1(phi, run[3].size, 1, rng)[0]
    return run


def test_a_wandering_band_gives_an_onset_that_does_not_move_with_more_data():
    """The band's position no longer decides the onset: re-judging a run with half of its data moves t_steady by
    at most one block, over many realisations (when (b) judged the position, the wander's slow excursions passed
    for trends: onsets from 0 to 5800 with the full data and 0 to 2600 with half, the same runs)."""
    moved, late = [], []
    for seed in range(12):
        t, E, P, we, ops, _ = _wandering_run(np.random.default_rng(seed))
        full = st.steadiness(t, E, P, we, order=ops)
        half_t = 0.5 * t[-1]
        k, kw = t <= half_t, we <= half_t
        half = st.steadiness(t[k], E[k], P[k], we[kw], order={n: v[kw] for n, v in ops.items()})
        assert full.t_steady is not None and half.t_steady is not None
        moved.append(abs(full.t_steady - half.t_steady))
        late.append(full.t_steady)
    # the other order parameters' false alarms (≈ 5 % per parameter and stretch) may still move an onset a little
    assert sum(m <= BLOCK + 1e-9 for m in moved) >= 10 and max(moved) <= 5 * BLOCK + 1e-9, moved
    assert np.median(late) <= 2 * BLOCK  # the stationary run is steady from (nearly) the start


def test_a_transient_in_the_momentum_content_is_still_unsteady(rng):
    """The momentum content is judged: relaxing over the first 2000 time units, with window noise a tenth of its
    change, it keeps the onset after most of the relaxation, though energy and structure are steady throughout."""
    run = synthetic_run(rng, 4000.0, order=STATIONARY_OPS)
    tm = run[3] - WINDOW / 2
    run[4][st.MOMENTUM_NAME] = -0.8 + 0.2 * np.exp(-tm / 700.0) + 0.02 * rng.standard_normal(tm.size)
    res = st.steadiness(*run[:4], order=run[4])
    assert res.t_steady is not None and res.t_steady >= 1000.0


def test_with_a_band_the_momentum_content_is_reported_not_judged(rng):
    """A scene that tracks a band reports the momentum content's trend (it drifts as the band wanders, and the
    momentum balance carries it), one without a band judges it: the same relaxing series, two verdicts."""
    from shearstudy import scene as scene_mod

    run = synthetic_run(rng, 4000.0, order=STATIONARY_OPS)
    tm = run[3] - WINDOW / 2
    run[4][st.MOMENTUM_NAME] = -0.8 + 0.2 * np.exp(-tm / 700.0) + 0.02 * rng.standard_normal(tm.size)
    base = scene_mod.shipped("quick").with_values({"time.steady_block": BLOCK, "measure.window": WINDOW,
                                                   "time.t_end": 4000.0})
    judged = st.tracker_for(base).update(*run[:4], order=run[4])
    reported = st.tracker_for(base.with_values({"measure.band": True})).update(*run[:4], order=run[4])
    assert judged.t_steady is not None and judged.t_steady >= 1000.0
    assert reported.t_steady is not None and reported.t_steady < judged.t_steady
    change, err = reported.blocks[0].trend[st.MOMENTUM_NAME]
    assert abs(change) > 2 * err  # the drift is there, reported


def test_a_band_still_bending_is_not_steady_until_its_undulation_stops_growing(rng):
    """The band's undulation grows from a flat start (as a warm start's does, 0.2σ -> 3.7σ over ~1500 time units at
    L = 360σ) while its cross-section (peak, width) holds: the amplitude, which band_order gives when the band
    line has it, is judged, so the onset comes late in the growth (where what is left of it is within the errors),
    not at the start; a band whose undulation holds still is steady from the first blocks."""
    prof = Profiles(y_edges=np.linspace(-90, 90, 181), t_start=np.array([0.0, 4.0]), t_end=np.array([4.0, 8.0]),
                    nu=np.tile(0.05 + 0.6 * np.exp(-Y**2 / 128), (2, 1)), theta=np.ones((2, 180)),
                    ux=np.zeros((2, 180)), uy=np.zeros((2, 180)), meta={})
    names = st.band_order(prof, [0.0, 0.0], amplitude_per_window=[1.0, 2.0])
    assert "band_amplitude" in names and "band_amplitude" not in st.band_order(prof, [0.0, 0.0])
    assert "band_amplitude" not in st.POSITION_NAMES  # judged, not reported
    growth = lambda t: 0.2 + 3.5 * np.clip(t / 1600.0, 0, 1)  # noqa: E731
    ops = {"band_nu_peak": (lambda t: 0.70 + 0 * t, 0.01), "band_width": (lambda t: 21.5 + 0 * t, 0.5),
           "band_amplitude": (growth, 0.3)}
    run = synthetic_run(rng, 3200, order=ops)
    res = st.steadiness(*run[:4], order=run[4])
    assert res.steady and res.t_steady >= 1200.0
    flat = dict(ops, band_amplitude=(lambda t: 3.7 + 0 * t, 0.3))
    run = synthetic_run(rng, 3200, order=flat)
    assert st.steadiness(*run[:4], order=run[4]).t_steady <= 400.0


def _forming_band(rng, T=6000.0, tau_windows=150.0):
    """A band that forms by t = 400 (peak ν ramps 0.3 → 0.7 with the profiles) and then only wanders: peak ν,
    width and undulation each an AR(1) of correlation time ``tau_windows`` windows (600 time units, as the paper
    band's 700–1100) about a constant, beside white window noise."""
    ramp = lambda t: 0.3 + 0.4 * np.clip(t / 400.0, 0, 1)  # noqa: E731
    ops = {"band_nu_peak": (ramp, 0.01), "band_width": (lambda t: 21.5 + 0 * t, 0.5),
           "band_amplitude": (lambda t: 4.0 + 0 * t, 0.5)}
    run = synthetic_run(rng, T, E=lambda t: 100 + 50 * np.exp(-t / 40), order=ops, amp=ramp)
    phi = math.exp(-1.0 / tau_windows)
    for name, sd in (("band_nu_peak", 0.01), ("band_width", 0.5), ("band_amplitude", 0.8)):
        run[4][name] = run[4][name] + sd * ar1(phi, run[3].size, 1, rng)[0]
    return run


def _cut(run, T):
    t, E, P, we, ops, _ = run
    k, kw = t <= T + 1e-9, we <= T + 1e-9
    return (t[k], E[k], P[k], we[kw]), {n: v[kw] for n, v in ops.items()}


def test_the_settled_rule_puts_a_wandering_band_steady_where_it_formed_and_keeps_it_there():
    """A band that forms by t = 400 and then wanders in its structure (not a drift): the rule "settled" judges each
    block against the stretch's own scatter, so its onset is the band's formation (to within its wander) and stays there
    when the run goes on from 4000 to 6000 time units; the trend rule, on the same runs, reads the wander's slow
    excursions as trends and puts the onset thousands of time units later."""
    settled, moved, trend = [], [], []
    for seed in range(6):
        run = _forming_band(np.random.default_rng(seed))
        rule = lambda: st.SteadinessTracker(windows_per_block=WPB, rule="settled")  # noqa: E731
        a, b = (rule().update(*_cut(run, T)[0], order=_cut(run, T)[1]).t_steady for T in (4000.0, 6000.0))
        assert a is not None and b is not None
        settled.append(b)
        moved.append(abs(b - a))
        trend.append(st.SteadinessTracker(windows_per_block=WPB).update(*_cut(run, 6000.0)[0],
                                                                         order=_cut(run, 6000.0)[1]).t_steady or 6000.0)
    # the ramp's last part (0.4 (1 − t/400) below the final peak) is within three of the wander's 0.01 plus a window
    # spread of it from t ≈ 330: the rule resolves a transient to its own wander, a block or two either side
    assert all(400.0 - 3 * BLOCK <= s <= 400.0 + BLOCK for s in settled), settled
    assert sum(m <= BLOCK + 1e-9 for m in moved) >= 5, moved
    assert np.median(trend) > 1000.0, trend


def test_the_settled_rule_still_finds_a_drift():
    """The width narrowing steadily by 4σ over 6000 time units (8 window spreads, no wander): no block mean strays
    from the stretch's scatter, which the drift itself makes, but the straight line's change is many times the
    block means' scatter about it, so the onset comes late in the drift; without the drift the same run is steady
    from the start."""
    for seed in range(3):
        ops = {"band_nu_peak": (lambda t: 0.7 + 0 * t, 0.01), "band_width": (lambda t: 23.5 - 4.0 * t / 6000.0, 0.5),
               "band_amplitude": (lambda t: 4.0 + 0 * t, 0.5)}
        run = synthetic_run(np.random.default_rng(100 + seed), 6000.0, order=ops)
        res = st.SteadinessTracker(windows_per_block=WPB, rule="settled").update(*run[:4], order=run[4])
        assert res.t_steady is None or res.t_steady >= 3000.0, res.t_steady
        flat = dict(ops, band_width=(lambda t: 21.5 + 0 * t, 0.5))
        run = synthetic_run(np.random.default_rng(100 + seed), 6000.0, order=flat)
        res = st.SteadinessTracker(windows_per_block=WPB, rule="settled").update(*run[:4], order=run[4])
        assert res.t_steady is not None and res.t_steady <= BLOCK
        assert "settled" in res.criterion and res.settings["rule"] == "settled"
        last = res.blocks[-1].settle["band_width"]
        assert 0 <= last[0] <= last[1]  # each steady block's deviation and what the rule allows it


def test_an_unknown_rule_is_refused():
    with pytest.raises(InputError, match="rule"):
        st.SteadinessTracker(rule="eyeball")


def test_the_settled_test_of_one_order_parameter_by_hand():
    """Six blocks of ten windows, means (1.0, 1.2, 0.8, 1.0, 1.1, 0.9), each with standard error 0.1 and window
    variance 0.1: the stretch's mean is 1.0 with error √6·(10·0.1)/60; the window spread √0.1; the median absolute
    deviation of the means is 0.1, so the wander beyond the errors is (1.4826·0.1)² − 0.1²; every block may stray
    3·√(0.1² + e_ref² + wander²) + √0.1 ≈ 0.78, and does not.  A seventh block at 2.0 moves the mean to 8/7 and
    strays by 6/7 while the allowance stays near 0.78: it fails."""
    tr = st.SteadinessTracker(rule="settled", drift_tol=None)
    m = np.array([1.0, 1.2, 0.8, 1.0, 1.1, 0.9])
    q = lambda m: [m, np.full(m.size, 0.1), np.full(m.size, 0.1), np.full(m.size, 10.0)]  # noqa: E731
    ok, pairs = tr._settled(q(m), 0, 1.0)
    e_ref = math.sqrt(6) * 1.0 / 60
    wander2 = (1.4826 * 0.1) ** 2 - 0.01
    allowed = 3 * math.sqrt(0.01 + e_ref**2 + wander2) + math.sqrt(0.1)
    assert ok and [j for j, _ in pairs] == list(range(6))
    for j, (dev, a) in pairs:
        assert dev == pytest.approx(abs(m[j] - 1.0)) and a == pytest.approx(allowed)
    ok, pairs = tr._settled(q(np.r_[m, 2.0]), 0, 1.0)
    assert not ok and pairs[-1][1][0] == pytest.approx(2.0 - 8.0 / 7.0) and pairs[-1][1][1] < pairs[-1][1][0]
    # from the third block on the stretch is (0.8, 1.0, 1.1, 0.9): its own mean 0.95
    ok, pairs = tr._settled(q(m), 2, 1.0)
    assert ok and pairs[0] == (2, (pytest.approx(0.15), pytest.approx(pairs[0][1][1])))


def test_the_settled_rule_judges_the_profiles_against_their_own_wander():
    """Profiles that move from block to block by more than the windows' scatter says (on the band's flanks, 30 of
    180 slabs, a random offset of 0.015 held for a block: the slow part of a band's wander that one block's
    windows do not sample, and that the slabs' median correlation time does not see): over the 360 ν and θ slabs
    the consecutive blocks' χ² is ≈ [330 + 30 (2·0.015² + 2·0.01²/10)/(2·0.01²/10)]/360 = 2.9 in every block,
    so the trend rule's test (c) fails nearly everywhere and the run is never steady; the settled rule divides
    each χ² by the median of the run's later half, ≈ 2.9, and the run is steady from its first blocks."""
    ops = {"band_nu_peak": (lambda t: 0.7 + 0 * t, 0.01), "band_width": (lambda t: 21.5 + 0 * t, 0.5)}
    rng = np.random.default_rng(11)
    run = synthetic_run(rng, 2000.0, order=ops, prof_noise=0.01)
    nb = run[5]["nu"].shape[0] // WPB
    flank = (np.abs(Y) > 5) & (np.abs(Y) < 20)  # 30 of the 180 slabs: the band's flanks, where it moves
    offset = 0.015 * rng.standard_normal((nb, Y.size)) * flank
    run[5]["nu"] = run[5]["nu"] + np.repeat(offset, WPB, axis=0)
    trend = st.SteadinessTracker(windows_per_block=WPB).update(*run[:4], order=run[4], profiles=run[5])
    assert trend.t_steady is None and sum(not b.chi2_ok for b in trend.blocks[:-1]) >= 0.8 * (nb - 1)
    assert np.median([b.chi2 for b in trend.blocks[:-1]]) == pytest.approx(2.9, rel=0.15)
    settled = st.SteadinessTracker(windows_per_block=WPB, rule="settled")
    res = settled.update(*run[:4], order=run[4], profiles=run[5])
    assert settled.inflation["profiles_wander"] == pytest.approx(2.9, rel=0.15)
    assert all(b.chi2_ok for b in res.blocks) and res.t_steady is not None and res.t_steady <= BLOCK
