"""Tests of ``shearstudy.dem.band`` on synthetic particle sets with known band geometry."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from shearstudy.dem import band
from shearstudy.errors import InputError
from shearstudy.profiles import FIELDS, ProfileAccumulator, Profiles

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_stats import ar1  # noqa: E402

L = H = 180.0
WALL = H / 2 - 0.5  # particle centres stay half a diameter off the walls
AP = math.pi / 4  # particle area, σ = 1
FWHM = 2 * math.sqrt(2 * math.log(2))


def gas(rng, n):
    return rng.uniform(0, L, n), rng.uniform(-WALL, WALL, n)


def vertical_band(rng, n, y0, A=0.0, m=1, s=4.0):
    """Band y = y0 + A sin(2πmx/L) + s ξ (Gaussian offsets along y)."""
    x = rng.uniform(0, L, n)
    return x, y0 + A * np.sin(2 * np.pi * m * x / L) + s * rng.standard_normal(n)


def normal_band(rng, n, y0, A, m, s):
    """Band of Gaussian normal thickness s around y0 + A sin(kx), uniform along its arc length."""
    k = 2 * np.pi * m / L
    xs, got = [], 0
    while got < n:
        x = rng.uniform(0, L, 2 * n)
        w = np.sqrt(1 + (A * k * np.cos(k * x)) ** 2)
        x = x[rng.uniform(0, w.max(), x.size) < w]
        xs.append(x)
        got += x.size
    x = np.concatenate(xs)[:n]
    sl = A * k * np.cos(k * x)
    nrm = np.sqrt(1 + sl**2)
    d = s * rng.standard_normal(n)
    return np.mod(x - sl * d / nrm, L), y0 + A * np.sin(k * x) + d / nrm


def join(*sets):
    return tuple(np.concatenate(parts) for parts in zip(*sets))


def frame_profiles(frames, centrelines=None, **kw):
    """Band-frame Profiles of one window from a list of (x, y) frames (zero velocities)."""
    acc = band.BandFrameAccumulator(H, L, **kw)
    for i, (x, y) in enumerate(frames):
        cl = None if centrelines is None else centrelines[i]
        acc.add(float(i), x, y, np.zeros_like(x), np.zeros_like(x), cl)
    acc.close_window(0.0, float(len(frames)))
    return acc, acc.profiles()


@pytest.fixture
def rng():
    return np.random.default_rng(75021302)


# -- centreline -------------------------------------------------------------------------------------
def test_centreline_object_evaluates_and_differentiates_its_series():
    c = band.Centreline.from_modes(3.0, [0.0, -2j * 5.0], L, H)  # 3 + 10 sin(4πx/L)... c_2 = −iA, A = 10
    x = np.linspace(0, L, 37)
    k = 4 * np.pi / L
    assert np.allclose(c.evaluate(x), 3.0 + 10.0 * np.sin(k * x))
    assert np.allclose(c.slope(x), 10.0 * k * np.cos(k * x))
    assert c.mean == 3.0 and c.dominant_mode == 2 and c.wavelength == L / 2
    assert c.amplitude == pytest.approx(10.0, rel=1e-4)
    flat = band.Centreline.flat(-7.0, L, H)
    assert np.all(flat.evaluate(x) == -7.0) and not flat.slope(x).any()
    assert flat.amplitude == 0.0 and flat.wavelength == math.inf


def lattice_band(y0, width, rows_per_sigma=2, per_row=360):
    """Particles on a regular lattice filling [y0 − width/2, y0 + width/2): exact, noise-free density."""
    dy = 1.0 / rows_per_sigma
    ys = y0 - width / 2 + dy * (np.arange(int(round(width / dy))) + 0.5)
    xs = (np.arange(per_row) + 0.5) * L / per_row
    X, Y = np.meshgrid(xs, ys)
    return X.ravel(), Y.ravel()


def test_the_smoothed_frame_is_an_exponential_moving_average_of_the_fits():
    L, H = 180.0, 180.0
    sm = band.CentrelineSmoother(10.0)
    first = band.Centreline.from_modes(2.0, [1.0], L, H)
    assert sm.update(0.0, first) is first  # the first band starts the average
    later = band.Centreline.from_modes(4.0, [3.0 - 1.0j], L, H)
    got = sm.update(5.0, later)
    w = 1 - math.exp(-0.5)  # Δt/τ = 5/10
    assert got.coeffs == pytest.approx(first.coeffs + w * (later.coeffs - first.coeffs), rel=1e-12)
    no_band = band.Centreline(L, H, np.full(2, np.nan + 0j), has_band=False)
    assert sm.update(6.0, no_band) is got  # a fit without a band leaves the frame where it was
    # a stationary series of noisy fits: the frame's scatter shrinks as √(Δt/(2τ)) for Δt ≪ τ
    rng = np.random.default_rng(2)
    sm = band.CentrelineSmoother(10.0)
    means = [sm.update(0.2 * k, band.Centreline.flat(rng.normal(0.0, 1.0), L, H)).mean for k in range(20000)]
    assert np.std(means[1000:]) == pytest.approx(math.sqrt(0.2 / 20.0), rel=0.15)
    raw = band.CentrelineSmoother(0.0)
    assert raw.update(1.0, later) is later and raw.update(2.0, no_band) is None
    with pytest.raises(InputError, match="band_frame_time"):
        band.CentrelineSmoother(-1.0)


def test_flat_lattice_band_is_recovered_exactly():
    y0, width, per_row = 12.0, 20.0, 360
    x, y = lattice_band(y0, width, per_row=per_row)
    c = band.centreline(x, y, L, H)
    assert c.has_band
    assert c.mean == pytest.approx(y0, abs=1e-9)
    assert c.amplitude == pytest.approx(0.0, abs=1e-9)
    assert np.allclose(c.column_y, y0, atol=1e-9)
    _, p = frame_profiles([(x, y)], [c])
    expect = np.where(np.abs(p.y) < width / 2, 2 * per_row * AP / L, 0.0)  # two rows per 1σ slab
    assert np.allclose(p.nu[0], expect, rtol=1e-12, atol=1e-15)
    assert band.profile_width(p.y, p.nu[0]) == pytest.approx(width, abs=1.0)  # top-hat: FWHM = width ± a slab
    # slabs: exactly the accessible ỹ range [−Δ/2 − y0, Δ/2 − y0]
    assert p.y_edges[0] == -H / 2 - y0 and p.y_edges[-1] == H / 2 - y0
    assert p.meta["frame"] == "band"


def test_flat_centreline_frame_equals_the_x_averaged_accumulator(rng):
    """With a flat centreline at an integer height the band frame is the lab frame shifted by y0:
    every field and error must equal ProfileAccumulator's on the shifted slabs."""
    y0, U = 23.0, 2.0
    acc = band.BandFrameAccumulator(H, L, U=U, blocks=4)
    ref = ProfileAccumulator(np.arange(-H / 2, H / 2 + 0.5, 1.0), L, U=U, blocks=4)
    cl = band.Centreline.flat(y0, L, H)
    for w in range(2):
        for f in range(8):
            x, y = join(vertical_band(rng, 3000, y0, s=5.0), gas(rng, 2000))
            y = np.clip(y, -WALL, WALL)
            vx = 0.5 * U * np.tanh(y / 30) + 0.2 * rng.standard_normal(x.size)
            vy = 0.1 * rng.standard_normal(x.size)
            acc.add(f, x, y, vx, vy, cl)
            ref.add(f, y, vx, vy)
        acc.close_window(8 * w, 8 * (w + 1))
        ref.close_window(8 * w, 8 * (w + 1))
    p, q = acc.profiles(), ref.profiles()
    assert np.allclose(p.y_edges, q.y_edges - y0)
    for k in FIELDS:
        for name in (k, k + "_err"):
            a, b = getattr(p, name), getattr(q, name)
            assert np.array_equal(np.isnan(a), np.isnan(b)), name
            assert np.allclose(a[np.isfinite(a)], b[np.isfinite(b)], rtol=1e-10, atol=1e-13), name


