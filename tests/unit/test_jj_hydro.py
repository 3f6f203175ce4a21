"""The Johnson–Jackson boundary-value problem (steady.solve_jj) against the FiPy hydrodynamics' steady states.

Two independent methods for the same steady equations and walls: solve_jj (shooting + solve_bvp on the
half channel, collocation tolerance 1e-8) and the finite-volume hydrodynamics relaxed to its steady state
from a uniform state (second order in the mesh h, notes in tests/unit/test_hydro.py).  The hydro is run
on two meshes h and h/2 and Richardson-extrapolated, p_R = (4 p_{h/2} − p_h)/3; the BVP must agree with
the extrapolation to well within the size of the O(h²) error itself, and the mesh errors must shrink
by ≈ 4 per halving towards the BVP value (so the two converge to the same state).

Three cases: Δ = 30 in the default suite; marked ``full`` (3 and 9 s) Δ = 180 with rough, nearly lossless walls
and Δ = 600, e = 0.85, which the shooting alone could not solve before (the root of the wall energy condition
sits in a thin band of ε at the edge of existence).  The full sweep Δ ∈ {30, 180, 600, 1000} × e ∈ {0.7, 0.85, 0.95} × two wall laws is
marked ``slow`` (≈ 20 min on one core).
"""

import itertools

import numpy as np
import pytest

from shearstudy.theory import steady
from shearstudy.theory.hydro import HydroSystem, integrate, uniform_state

NUBAR = 0.121
WALLS = [(0.2, 0.24), (0.6, 0.05)]  # the paper's (φ, Φ) and a rougher, nearly lossless wall


def hydro_steady(e, phi, Phi, height, h):
    s = HydroSystem(height, h, e, "full", phi=phi, Phi=Phi)
    s.set_state(**uniform_state(s.y, NUBAR, height, theta0=1.0))
    out = integrate(s, 0.0, [], steady=True).outputs[-1]
    return {"p": out["p"], "tau": out["tau"], "nu0": out["nu0"]}


def compare(e, phi, Phi, height, h, tol_rel, tol_nu0):
    jj = steady.solve_jj(e, phi, Phi, NUBAR, height, use_hydro=False)
    assert jj.method.startswith("bvp"), jj.method
    coarse, fine = hydro_steady(e, phi, Phi, height, h), hydro_steady(e, phi, Phi, height, h / 2)
    ref = {"p": jj.p, "tau": jj.tau, "nu0": jj.nu0}
    for key in ("p", "tau", "nu0"):
        rich = (4 * fine[key] - coarse[key]) / 3
        err = abs(rich - ref[key]) / (abs(ref[key]) if key != "nu0" else 1.0)
        assert err < (tol_rel if key != "nu0" else tol_nu0), (key, ref[key], rich, coarse[key], fine[key])
        e_c, e_f = abs(coarse[key] - ref[key]), abs(fine[key] - ref[key])
        if e_c > 50 * max(abs(rich - ref[key]), 1e-14 * abs(ref[key])):  # mesh error well resolved: its order
            assert 2.5 < e_c / e_f < 5.5, (key, e_c, e_f)
    return jj


@pytest.mark.parametrize("e,phi,Phi,height,h", [
    pytest.param(0.85, 0.2, 0.24, 600.0, 4.0, marks=pytest.mark.full),  # wall-dense, wide: the shooting alone missed it
    pytest.param(0.7, 0.6, 0.05, 180.0, 4.0, marks=pytest.mark.full),  # centre maximum, nearly lossless rough walls
    (0.95, 0.2, 0.24, 30.0, 1.0),  # narrow channel, nearly elastic
])
def test_jj_matches_the_hydrodynamic_steady_state(e, phi, Phi, height, h):
    """p, τ to 2e-3 (relative) and ν(0) to 5e-4 against the Richardson extrapolation of two hydro meshes."""
    compare(e, phi, Phi, height, h, tol_rel=2e-3, tol_nu0=5e-4)


@pytest.mark.slow
@pytest.mark.parametrize("walls,height,e", list(itertools.product(WALLS, [30.0, 180.0, 600.0, 1000.0],
                                                                  [0.7, 0.85, 0.95])))
def test_jj_matches_hydro_over_the_sweep(walls, height, e):
    """The full sweep: hydro on h = min(2, Δ/60) and h/2 (Richardson), p and τ to 1e-3, ν(0) to 2e-4."""
    compare(e, *walls, height, min(2.0, height / 60.0), tol_rel=1e-3, tol_nu0=2e-4)


def test_jj_from_a_hydro_start_and_by_continuation_find_the_same_state():
    """Stages 3 and 2 of solve_jj (a start from a coarse hydro steady state; continuation in Δ from Δ/2)
    converge to the state stage 1 finds."""
    from shearstudy.theory.steady import jj as jj_mod

    e, phi, Phi, height = 0.85, 0.6, 0.05, 180.0
    direct = steady.solve_jj(e, phi, Phi, NUBAR, height)
    s = HydroSystem(height, 6.0, e, "full", phi=phi, Phi=Phi)
    s.set_state(**uniform_state(s.y, NUBAR, height, theta0=1.0))
    run = integrate(s, 0.0, [], steady=True)
    started = steady.solve_jj(e, phi, Phi, NUBAR, height, start=run)
    assert started.method == "bvp (from the given start)"
    quad, sol = jj_mod._continue_in_height(e, phi, Phi, NUBAR, height, True, 1.0, "paper")
    continued = jj_mod._state_from_bvp(quad, sol, NUBAR)
    for other in (started, continued):
        for key in ("p", "tau", "nu0", "nu_wall", "ux_wall"):
            assert getattr(other, key) == pytest.approx(getattr(direct, key), rel=1e-6), key
    np.testing.assert_allclose(np.interp(direct.y, continued.y, continued.nu), direct.nu, rtol=1e-6)
