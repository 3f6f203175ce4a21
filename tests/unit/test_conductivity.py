"""The conductivity measurement of sheared channels (shearstudy.study.conductivity, docs/closures.md §7): the
fit of q = aA + bB, the stencils' slopes, the knots the calibration makes of the bins, and the closure's κ."""

import importlib.util
import math

import numpy as np
import pytest

from repo_paths import ANALYSIS
from shearstudy.study import conductivity as cond


def test_the_two_parameter_fit_of_a_hand_computed_three_slab_case():
    """A = (1, 0, 1), B = (0, 1, 1), q = (2, 3, 5.3), unit errors, no regressor errors: the normal equations
    [[2, 1], [1, 2]] (a, b) = (7.3, 8.3) give a = 2.1, b = 3.1, residuals (−0.1, −0.1, 0.1), χ² = 0.03 (below its
    one degree of freedom, so the covariance inv([[2, 1], [1, 2]]) = [[2, −1], [−1, 2]]/3 is not scaled); the
    regressors' cosine is 1/2.  With b held at 1: a₁ = Σ A(q − B)/Σ A² = (2 + 4.3)/2 = 3.15, and it moves by
    −Σ AB/Σ A² = −1/2 per unit of b."""
    A, B = np.array([1.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0])
    q, zero, one = np.array([2.0, 3.0, 5.3]), np.zeros(3), np.ones(3)
    f = cond.fit_multipliers(q, one, A, zero, B, zero)
    assert (f.a, f.b) == pytest.approx((2.1, 3.1), abs=1e-12)
    assert f.chi2 == pytest.approx(0.03, abs=1e-12) and f.dof == 1
    assert (f.a_err, f.b_err) == pytest.approx((math.sqrt(2 / 3), math.sqrt(2 / 3)), rel=1e-12)
    assert f.rho_ab == pytest.approx(-0.5, abs=1e-12)
    assert f.cos_AB == pytest.approx(0.5, abs=1e-12) and not f.ill_conditioned
    assert f.a1 == pytest.approx(3.15, abs=1e-12) and f.da1_db == pytest.approx(-0.5, abs=1e-12)


def test_synthetic_slabs_with_known_multipliers_and_noisy_gradients_are_recovered_within_their_errors():
    """Slabs whose A and B are independent give back a = 0.7, b = 2.5 from q = aA + bB when q and the regressors
    carry noise of known size; the effective-variance errors cover the truth (pulls below 3 over 20 draws, their
    spread near 1)."""
    rng = np.random.default_rng(4)
    pulls = []
    for _ in range(20):
        n = 60
        A_true, B_true = rng.normal(0, 1, n), rng.normal(0, 0.5, n)
        sA, sB, sq = 0.1 * np.ones(n), 0.05 * np.ones(n), 0.05 * np.ones(n)
        q = 0.7 * A_true + 2.5 * B_true + rng.normal(0, sq)
        f = cond.fit_multipliers(q, sq, A_true + rng.normal(0, sA), sA, B_true + rng.normal(0, sB), sB)
        pulls += [(f.a - 0.7) / f.a_err, (f.b - 2.5) / f.b_err]
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls) < 3.5)
    assert 0.6 < np.std(pulls) < 1.4


def test_collinear_gradients_are_flagged_ill_conditioned():
    """B proportional to A (as when P_yy = p(ν)θ ties ∂θ to ∂ν at one ν): |cos| = 1, the bin is ill-conditioned and
    only a + 3b is fixed, so the errors of a and b are large against that of a₁."""
    rng = np.random.default_rng(1)
    A = rng.normal(0, 1, 30)
    B = 3.0 * A * (1 + 1e-3 * rng.normal(0, 1, 30))
    q = 1.0 * A + 1.0 * B + rng.normal(0, 0.01, 30)
    f = cond.fit_multipliers(q, 0.01 * np.ones(30), A, np.zeros(30), B, np.zeros(30))
    assert f.ill_conditioned and abs(f.cos_AB) > 0.999 and abs(f.rho_ab) > 0.99
    assert f.a_err > 10 * f.a1_err
    assert f.a1 == pytest.approx(1.0, abs=5 * f.a1_err)


def test_stencils_give_the_slope_of_a_line_exactly_and_the_error_of_a_five_point_fit():
    """f = 2 + 0.3 y on 17 slabs of 1σ: 3 stencils of 5 (one slab left at each end), slope 0.3, means at the
    stencil centres; unit slab errors give the mean's error 1/√5 and the slope's 1/√10 (Σ(y − ȳ)² = 10)."""
    y = np.arange(17) - 8.0
    yc, m, me, s, se = cond.stencils(y, 2 + 0.3 * y, np.ones(17), half_width=2)
    assert np.allclose(yc, [-5.0, 0.0, 5.0]) and np.allclose(m, 2 + 0.3 * yc) and np.allclose(s, 0.3)
    assert np.allclose(me, 1 / math.sqrt(5)) and np.allclose(se, 1 / math.sqrt(10))


