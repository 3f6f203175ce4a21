"""2D hydrodynamics and linear stability (theory.hydro2d): the 2D residual's 1D limit, its Jacobian, the eigenproblem
against derivable spectra, conservation, a 1D-limit run, a seeded mode against the eigenvalue, the band finder."""

import numpy as np
import pytest

from shearstudy.theory import kinetic
from shearstudy.theory.hydro import HydroSystem
from shearstudy.theory.hydro.equations import steady_jacobian
from shearstudy.theory.hydro.solve import Settings, newton_step
from shearstudy.theory.hydro2d import stability as stb
from shearstudy.theory.hydro2d.equations import Hydro2D
from shearstudy.theory.hydro2d.measure import band_of
from shearstudy.theory.hydro2d.solve import integrate


@pytest.fixture(scope="module")
def sheared():
    """A small sheared channel in its discrete 1D steady state (Δ = 16σ, h = 2σ, ν̄ = 0.2, e = 0.85)."""
    return stb.steady_base(HydroSystem(16.0, 2.0, 0.85, closure="garzo-dufty"), 0.2)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_x_uniform_2d_residual_is_the_1d_residual_in_every_column(sheared, model):
    """Off the steady state too (a perturbed state): every x-flux difference vanishes and the y part is the 1D one."""
    line = HydroSystem(16.0, 2.0, 0.85, model=model, closure="garzo-dufty")
    rng = np.random.default_rng(3)
    val = np.array(sheared.var.value) * (1 + 0.02 * rng.standard_normal((5, line.N)))
    val[2] += 1e-3 * rng.standard_normal(line.N)
    box = Hydro2D.like(line, 6.0, 2.0)
    box.val[:] = val[:, None, :]
    r1 = line.residual(val)
    assert np.max(np.abs(r1)) > 1e-4  # not a steady state
    assert np.max(np.abs(box.residual() - r1[:, None, :])) < 1e-14 * np.max(np.abs(r1)) * 1e3


@pytest.mark.full
def test_coloured_2d_jacobian_is_the_dense_finite_difference():
    """The colouring assumes a residual depends on columns ±1 and rows ±2 only; a dense FD on a tiny x-varying box."""
    box = Hydro2D(6.0, 2.0, 6.0, 1.0, 0.85, closure="garzo-dufty")
    rng = np.random.default_rng(4)
    y = box.y[None, :]
    x = box.x[:, None]
    box.set_state(0.25 + 0.05 * np.cos(2 * np.pi * x / 6.0) * np.cos(y), 0.2 * y + 0.05 * np.sin(2 * np.pi * x / 6.0),
                  0.01 * rng.standard_normal((box.Nx, box.N)), 0.3 + 0.02 * rng.standard_normal((box.Nx, box.N)))
    J = box.jacobian().toarray()
    v0 = box.val.copy()
    r0 = box.residual(v0)
    scale = np.maximum(np.abs(v0), 1e-3)
    scale[1] = np.maximum(np.abs(v0[1]), 1e-2)
    scale[2] = 1e-2
    dense = np.zeros_like(J)
    for c in range(v0.size):
        v = v0.ravel().copy()
        d = 1e-7 * scale.ravel()[c]
        v[c] += d
        dense[:, c] = (box.residual(v.reshape(v0.shape)) - r0).ravel() / d
    assert np.max(np.abs(J - dense)) <= 1e-12 * np.max(np.abs(dense))