def test_velocity_units_and_temperature(rng):
    """u = 2v/U and θ = 8T/U² (Eq. 11, about the slab's mean flow) for a known drifting Maxwellian."""
    U, v0, T = 2.0, 0.5, 0.09
    x, y = vertical_band(rng, 200_000, 0.0, s=3.0)
    vx = v0 + math.sqrt(T) * rng.standard_normal(x.size)
    vy = math.sqrt(T) * rng.standard_normal(x.size)
    acc = band.BandFrameAccumulator(H, L, U=U)
    acc.add(0.0, x, y, vx, vy, band.Centreline.flat(0.0, L, H))
    acc.close_window(0, 1)
    p = acc.profiles()
    core = np.abs(p.y) < 2
    assert np.allclose(p.ux[0][core], 2 * v0 / U, atol=0.01)
    assert np.allclose(p.uy[0][core], 0.0, atol=0.01)
    assert np.allclose(p.theta[0][core], 8 * T / U**2, rtol=0.03)


@pytest.mark.parametrize("y0", [0.0, 37.5, -80.0, 80.0])
def test_flat_gaussian_band_anywhere_including_near_a_wall(rng, y0):
    x, y = join(vertical_band(rng, 4000, y0, s=4.0), gas(rng, 1000))
    y = np.clip(y, -WALL, WALL)
    c = band.centreline(x, y, L, H)
    assert c.has_band
    assert c.mean == pytest.approx(y0, abs=0.5)
    assert c.amplitude < 1.0
    _, p = frame_profiles([(x, y)], [c])
    assert abs(p.y[np.nanargmax(p.nu[0])]) <= 1.5
    assert band.profile_width(p.y, p.nu[0]) == pytest.approx(FWHM * math.sqrt(4.0**2 + 1 / 12), rel=0.12)