def _calibrate():
    spec = importlib.util.spec_from_file_location("calibrate", ANALYSIS / "closure" / "calibrate.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _bin(nu, a, b_det, n=5):
    return {"n": n, "nu_mean": nu, "a": a, "a_err": 0.1, "b": 2.0, "b_err": 0.3, "a1": a + 0.5, "a1_err": 0.05,
            "b_determined": b_det}


def test_the_calibration_takes_kappa_from_a1_where_b_is_undetermined_and_keeps_enskogs_lambda():
    """Knots start at (0, 1, 0); κ from a where b is determined, from a₁ (b = 1) elsewhere; λ only when b is
    determined in every bin; bins of fewer than 3 stencils skipped."""
    cal = _calibrate()
    kappa, lam, _ = cal.conduction_knots([_bin(0.1, 1.2, False), _bin(0.3, 0.8, True), _bin(0.5, 9.0, True, n=2)])
    assert kappa == {"nu": [0.0, 0.1, 0.3], "r": [1.0, 1.7, 0.8], "err": [0.0, 0.05, 0.1]}
    assert lam is None
    kappa, lam, _ = cal.conduction_knots([_bin(0.1, 1.2, True), _bin(0.3, 0.8, True)])
    assert kappa["r"] == [1.0, 1.2, 0.8] and lam == {"nu": [0.0, 0.1, 0.3], "r": [1.0, 2.0, 2.0], "err": [0.0, 0.3, 0.3]}


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_dem_calibrated_kappa_is_enskogs_times_the_stored_ratio_and_chapman_enskog_when_dilute(mu):
    """The shipped calibration holds κ/κ_E for each law, and the closure's κ is enskog's times it at every ν, and
    at ν → 0 it is enskog's (the curve passes through (0, 1)), whose elastic dilute limit is the 2D
    Chapman–Enskog κ₀* = √(2π)/8 (docs/closures.md §1); λ is enskog's unless the file holds its ratio."""
    from shearstudy import calibration
    from shearstudy.theory import kinetic as kt

    fits = calibration.closure_fits(mu)
    assert "kappa" in fits, f"the shipped calibration holds no kappa ratio for mu = {mu:g} (calibrate.py writes one per law)"
    e = 0.885
    nu = np.linspace(0.02, 0.78, 25)
    cal = kt.coefficients(nu, e, "dem-calibrated", {"mu": mu})
    ens = kt.coefficients(nu, e, "enskog")
    assert np.allclose(cal.kappa, ens.kappa * fits["kappa"](nu), rtol=1e-12)
    lam_ratio = fits["lam"](nu) if "lam" in fits else 1.0
    assert np.allclose(cal.lam, ens.lam * lam_ratio, rtol=1e-12)
    assert not np.allclose(fits["kappa"](nu), 1.0)  # the ratio the closure applies is a measured one, not 1
    tiny = kt.coefficients(1e-7, 1.0, "dem-calibrated", {"mu": mu})
    assert float(tiny.kappa) == pytest.approx(math.sqrt(2 * math.pi) / 8, rel=1e-4)


@pytest.mark.full
def test_a_small_real_channel_gives_the_per_atom_heat_flux_by_the_contacts_route_and_finite_stencils(tmp_path):
    """A real LAMMPS channel without friction (200 disks, Δ = 20σ, ν̄ = 0.3): the flow-frame q_y with its
    collisional part from the contacts equals the per-atom route of stress.npz within its errors (without friction
    both carry the same central forces; they differ only by how a contact is shared between slabs and by the steps
    summed), and the stencils of its bulk hold finite regressors."""
    from shearstudy import scene
    from shearstudy.dem.run import run_scene
    from shearstudy.study.local import steady_run

    s = scene.shipped("quick").with_values({"particles.n": 200, "box.height": 20.0, "box.nubar": 0.3,
                                            "contact.tangential": False, "time.t_end": 40.0, "measure.window": 2.0,
                                            "measure.stress": True, "measure.stress_pairs": True,
                                            "measure.dissipation": True})
    out = run_scene(s, tmp_path / "run", force=True, progress=False)
    q, qe, spin, _ = cond.flow_frame_heat_flux(out["run_dir"], 10.0, 40.0)
    per_atom = steady_run(out["run_dir"], 10.0, 40.0)
    assert np.all(spin == 0.0)
    z = (q - per_atom.qy) / np.hypot(qe, per_atom.qy_err)
    assert np.sqrt(np.mean(z**2)) < 1.0
    sl = cond.run_slabs(out["run_dir"], 10.0, 40.0, wall_layer=3.0, half_width=1)
    assert sl.y.size == 4 and np.all(np.isfinite(sl.A)) and np.all(np.isfinite(sl.B)) and np.all(sl.A_err > 0)
