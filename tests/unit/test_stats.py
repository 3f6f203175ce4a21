"""Tests of ``shearstudy.stats`` on synthetic AR(1) series whose error of the mean is known exactly."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from shearstudy import stats
from shearstudy.errors import InputError


def ar1(phi: float, n: int, replicas: int, rng) -> np.ndarray:
    """(replicas, n) stationary AR(1) series x_{k+1} = φ x_k + √(1−φ²) ξ, unit variance."""
    x0 = rng.standard_normal(replicas)
    xi = rng.standard_normal((replicas, n - 1))
    rest = lfilter([math.sqrt(1 - phi**2)], [1.0, -phi], xi, axis=-1, zi=(phi * x0)[:, None])[0]
    return np.concatenate([x0[:, None], rest], axis=1)


def var_mean_exact(phi: float, n: int) -> float:
    """Exact variance of the mean of n samples of the unit-variance AR(1) series."""
    return (1 / n) * ((1 + phi) / (1 - phi) - 2 * phi * (1 - phi**n) / (n * (1 - phi) ** 2))


def tau_exact(phi: float) -> float:
    return (1 + phi) / (2 * (1 - phi))


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(20070213)


def test_generator_has_unit_variance_and_lag_one_correlation(rng):
    x = ar1(0.7, 200_000, 1, rng)[0]
    assert x.var() == pytest.approx(1.0, rel=0.03)
    assert np.corrcoef(x[:-1], x[1:])[0, 1] == pytest.approx(0.7, abs=0.01)


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_errors_of_the_mean_match_the_exact_ar1_variance(rng, phi):
    """Over 200 replicas, the mean estimated variance of the mean is within 15 % of the exact one,
    for batch means and for the Sokal-window τ_int; the replicas' own scatter agrees too."""
    n, R = 10_000, 200
    xs = ar1(phi, n, R, rng)
    exact = var_mean_exact(phi, n)
    assert np.var(xs.mean(axis=1)) == pytest.approx(exact, rel=0.25)  # the generator itself
    for method in ("batch", "iat"):
        est = np.array([stats.mean_error(x, method=method) for x in xs]) ** 2
        assert est.mean() == pytest.approx(exact, rel=0.15), method
        # each replica's error is a usable estimate: few are off by more than a factor 2
        assert np.mean(np.abs(np.log(est / exact)) < math.log(4)) > 0.95
    z = xs.mean(axis=1) / np.array([stats.mean_error(x, "iat") for x in xs])
    assert 0.55 < np.mean(np.abs(z) < 1) < 0.8  # ≈ 68 % coverage of ±1 error


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.8, 0.95])
def test_tau_int_follows_ar1_formula(rng, phi):
    n, R = 20_000, 40
    xs = ar1(phi, n, R, rng)
    taus = np.array([stats.integrated_autocorrelation_time(x) for x in xs])
    assert taus.mean() == pytest.approx(tau_exact(phi), rel=0.06)
    full = stats.iat(xs[0])
    assert full.reliable and full.window >= stats.SOKAL_C * full.tau
    # the quoted error of τ is of the size of the replica scatter
    assert 0.5 < np.std(taus, ddof=1) / full.error < 2.0


def test_white_noise_tau_is_one_half(rng):
    x = rng.standard_normal(50_000)
    assert stats.integrated_autocorrelation_time(x) == pytest.approx(0.5, abs=0.03)


def test_autocorrelation_of_exact_cases():
    rho = stats.autocorrelation(np.array([1.0, -1.0] * 50))
    n = 100
    expect = np.array([(-1) ** t * (n - t) / n for t in range(n)])  # 1/N estimator
    assert np.allclose(rho, expect)
    const = stats.autocorrelation(np.full(10, 3.0))
    assert const[0] == 1.0 and not const[1:].any()


def test_batch_means_exact_small_case():
    x = np.arange(12.0)  # 4 batches of 3: means 1, 4, 7, 10
    m, e = stats.batch_means(x, n_batches=4)
    assert m == 5.5
    assert e == pytest.approx(np.std([1, 4, 7, 10], ddof=1) / 2)
    # 13 samples: the first is dropped from the error only
    m13, e13 = stats.batch_means(np.arange(-1.0, 12.0), n_batches=4)
    assert m13 == pytest.approx(5.0) and e13 == pytest.approx(e)


def test_correlated_mean_fields(rng):
    phi = 0.8
    x = ar1(phi, 40_000, 1, rng)[0]
    r = stats.correlated_mean(x)
    mean, err, tau, n_eff = r  # unpacks as a 4-tuple
    assert mean == r.mean and err == pytest.approx(math.sqrt(var_mean_exact(phi, x.size)), rel=0.2)
    assert tau == pytest.approx(tau_exact(phi), rel=0.15)
    assert n_eff == pytest.approx(x.size / (2 * tau), rel=0.01)  # s²/err² with the iat error
    rb = stats.correlated_mean(x, method="batch")
    assert rb.n_eff == pytest.approx(x.var(ddof=1) / rb.error**2)
    c = stats.correlated_mean(np.full(30, 2.0))
    assert (c.mean, c.error, c.tau_int, c.n_eff) == (2.0, 0.0, 0.5, 30.0)