def test_quiescent_elastic_gas_has_the_discrete_navier_stokes_dispersion():
    """e = 1 at rest between smooth (φ = 0), adiabatic (Φ = 0), resting walls: the y-uniform modes are exact.

    Linearised (docs/physics.md §11) with central x differences, ik → i sin(k h_x)/h_x and k² → 4 sin²(k h_x/2)/h_x²:
    s n = −ν₀ ik u, ν₀ s u = −ik(θ₀ p′ n + p₀ T) − (ξ + η/2)θ₀^½ k² u, ν₀ s T = −2 p₀θ₀ ik u − 2κθ₀^½ k² T.
    The two sound modes and the heat mode must be eigenvalues of the operator."""
    nu0, th0 = 0.2, 0.7
    line = HydroSystem(6.0, 1.0, 1.0, phi=0.0, Phi=0.0, wall_speed=0.0)
    line.set_state(nu0, 0.0, 0.0, th0)
    op = stb.operator(line, hx=0.5)
    c = kinetic.coefficients(nu0, 1.0)
    sq = np.sqrt(th0)
    for k in (0.1, 0.7):
        s = np.array([m.s for m in stb.spectrum(op, k)])
        K1, K2 = np.sin(k * op.hx) / op.hx, 4 * np.sin(k * op.hx / 2) ** 2 / op.hx**2
        A = np.array([[0, -1j * nu0 * K1, 0],
                      [-1j * K1 * th0 * c.dp / nu0, -(c.xi + 0.5 * c.eta) * sq * K2 / nu0, -1j * K1 * c.p / nu0],
                      [0, -2j * K1 * c.p * th0 / nu0, -2 * c.kappa * sq * K2 / nu0]])
        for a in np.linalg.eigvals(A):
            assert np.min(np.abs(s - a)) < 1e-7 * abs(a)


def test_k0_operator_is_the_1d_jacobian_and_its_steady_state_is_stable(sheared):
    """L(0) = J₀ + J₊ + J₋ from the 2D residual equals the 1D hydro's own Jacobian; its spectrum has the mass
    mode at s = 0 (the steady states form a family in the mass) and every other mode decays."""
    op = stb.operator(sheared, hx=1.0)
    J1 = steady_jacobian(sheared, np.array(sheared.var.value)).toarray()
    assert np.max(np.abs(op.L(0.0).real - J1)) < 1e-5 * np.max(np.abs(J1))
    modes = stb.spectrum(op, 0.0)
    assert abs(modes[0].s) < 1e-12
    assert modes[1].s.real < 0 and all(m.s.real <= modes[1].s.real + 1e-15 for m in modes[1:])


def _varying(box, rng):
    """An x- and y-varying state with flow in both directions."""
    x, y = box.x[:, None], box.y[None, :]
    kx = 2 * np.pi / box.length
    box.set_state(0.25 + 0.08 * np.cos(kx * x) * np.cos(np.pi * y / box.height) + 0.01 * rng.standard_normal((box.Nx, box.N)),
                  0.1 * np.sin(kx * x) + 0.02 * y, 0.05 * np.cos(kx * x) * np.cos(np.pi * y / box.height),
                  0.3 + 0.05 * np.sin(kx * x + 0.3))


def test_mass_and_x_momentum_are_conserved_between_frictionless_walls():
    """φ = 0: the walls exert no traction on the gas, so Σνu_x (full model: the conserved form) and Σν stay put
    while the state moves (the walls still heat and cool: Φ > 0)."""
    rng = np.random.default_rng(5)
    box = Hydro2D(12.0, 2.0, 6.0, 1.0, 0.85, phi=0.0, Phi=0.24)
    _varying(box, rng)
    m0, p0, v0 = box.mass(), box.momentum_x(), box.val.copy()
    integrate(box, 2.0, 0.5, tol=1e-12)
    assert np.max(np.abs(box.val[0] - v0[0])) > 1e-3  # the density did move
    assert np.max(np.abs(box.val[1] - v0[1])) > 1e-3  # and the flow
    assert abs(box.mass() - m0) < 1e-12 * m0
    assert abs(box.momentum_x() - p0) < 1e-11 * np.sum(np.abs(v0[0] * v0[1])) * box.hx * box.h


def test_x_uniform_2d_run_is_the_1d_hydro(sheared):
    """From an x-uniform, unsteady state, backward-Euler steps of the 2D box and of the 1D hydro (its own Newton
    solver, same steps) give the same states to the Newton tolerance."""
    line = HydroSystem(16.0, 2.0, 0.85, closure="garzo-dufty")
    y = line.y
    line.set_state(0.2 + 0.05 * np.cos(np.pi * y / 16.0), np.array(sheared.field("ux")) * 0.5, 0.01 * np.sin(np.pi * y / 8.0),
                   sheared.field("theta") * (1 + 0.1 * np.cos(np.pi * y / 16.0)))
    box = Hydro2D.like(line, 6.0, 2.0)
    box.set_columns(line)
    st = Settings(h=2.0)
    for _ in range(2):
        line.update_old()
        newton_step(line, 0.5, 0.0, st, tol=1e-12)
    integrate(box, 1.0, 0.5, order=1, tol=1e-12)
    one = np.asarray(line.var.value)
    assert np.max(np.abs(one - box.val[:, 0, :])) > 0  # not trivially equal
    assert np.max(np.abs(box.val - one[:, None, :])) < 1e-10
    assert np.max(np.abs(one - np.asarray(sheared.var.value))) > 1e-3  # the state moved