@pytest.mark.parametrize("A, m", [(20.0, 2), (30.0, 1), (12.0, 3)])
@pytest.mark.parametrize("method", ["centroid", "parabola"])
def test_sinusoidal_band_amplitude_mode_and_phase(rng, A, m, method):
    y0 = 5.0
    x, y = join(vertical_band(rng, 4000, y0, A=A, m=m, s=3.0), gas(rng, 1000))
    c = band.centreline(x, y, L, H, method=method)
    assert c.has_band
    assert c.dominant_mode == m and c.wavelength == L / m
    assert c.amplitude == pytest.approx(A, rel=0.08)
    assert c.mean == pytest.approx(y0, abs=0.6)
    assert abs(c.modes[m - 1] - (-1j * A)) < 0.1 * A  # A sin(kx) ↔ c_m = −iA
    assert np.sum(np.abs(np.delete(c.modes, m - 1))) < 0.1 * A


def test_band_frame_profile_has_the_band_width_and_is_narrower_than_x_averaged(rng):
    """Normal thickness s = 3σ on 10 sin(4πx/L) (curvature radius 20σ ≫ s): band-frame FWHM within
    10 % of 2.355 s, peak ν within 10 % of N_b (π/4) / (arc length √(2π) s), x-averaged profile ≥ 2.5× wider."""
    A, m, s, nb, y0 = 10.0, 2, 3.0, 4000, -15.0
    frames = [join(normal_band(rng, nb, y0, A, m, s), gas(rng, 1000)) for _ in range(4)]
    cls = [band.centreline(x, y, L, H) for x, y in frames]
    assert all(c.has_band and c.dominant_mode == m for c in cls)
    _, p = frame_profiles(frames, cls)
    width = band.profile_width(p.y, p.nu[0])
    assert width == pytest.approx(FWHM * math.sqrt(s**2 + 1 / 12), rel=0.10)
    xs = np.linspace(0, L, 4001)[:-1]
    k = 2 * np.pi * m / L
    arc = np.mean(np.sqrt(1 + (A * k * np.cos(k * xs)) ** 2)) * L
    peak = (nb * AP / (arc * math.sqrt(2 * math.pi) * s)) + 1000 * AP / (L * H)
    assert np.nanmax(p.nu[0]) == pytest.approx(peak, rel=0.10)
    ref = ProfileAccumulator(np.arange(-H / 2, H / 2 + 0.5, 1.0), L)
    for x, y in frames:
        ref.add(0.0, y, 0 * y, 0 * y)
    ref.close_window(0, 4)
    q = ref.profiles()
    assert band.profile_width(q.y, q.nu[0]) > 2.5 * width