def test_trend_recovers_slope_and_correlated_error(rng):
    """x = a + b t + AR(1) noise: the slope is unbiased, its error matches the exact
    wᵀ C w of the OLS slope within 15 % (mean over replicas) and z-scores have unit spread."""
    phi, n, R, b_true, dt = 0.9, 2000, 300, 0.003, 0.5
    t = 10.0 + dt * np.arange(n)
    noise = ar1(phi, n, R, rng)
    tc = t - t.mean()
    w = tc / np.dot(tc, tc)
    kernel = phi ** np.abs(np.arange(-(n - 1), n))
    exact = float(np.dot(w, np.convolve(w, kernel)[n - 1:2 * n - 1]))
    naive = 1 / np.dot(tc, tc)  # white-noise OLS variance, unit residual variance
    assert exact > 10 * naive  # the correlation matters here
    res = np.array([stats.trend(t, 1.0 + b_true * t + z) for z in noise])
    slopes, errs = res[:, 0], res[:, 1]
    assert np.mean(errs**2) == pytest.approx(exact, rel=0.15)
    assert abs(slopes.mean() - b_true) < 4 * math.sqrt(exact / R)
    zs = (slopes - b_true) / errs
    assert 0.85 < np.std(zs) < 1.2


def test_trend_white_noise_equals_ols_and_exact_line():
    t = np.linspace(0, 9, 10)
    slope, err = stats.trend(t, 2.0 - 0.25 * t)
    assert slope == pytest.approx(-0.25) and err == pytest.approx(0.0, abs=1e-12)
    # n_batches ≥ N: the plain OLS standard error
    rng = np.random.default_rng(1)
    x = 0.5 * t + rng.standard_normal(10)
    slope, err = stats.trend(t, x, n_batches=50)
    A = np.vstack([np.ones_like(t), t]).T
    coef, ssr, *_ = np.linalg.lstsq(A, x, rcond=None)
    ols_err = math.sqrt(ssr[0] / (10 - 2) / np.sum((t - t.mean()) ** 2))
    assert slope == pytest.approx(coef[1]) and err == pytest.approx(ols_err)
    # unsorted input is sorted first
    perm = rng.permutation(10)
    assert stats.trend(t[perm], x[perm], n_batches=50) == pytest.approx((slope, err))


@pytest.mark.parametrize("call, word", [
    (lambda: stats.batch_means([1.0, 2.0, 3.0], n_batches=1), "n_batches"),
    (lambda: stats.batch_means([1.0, 2.0, 3.0], n_batches=4), "n_batches"),
    (lambda: stats.batch_means([[1.0, 2.0]]), "x"),
    (lambda: stats.mean_error([1.0, np.nan, 2.0]), "x"),
    (lambda: stats.mean_error([1.0, 2.0, 3.0], method="jackknife"), "method"),
    (lambda: stats.iat([1.0, 2.0, 3.0], c=0.5), "c"),
    (lambda: stats.correlated_mean([1.0]), "x"),
    (lambda: stats.trend([0, 1, 2, 3], [1, 2, 3]), "t and x"),
    (lambda: stats.trend([1, 1, 1], [1, 2, 3]), "t"),
    (lambda: stats.trend([0, 1, 2, 3], [1, 2, 3, 4], n_batches=2), "n_batches"),
])
def test_bad_input_raises_input_error(call, word):
    with pytest.raises(InputError, match=word) as exc:
        call()
    assert "\n" not in str(exc.value)


def test_nansem_by_hand_and_against_numpy():
    """Column 0: finite 1, 3 → std √2, error √2/√2 = 1; column 1: one finite value → NaN; all finite → numpy's."""
    import warnings

    from shearstudy.stats import nansem

    a = np.array([[1.0, np.nan], [3.0, 5.0], [np.nan, np.nan]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "degrees of freedom" warning for the lone value
        got = nansem(a)
    assert got[0] == pytest.approx(1.0) and np.isnan(got[1])
    b = np.random.default_rng(2).normal(size=(7, 4))
    np.testing.assert_allclose(nansem(b), b.std(axis=0, ddof=1) / np.sqrt(7), rtol=1e-12)


def test_relaxation_time_of_ar1_plus_white_noise_is_its_correlation_time(rng):
    """s AR(1) with φ = exp(−dt/τ), τ = 40 samples of dt = 0.5 (τ = 20 time units), plus white noise of the same
    variance: ρ(1) ≈ φ/2, so the 1/e time from lag zero would be ≈ 1 sample; from lag one it is τ."""
    phi = math.exp(-1 / 40)
    x = ar1(phi, 40000, 1, rng)[0] + rng.standard_normal(40000)
    assert stats.relaxation_time(x, dt=0.5) == pytest.approx(20.0, rel=0.15)
    assert stats.relaxation_time(rng.standard_normal(5000)) <= 2.0
