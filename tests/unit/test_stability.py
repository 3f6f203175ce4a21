"""Linear stability about an x-uniform state (theory.hydro2d.stability) and the 2D residual's 1D limit."""

import numpy as np
import pytest

from shearstudy.theory import kinetic
from shearstudy.theory.hydro import HydroSystem
from shearstudy.theory.hydro.equations import steady_jacobian
from shearstudy.theory.hydro2d import stability as stb
from shearstudy.theory.hydro2d.equations import Hydro2D


@pytest.fixture(scope="module")
def sheared():
    """A small sheared channel in its discrete 1D steady state (Δ = 24σ, h = 2σ, ν̄ = 0.2, e = 0.85)."""
    line = HydroSystem(24.0, 2.0, 0.85, closure="garzo-dufty")
    return stb.steady_base(line, 0.2)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_x_uniform_2d_residual_is_the_1d_residual_in_every_column(sheared, model):
    """Off the steady state too (a perturbed state): every x-flux difference vanishes and the y part is the 1D one."""
    line = HydroSystem(24.0, 2.0, 0.85, model=model, closure="garzo-dufty")
    rng = np.random.default_rng(3)
    val = np.array(sheared.var.value) * (1 + 0.02 * rng.standard_normal((5, line.N)))
    val[2] += 1e-3 * rng.standard_normal(line.N)
    box = Hydro2D.like(line, 6.0, 2.0)
    box.val[:] = val[:, None, :]
    r1 = line.residual(val)
    assert np.max(np.abs(r1)) > 1e-4  # not a steady state
    assert np.max(np.abs(box.residual() - r1[:, None, :])) < 1e-14 * np.max(np.abs(r1)) * 1e3


def test_coloured_2d_jacobian_is_the_dense_finite_difference():
    """The colouring assumes a residual depends on columns ±1 and rows ±2 only; a dense FD on a tiny x-varying box."""
    box = Hydro2D(6.0, 2.0, 8.0, 1.0, 0.85, closure="garzo-dufty")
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

    Linearised (docs/physics.md §10) with central x differences, ik → i sin(k h_x)/h_x and k² → 4 sin²(k h_x/2)/h_x²:
    s n = −ν₀ ik u, ν₀ s u = −ik(θ₀ p′ n + p₀ T) − (ξ + η/2)θ₀^½ k² u, ν₀ s T = −2 p₀θ₀ ik u − 2κθ₀^½ k² T.
    The two sound modes and the heat mode must be eigenvalues of the operator."""
    nu0, th0 = 0.2, 0.7
    line = HydroSystem(10.0, 1.0, 1.0, phi=0.0, Phi=0.0, wall_speed=0.0)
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