def test_mass_is_conserved_in_the_band_frame(rng):
    frames = [join(normal_band(rng, 3500, 30.0, 25.0, 1, 5.0), gas(rng, 1500)) for _ in range(3)]
    acc, p = frame_profiles(frames, [band.centreline(x, y, L, H) for x, y in frames])
    area = acc.window_area()[0]
    n = sum(x.size for x, _ in frames) / len(frames)
    assert np.nansum(p.nu[0] * area) == pytest.approx(n * AP, rel=1e-12)
    assert area.sum() == pytest.approx(L * H, rel=1e-12)  # the whole channel, however tilted
    # flat band on the slab lattice: every slab fully in or out, so ∫ν dỹ · L = N πσ²/4 too
    x, y = join(vertical_band(rng, 3000, -40.0, s=6.0), gas(rng, 2000))
    y = np.clip(y, -WALL, WALL)
    _, pf = frame_profiles([(x, y)], [band.Centreline.flat(-40.0, L, H)])
    assert np.sum(pf.nu[0] * pf.h) * L == pytest.approx(x.size * AP, rel=1e-12)


def test_accessible_area_makes_partly_reached_slabs_right(rng):
    """A uniform gas seen from an imposed undulating centreline: ν = ν̄ also in the ỹ slabs that
    only some x-columns reach; dividing by L·h instead would fall towards 0 there."""
    cl = band.Centreline.from_modes(10.0, [-25j], L, H)  # 10 + 25 sin(2πx/L)
    frames = [gas(rng, 5000) for _ in range(30)]
    acc, p = frame_profiles(frames, [cl] * len(frames))
    area = acc.window_area()[0]
    frac = area / (L * p.h)
    nubar = 5000 * AP / (L * H)
    part = (frac > 0.15) & (frac < 0.85)
    assert part.sum() >= 20  # the undulation leaves a wide partly-reached zone
    counts = p.nu[0] * area * len(frames) / AP
    z = (p.nu[0][part] - nubar) / (nubar / np.sqrt(counts[part]))
    assert np.sqrt(np.mean(z**2)) < 1.5  # Poisson-consistent with ν̄
    naive = p.nu[0][part] * frac[part]
    assert np.mean(naive) < 0.7 * nubar


# -- no band, structure factor -------------------------------------------------------------------------------
def test_uniform_gas_has_no_band_and_unit_structure_factor(rng):
    frames = [gas(rng, 5000) for _ in range(50)]
    cls = [band.centreline(x, y, L, H) for x, y in frames[:5]]
    assert not any(c.has_band for c in cls)
    assert all(math.isnan(c.amplitude) and math.isnan(c.wavelength) and math.isnan(c.mean) for c in cls)
    assert all(c.contrast < 2.2 for c in cls)
    k, S = band.structure_factor(np.array([x for x, _ in frames]), L, modes=10)
    assert np.allclose(k, 2 * np.pi * np.arange(1, 11) / L)
    assert S.mean() == pytest.approx(1.0, abs=0.15)  # 500 exponential(1) variates: ±0.045
    assert np.all((S > 0.6) & (S < 1.5))
    # no band: the accumulator skips the frame, the window stays, all NaN
    acc = band.BandFrameAccumulator(H, L)
    assert acc.add(0.0, *frames[0], np.zeros(5000), np.zeros(5000)) is False
    acc.close_window(0, 1)
    with pytest.raises(InputError, match="band"):
        acc.profiles()
    x, y = join(vertical_band(rng, 4000, 0.0), gas(rng, 1000))
    assert acc.add(1.0, x, y, np.zeros_like(x), np.zeros_like(x)) is True  # centreline fitted here
    acc.close_window(1, 2)
    p = acc.profiles()
    assert np.all(np.isnan(p.nu[0])) and np.nanmax(p.nu[1]) > 0.2
    assert p.meta["skipped"] == [1, 0] and p.meta["frames"] == [0, 1]


def test_structure_factor_exact_and_modulated(rng):
    n = 1000
    x = (np.arange(n) + 0.25) * L / n  # a perfect lattice: no density fluctuation below k = 2πN/L
    k, S = band.structure_factor(x, L, modes=5)
    assert np.allclose(S, 0.0, atol=1e-18 * n)
    _, S_n = band.structure_factor(x, L / n, modes=1)  # one particle per period: S = N
    assert S_n[0] == pytest.approx(n)
    # density ∝ 1 + a cos(3·2πx/L): ⟨S(k_3)⟩ = 1 + (N − 1) a²/4, others ≈ 1
    a, m0, N, F = 0.3, 3, 2000, 40
    frames = []
    for _ in range(F):
        xs = rng.uniform(0, L, 3 * N)
        keep = rng.uniform(0, 1 + a, xs.size) < 1 + a * np.cos(2 * np.pi * m0 * xs / L)
        frames.append(xs[keep][:N])
    _, S = band.structure_factor(np.array(frames), L, modes=6)
    assert S[m0 - 1] == pytest.approx(1 + (N - 1) * a**2 / 4, rel=0.15)
    assert np.all(np.abs(np.delete(S, m0 - 1) - 1) < 0.6)