def _seeded_rate(line, L, hx, dt, t_end):
    """Seed the leading eigenmode at k = 2π/L on its own base, integrate, and fit s from the mode's amplitude."""
    op = stb.operator(line, hx=hx)
    k = 2 * np.pi / L
    mode = stb.spectrum(op, k, vectors=True)[0]
    vec = np.array([mode.vector[n] for n in ("nu", "ux", "uy", "theta", "Pi")])
    box = Hydro2D.like(line, L, hx)
    box.set_columns(line)
    base = box.val.copy()
    phase = np.exp(1j * k * box.x)[None, :, None]
    box.val = base + 1e-6 * np.real(vec[:, None, :] * phase)
    run = integrate(box, t_end, dt, keep_every=t_end / 4, tol=1e-13)
    amp = [np.vdot(vec, 2 * np.mean((v - base) / phase, axis=1)) / np.vdot(vec, vec) for v in run.states]
    t = np.array(run.times)
    growth = np.polyfit(t, np.log(np.abs(amp)), 1)[0]
    freq = np.polyfit(t, np.unwrap(np.angle(amp)), 1)[0]
    return mode.s, complex(growth, freq)


def test_seeded_mode_grows_at_the_eigenvalue(sheared):
    """The leading k = 2π/18σ mode of the sheared channel (a wall mode travelling at 0.72 U/2, s ≈ −0.072 − 0.25i
    per 2σ/U), seeded at 1e-6 and integrated by BDF2 with dt = 0.5: growth rate and frequency within 1.5 % of |s|
    (measured 0.6 %: BDF2's error at |s| dt ≈ 0.13 is ≈ (|s| dt)²/3; the full-suite test checks its second order)."""
    s, measured = _seeded_rate(sheared, 18.0, 2.0, 0.5, 10.0)
    assert abs(measured - s) < 0.015 * abs(s)


@pytest.mark.full
def test_seeded_mode_rate_converges_at_second_order_in_dt(sheared):
    """Halving dt cuts the error of the measured s by ≈ 4 (BDF2; measured 4.0), and the extrapolation agrees to
    3e-4 |s| (measured 1.3e-4: the first step is backward Euler)."""
    s, a = _seeded_rate(sheared, 18.0, 2.0, 0.5, 10.0)
    _, b = _seeded_rate(sheared, 18.0, 2.0, 0.25, 10.0)
    assert 3.0 < abs(a - s) / abs(b - s) < 5.0
    assert abs((4 * b - a) / 3 - s) < 3e-4 * abs(s)


def test_band_of_a_sinuous_continuum_band_finds_its_amplitude_and_wavelength():
    """A dense band ν = ν_bg + ν_b exp(−(y − y_c(x))²/2w²), y_c = 2 + 5 sin(2πx/L), on the 2D grid: the shared
    centreline finder (shearstudy.bandline) returns the mean 2σ, amplitude 5σ and wavelength L."""
    box = Hydro2D(180.0, 4.0, 90.0, 1.0, 0.85)
    x, y = box.x[:, None], box.y[None, :]
    yc = 2.0 + 5.0 * np.sin(2 * np.pi * x / 180.0)
    box.set_state(0.05 + 0.6 * np.exp(-((y - yc) ** 2) / (2 * 6.0**2)), 0.0, 0.0, 0.1)
    b = band_of(box)
    assert b["has_band"]
    assert abs(b["mean"] - 2.0) < 0.1 and abs(b["amplitude"] - 5.0) < 0.15 and b["wavelength"] == 180.0