# -- band motion -----------------------------------------------------------------------------------------------------
def test_drift_of_a_fluctuating_band(rng):
    """y_c = y0 + v t + AR(1) wander: the speed is recovered within its error, z-scores of unit spread."""
    n, dt, v, R = 4000, 0.5, 0.004, 80
    t = dt * np.arange(n)
    noise = 3.0 * ar1(0.95, n, R, rng)
    res = np.array([band.drift(t, 10 + v * t + z) for z in noise])
    z = (res[:, 0] - v) / res[:, 1]
    assert 0.8 < np.std(z) < 1.3
    assert abs(np.mean(res[:, 0]) - v) < 4 * np.std(res[:, 0]) / math.sqrt(R)
    one = band.drift(t, 10 + v * t + noise[0])
    assert abs(one.speed - v) < 3.5 * one.error and one.error < 0.3 * v


def test_diffusion_and_drift_of_a_random_walking_band(rng):
    """y_c = y0 + v t + random walk (D) + position noise: D recovered, its error matches the replica scatter;
    the diffusive drift error is right while the stationary one is far too small."""
    n, dt, v, D, R = 20_000, 0.5, 0.002, 0.05, 40
    t = dt * np.arange(n)
    Ds, Derr, zd, zs = [], [], [], []
    for _ in range(R):
        y = 10 + v * t + np.cumsum(math.sqrt(2 * D * dt) * rng.standard_normal(n)) + 0.5 * rng.standard_normal(n)
        d = band.diffusion(t, y)
        Ds.append(d.coefficient)
        Derr.append(d.error)
        zd.append((band.drift(t, y, model="diffusive").speed - v) / band.drift(t, y, model="diffusive").error)
        zs.append((band.drift(t, y).speed - v) / band.drift(t, y).error)
    Ds = np.array(Ds)
    assert Ds.mean() == pytest.approx(D, rel=0.06)
    assert np.mean(Derr) == pytest.approx(np.std(Ds, ddof=1), rel=0.3)
    assert 0.7 < np.std(zd) < 1.35
    assert np.std(zs) > 2.5
    # exact case: a straight line is all drift, so nothing is left to diffuse
    assert band.diffusion(t, 3.0 + 0.1 * t).coefficient == pytest.approx(0.0, abs=1e-12)


def test_kymograph_arrays():
    nu = np.arange(12.0).reshape(3, 4) / 20
    p = Profiles(y_edges=[-2, -1, 0, 1, 2], t_start=[0, 4, 8], t_end=[4, 8, 12], nu=nu, ux=nu, uy=nu, theta=nu)
    later = Profiles(y_edges=[-2, -1, 0, 1, 2], t_start=[12], t_end=[16], nu=nu[:1], ux=nu[:1], uy=nu[:1],
                     theta=nu[:1])
    t, y, k = band.kymograph(p)
    assert np.array_equal(t, [2, 6, 10]) and np.array_equal(y, [-1.5, -0.5, 0.5, 1.5])
    assert k.shape == (4, 3) and np.array_equal(k, nu.T)
    t2, _, k2 = band.kymograph([p, later])
    assert np.array_equal(t2, [2, 6, 10, 14]) and np.array_equal(k2[:, 3], nu[0])


# -- seed ensemble ----------------------------------------------------------------------------------------------------
def _bp(edges, t0s, nu, theta, seed):
    nu = np.asarray(nu, float)
    return Profiles(y_edges=edges, t_start=t0s, t_end=[t + 1 for t in t0s], nu=nu, ux=theta, uy=0 * nu,
                    theta=theta, meta={"frame": "band", "seed": seed})


def test_average_band_frame_weights_and_lattice():
    # seed 1 on slabs [0, 1, 2, 3]; two windows: ν plain, θ ν-weighted
    a = _bp([0.0, 1.0, 2.0, 3.0], [0, 1], [[1.0, 2.0, 1.0], [3.0, 2.0, 1.0]], [[2.0, 4.0, 1.0], [6.0, 4.0, 3.0]], 1)
    # seed 2 one slab higher on the same lattice
    b = _bp([1.0, 2.0, 3.0, 4.0], [0, 1], [[2.0, 2.0, 4.0], [2.0, 2.0, 4.0]], [[1.0, 1.0, 2.0], [1.0, 1.0, 2.0]], 2)
    out = band.average_band_frame([a, b], n_blocks=2)
    assert np.array_equal(out.y_edges, [0, 1, 2, 3, 4])
    # per seed: a → ν (2, 2, 1), θ ((2+18)/4, 4, (1+3)/2) = (5, 4, 2);  b → ν (2, 2, 4), θ (1, 1, 2)
    assert np.allclose(out.nu[0], [2.0, 2.0, 1.5, 4.0])  # plain mean of the seeds where present
    assert np.allclose(out.theta[0], [5.0, 2.5, 1.5, 2.0])
    assert np.allclose(out.theta_err[0][1:3], [1.5, 0.5]) and np.isnan(out.theta_err[0][0])
    nu_w = band.average_band_frame([a, b], seed_weighting="nu")
    assert nu_w.theta[0][1] == pytest.approx((2 * 4 + 2 * 1) / 4) and nu_w.theta[0][2] == pytest.approx((1 * 2 + 2 * 1) / 3)
    assert nu_w.meta["n_seeds"] == 2 and nu_w.meta["frame"] == "band"
    # one seed: block error over its windows; window selection by [t0, t1]
    one = band.average_band_frame([a], t0=1, t1=2)
    assert np.allclose(one.nu[0], [3.0, 2.0, 1.0]) and one.meta["error"] == "blocks"
    shifted = _bp([0.5, 1.5, 2.5, 3.5], [0], [[1.0, 1.0, 1.0]], [[1.0, 1.0, 1.0]], 3)
    with pytest.raises(InputError, match="lattice"):
        band.average_band_frame([a, shifted])
    with pytest.raises(InputError, match="window"):
        band.average_band_frame([a], t0=50, t1=60)


def test_average_band_frame_matches_the_x_averaged_window_rule():
    measurements = pytest.importorskip("shearstudy.study.measurements")
    rng = np.random.default_rng(5)
    nu = rng.uniform(0.01, 0.8, (6, 7))
    nu[2, 3] = np.nan
    th = rng.uniform(0.1, 2.0, (6, 7))
    p = Profiles(y_edges=np.arange(8.0), t_start=np.arange(6.0), t_end=np.arange(1.0, 7.0), nu=nu,
                 ux=th * 0.5, uy=th * 0.1, theta=th, meta={"frame": "band"})
    ref = measurements.average_windows(p, np.arange(6))
    out = band.average_band_frame([p])
    for k in FIELDS:
        assert np.allclose(getattr(out, k)[0], ref[k], equal_nan=True), k


# -- bad input --------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("call, word", [
    (lambda: band.centreline([1.0], [0.0], -1.0, H), "L"),
    (lambda: band.centreline([1.0], [0.0], L, H, modes=20), "modes"),
    (lambda: band.centreline([1.0], [0.0], L, H, column=500.0), "column"),
    (lambda: band.centreline([1.0], [0.0], L, H, method="max"), "method"),
    (lambda: band.centreline([1.0, 2.0], [0.0], L, H), "y"),
    (lambda: band.centreline([np.nan], [0.0], L, H), "x"),
    (lambda: band.BandFrameAccumulator(H, L, span=10.0), "span"),
    (lambda: band.BandFrameAccumulator(H, L, blocks=0), "blocks"),
    (lambda: band.BandFrameAccumulator(H, L).add(0, [1.0], [0.0], [0.0], [0.0], "flat"), "centreline"),
    (lambda: band.BandFrameAccumulator(H, L).profiles(), "window"),
    (lambda: band.drift([0, 1, 2, 3], [0, 1, 2, 3], model="ballistic"), "model"),
    (lambda: band.diffusion([0, 1, 3, 4] * 10, np.zeros(40)), "t"),
    (lambda: band.diffusion(np.arange(40.0), np.zeros(40), n_blocks=10), "n_blocks"),
    (lambda: band.structure_factor([1.0, 2.0], L, modes=0), "modes"),
    (lambda: band.kymograph([]), "profiles"),
    (lambda: band.average_band_frame([], 0, 1), "profiles"),
])
def test_bad_input_raises_input_error(call, word):
    with pytest.raises(InputError, match=word) as exc:
        call()
    assert "\n" not in str(exc.value)
