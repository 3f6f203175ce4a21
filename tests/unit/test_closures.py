"""The closures of shearstudy.theory.kinetic against their source formulas, written out here independently.

Each reference is the source's formula in physical units (disks of mass m, diameter σ, temperature per
mass T, shear speed U), converted to the paper's units here with the unit definitions of Eqs. (19)-(20)
(stress ρ_pU²/4, heat flux ρ_pU³/8, loss ρ_pU³/(8σ), θ = 8T/U², ρ_p = 4m/(πσ²)): none of the package's
normalisation constants or helpers is used.  g(ν) is Eq. (24), also written out here.
"""

import json
import math

import numpy as np
import pytest

from shearstudy import calibration, cli
from shearstudy.errors import InputError
from shearstudy.theory import kinetic as kt

M, SIGMA, U, T = 1.0, 1.0, 1.0, 0.37  # any positive values: the paper-unit coefficients do not depend on them
RHO_P = 4 * M / (math.pi * SIGMA**2)
THETA = 8 * T / U**2
NU = np.array([0.02, 0.121, 0.3, 0.55, 0.72, 0.8])


def g_eq24(nu, e):
    """Eq. (24): Henderson's g_c switched to g_f with (1+e)νg_f = 1/(√(ν_c/ν) − 1) by a logistic."""
    nu = np.asarray(nu, float)
    gc = (1 - 7 * nu / 16) / (1 - nu) ** 2
    gf = 1.0 / ((1 + e) * nu * (np.sqrt(0.82 / nu) - 1))
    s = 1.0 / (1.0 + np.exp(-(nu - 0.7006) / 0.0111))
    return gc + (gf - gc) * s


def dlng_dlnnu(nu, e, h=1e-6):
    """ν ∂_ν ln g by a central difference of Eq. (24)."""
    return nu * (np.log(g_eq24(nu * (1 + h), e)) - np.log(g_eq24(nu * (1 - h), e))) / (2 * h * nu)


# -- conversions of physical coefficients to the paper's (Eqs. 19-21) -----------------------------------------
def paper_eta(mu):
    """P_xy = −μ ∂_y v_x (usual viscosity μ) against P*_xy = −(η/2) θ^½ ∂*_y u_x: η = 4μ/(σ ρ_p U θ^½)."""
    return 4 * mu / (SIGMA * RHO_P * U * math.sqrt(THETA))


def paper_xi(kappa_bulk):
    """−κ_b ∇·v against −ξ θ^½ ∇*·u: ξ = 2κ_b/(σ ρ_p U θ^½)."""
    return 2 * kappa_bulk / (SIGMA * RHO_P * U * math.sqrt(THETA))


def paper_kappa(K):
    """q = −K ∇T (T per mass) against q* = −κ θ^½ ∇*θ: κ = K/(σ ρ_p U θ^½)."""
    return K / (SIGMA * RHO_P * U * math.sqrt(THETA))


def paper_lambda(mu_n, nu):
    """q = −μ_n ∇n (n = 4ν/(πσ²)) against q* = −λ θ^{3/2} ∇*ν: λ = 8 μ_n (4/(πσ²)) / (σ ρ_p U³ θ^{3/2})."""
    return 8 * mu_n * 4 / (math.pi * SIGMA**2) / (SIGMA * RHO_P * U**3 * THETA**1.5)


def paper_loss(Gamma):
    """Energy loss per area and time against χ* in ρ_pU³/(8σ)."""
    return Gamma / (RHO_P * U**3 / (8 * SIGMA))


# -- the sources, d-dimensional as printed, evaluated at d = 2 ---------------------------------------------------
def mu0(d=2):
    """Dilute elastic shear viscosity (d+2)/8 Γ(d/2) π^{−(d−1)/2} σ^{1−d} √(m k_BT_abs), k_BT_abs = mT."""
    return (d + 2) / 8 * math.gamma(d / 2) * math.pi ** (-(d - 1) / 2) * SIGMA ** (1 - d) * math.sqrt(M * M * T)


def garzo_dufty(nu, e, d=2, sonine=True, cooling=True):
    """Garzó & Dufty, PRE 59, 5895 (1999), first Sonine approximation, in d dimensions (φ = ν, χ = g).

    ``sonine=False`` sets a₂ = 0 and ``cooling=False`` drops ζ* from the denominators and from μ:
    the Enskog coefficients without the cooling-rate corrections (Jenkins & Richman's level).
    Returns physical μ, κ_b, K (per mass), μ_n and the loss Γ, at temperature T.
    """
    a = e
    chi = g_eq24(nu, e)
    phi = nu
    a2 = 16 * (1 - a) * (1 - 2 * a * a) / (9 + 24 * d - a * (41 - 8 * d) + 30 * a * a * (1 - a)) if sonine else 0.0
    zeta = (d + 2) / (4 * d) * chi * (1 - a * a) * (1 + 3 * a2 / 16)
    zeta_tr = zeta if cooling else 0.0
    nu_eta = 3 / (4 * d) * chi * (1 - a + 2 * d / 3) * (1 + a) * (1 - a2 / 32)
    nu_kappa = (1 + a) / d * chi * ((d - 1) / 2 + 3 * (d + 8) * (1 - a) / 16 + (4 + 5 * d - 3 * (4 - d) * a) * a2 / 512)
    eta_k = (1 - 2 ** (d - 2) / (d + 2) * (1 + a) * (1 - 3 * a) * phi * chi) / (nu_eta - zeta_tr / 2)
    gamma = 2 ** (2 * d + 1) / (math.pi * (d + 2)) * phi**2 * chi * (1 + a) * (1 - a2 / 16)
    eta = eta_k * (1 + 2 ** (d - 1) / (d + 2) * phi * chi * (1 + a)) + d / (d + 2) * gamma
    kappa_k = (d - 1) / d * (1 + 2 * a2 + 3 * 2 ** (d - 3) / (d + 2) * phi * chi * (1 + a) ** 2
                             * (2 * a - 1 + a2 * (1 + a))) / (nu_kappa - 2 * zeta_tr)
    kappa = (kappa_k * (1 + 3 * 2 ** (d - 2) / (d + 2) * phi * chi * (1 + a))
             + 2 ** (2 * d + 1) * (d - 1) / ((d + 2) ** 2 * math.pi) * phi**2 * chi * (1 + a) * (1 + 7 * a2 / 16))
    dl = dlng_dlnnu(nu, e)
    mu_k = 2 / (2 * nu_kappa - 3 * zeta_tr) * ((1 + dl) * zeta_tr * kappa_k + (d - 1) / d * a2
                                               + 3 * 2 ** (d - 2) * (d - 1) / (d * (d + 2)) * phi * chi * (1 + dl / 2)
                                               * (1 + a) * (a * (a - 1) + a2 / 6 * (10 + 2 * d - 3 * a + 3 * a * a)))
    mu_star = mu_k * (1 + 3 * 2 ** (d - 2) / (d + 2) * phi * chi * (1 + a))
    m0 = mu0(d)
    kappa0 = d * (d + 2) / (2 * (d - 1)) * m0 / M  # per k_B: q = −κ ∇(k_B T_abs)
    n = 4 * nu / (math.pi * SIGMA**2)
    nu0 = n * M * T / m0  # ν₀ = n k_BT_abs/η₀
    T_abs = M * T
    return {"mu": m0 * eta, "kappa_bulk": m0 * gamma, "K": M * kappa0 * kappa,
            "mu_n": T_abs * kappa0 * mu_star / n, "Gamma": d / 2 * n * T_abs * zeta * nu0}


def paper_units(ref, nu):
    return {"eta": paper_eta(ref["mu"]), "xi": paper_xi(ref["kappa_bulk"]), "kappa": paper_kappa(ref["K"]),
            "lam": paper_lambda(ref["mu_n"], nu), "loss": paper_loss(ref["Gamma"]) / THETA**1.5}


@pytest.mark.parametrize("closure", kt.CLOSURES)
def test_every_closure_has_the_2d_chapman_enskog_dilute_elastic_limits(closure):
    """η* = κ* = √(2π)/8 as ν → 0 at e = 1 (the hard-disk values in the paper's scalings), λ = 0, no loss."""
    params = {"mu": 0.0} if closure in ("measured-cooling", "dem-calibrated") else None
    c = kt.coefficients([1e-10, 1e-9], 1.0, closure, params)
    assert c.closure == closure
    np.testing.assert_allclose(c.eta, math.sqrt(2 * math.pi) / 8, rtol=1e-8)
    np.testing.assert_allclose(c.kappa, math.sqrt(2 * math.pi) / 8, rtol=1e-8)
    # the same limit from the physical μ₀ of the sources, converted here
    assert paper_eta(mu0()) == pytest.approx(math.sqrt(2 * math.pi) / 8, rel=1e-12)
    assert paper_kappa(4 * mu0()) == pytest.approx(math.sqrt(2 * math.pi) / 8, rel=1e-12)
    dense = kt.coefficients(NU, 1.0, closure, params)
    np.testing.assert_allclose(dense.lam, 0.0, atol=1e-14)
    assert np.all(kt.chi(NU, 0.8, 0.3, 1.0, closure=closure, closure_params=params, dux=2.0) == 0.0)


def test_elastic_dense_coefficients_of_all_closures_are_2d_enskog():
    """At e = 1 every closure derived from the Enskog equation has Gass's 2D Enskog η/η₀ = 1/g + 2ν + (1 + 8/π)ν²g,
    and all but the paper's κ/κ₀ = 1/g + 3ν + (9/4 + 4/π)ν²g; the paper's κ has 8/π for 4/π (E5: its collisional
    part is doubled).  (``dem-calibrated`` carries measured dense ratios; its own test is below.)"""
    g = g_eq24(NU, 1.0)
    eta_ref = math.sqrt(2 * math.pi) / 8 * (1 / g + 2 * NU + (1 + 8 / math.pi) * NU**2 * g)
    kappa_ref = math.sqrt(2 * math.pi) / 8 * (1 / g + 3 * NU + (9 / 4 + 4 / math.pi) * NU**2 * g)
    kappa_paper = math.sqrt(2 * math.pi) / 8 * (1 / g + 3 * NU + (9 / 4 + 8 / math.pi) * NU**2 * g)
    for closure in (c for c in kt.CLOSURES if c != "dem-calibrated"):
        c = kt.coefficients(NU, 1.0, closure, {"mu": 0.2} if closure == "measured-cooling" else None)
        np.testing.assert_allclose(c.eta, eta_ref, rtol=1e-12)
        paper_like = closure in ("paper", "measured-cooling")
        np.testing.assert_allclose(c.kappa, kappa_paper if paper_like else kappa_ref, rtol=1e-12)
        np.testing.assert_allclose(c.xi, paper_xi(mu0() * 8 / math.pi * NU**2 * g * 2), rtol=1e-12)


@pytest.mark.parametrize("e", [0.95, 0.85, 0.7])
def test_enskog_reference_values(e):
    """``enskog`` = the 2D Enskog coefficients without cooling corrections (Jenkins & Richman 1985; GD at a₂ = 0,
    ζ* → 0), from the d-dimensional formulas at d = 2 and the unit conversions above; loss (E3):
    Γ = (4/√π)(1−e²) ρ_p ν² g T^{3/2}/σ, also written out directly."""
    ref = paper_units(garzo_dufty(NU, e, sonine=False, cooling=False), NU)
    c = kt.coefficients(NU, e, "enskog")
    for key in ("eta", "xi", "kappa", "lam"):
        np.testing.assert_allclose(getattr(c, key), ref[key], rtol=1e-6, err_msg=key)  # λ: ∂ln g by differences
    Gamma = 4 / math.sqrt(math.pi) * (1 - e * e) * RHO_P * NU**2 * g_eq24(NU, e) * T**1.5 / SIGMA
    np.testing.assert_allclose(paper_loss(Gamma), ref["loss"] * THETA**1.5, rtol=1e-12)
    np.testing.assert_allclose(kt.chi(NU, THETA, 0.0, e, closure="enskog"), paper_loss(Gamma), rtol=1e-12)
    assert c.chi_factor == 2.0


@pytest.mark.parametrize("e", [0.95, 0.85, 0.7])
def test_enskog_differs_from_the_paper_only_by_E3_E5_E6(e):
    """p, ξ, λ as in Table I; η: the kinetic term × 2/(1+e) (E6); κ: the collisional term halved (E5);
    the whole loss doubled, both its terms (E3)."""
    paper, ens = kt.coefficients(NU, e), kt.coefficients(NU, e, "enskog")
    for key in ("g", "nu2g", "dnu2g", "p", "dp", "xi", "lam"):
        np.testing.assert_array_equal(getattr(ens, key), getattr(paper, key))
    g = g_eq24(NU, e)
    G = NU * g
    eta_kinetic_printed = math.sqrt(math.pi / 2) / ((7 - 3 * e) * g) * (1 + (1 + e) * (3 * e + 1) * G / 4
                                                                         + (1 + e) ** 2 * (3 * e - 1) * G**2 / 8)
    np.testing.assert_allclose(ens.eta - paper.eta, eta_kinetic_printed * (2 / (1 + e) - 1), rtol=1e-10)
    kappa_collisional_printed = math.sqrt(2 * math.pi) / (2 * math.pi) * (1 + e) * NU**2 * g
    np.testing.assert_allclose(paper.kappa - ens.kappa, 0.5 * kappa_collisional_printed, rtol=1e-10)
    theta, duy = np.full(NU.size, 0.6), np.linspace(-0.4, 0.3, NU.size)
    np.testing.assert_allclose(kt.chi(NU, theta, duy, e, closure="enskog"), 2 * kt.chi(NU, theta, duy, e), rtol=1e-13)


def test_paper_lambda_is_the_enskog_collisional_density_gradient_term():
    """Table I's λ is GD's μ with a₂ = 0 and without the cooling-rate terms, d = 2 (independent check of Table I)."""
    for e in (0.9, 0.75):
        ref = paper_units(garzo_dufty(NU, e, sonine=False, cooling=False), NU)
        np.testing.assert_allclose(kt.lam(NU, e), ref["lam"], rtol=1e-6)


@pytest.mark.parametrize("e", [0.95, 0.85, 0.7, 0.5])
def test_garzo_dufty_reference_values(e):
    """``garzo-dufty`` against GD's d-dimensional first-Sonine formulas at d = 2 with a₂ and ζ*, in paper units."""
    ref = paper_units(garzo_dufty(NU, e), NU)
    c = kt.coefficients(NU, e, "garzo-dufty")
    for key in ("eta", "xi", "kappa", "lam"):
        np.testing.assert_allclose(getattr(c, key), ref[key], rtol=1e-6, err_msg=key)
    np.testing.assert_allclose(kt.chi(NU, THETA, 0.0, e, closure="garzo-dufty"), ref["loss"] * THETA**1.5, rtol=1e-12)
    a2 = 16 * (1 - e) * (1 - 2 * e * e) / (57 - 25 * e + 30 * e * e * (1 - e))
    assert kt.sonine_a2(e) == pytest.approx(a2, rel=1e-14)
    assert c.chi_factor == pytest.approx(2 * (1 + 3 * a2 / 16), rel=1e-14)


def test_garzo_dufty_approaches_enskog_linearly_as_e_to_1():
    """The Sonine and cooling corrections are O(1−e): (GD − enskog)/(1−e) tends to a limit as e → 1."""
    ratios = []
    for e in (0.99, 0.995, 0.9975):
        gd, ens = kt.coefficients(NU[:4], e, "garzo-dufty"), kt.coefficients(NU[:4], e, "enskog")
        ratios.append((gd.eta - ens.eta) / ens.eta / (1 - e))
    d1, d2 = np.abs(ratios[0] - ratios[1]), np.abs(ratios[1] - ratios[2])
    assert np.all(d2 < 0.6 * d1) and np.all(np.abs(ratios[2]) < 1.0)


@pytest.mark.parametrize("e", [0.85, 0.7])
def test_ekt_reference_values(e):
    """``ekt``: enskog, with the loss divided by L/σ = max(1, c R/R_u), R = |u_x′|/θ^½ and
    R_u² = 4(1−e²)ν²g/(√(2π) η_enskog) (uniform-shear heating (η/2)θ^½u_x′² = the Enskog loss)."""
    ens = paper_units(garzo_dufty(NU, e, sonine=False, cooling=False), NU)
    g = g_eq24(NU, e)
    R_u = np.sqrt(4 * (1 - e * e) * NU**2 * g / (math.sqrt(2 * math.pi) * ens["eta"]))
    theta = 0.5
    base = 2 * (1 - e * e) / math.sqrt(2 * math.pi) * NU**2 * g * theta**1.5
    for c_L in (1.0, 0.5, 3.0):
        for factor in (0.3, 2.0, 7.0):  # shear rates below and above the uniform-shear balance
            dux = factor * R_u * math.sqrt(theta)
            want = base / np.maximum(1.0, c_L * factor)
            got = kt.chi(NU, theta, 0.0, e, closure="ekt", closure_params={"c": c_L}, dux=dux)
            np.testing.assert_allclose(got, want, rtol=1e-12)
    c = kt.coefficients(NU, e, "ekt")
    np.testing.assert_allclose(c.eta, ens["eta"], rtol=1e-6)
    np.testing.assert_allclose(kt.chi(NU, theta, 0.0, e, closure="ekt"), base, rtol=1e-12)  # no shear: L = σ


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_measured_cooling_scales_eq23_by_the_calibration_ratio(mu):
    """``measured-cooling``: Table I and the loss of Eq. (23) × the measured ratio, read from the calibration."""
    ratio = calibration.load().cooling_ratio(mu).value
    c = kt.coefficients(NU, 0.85, "measured-cooling", {"mu": mu})
    paper = kt.coefficients(NU, 0.85)
    for key in ("eta", "kappa", "lam", "xi", "p"):
        np.testing.assert_array_equal(getattr(c, key), getattr(paper, key))
    assert c.chi_factor == ratio
    theta, duy = 0.4, -0.2
    eq23 = (1 - 0.85**2) / (4 * math.sqrt(2 * math.pi)) * NU**2 * g_eq24(NU, 0.85) * math.sqrt(theta) * (
        4 * theta - 3 * math.sqrt(math.pi / 2) * math.sqrt(theta) * duy)
    np.testing.assert_allclose(kt.chi(NU, theta, duy, 0.85, closure="measured-cooling", closure_params={"mu": mu}),
                               ratio * eq23, rtol=1e-12)


def test_coefficients_is_one_consistent_pass():
    """The frozen result: ν²g and its derivative agree with g, α′ with dp/dν, for a non-trivial closure."""
    c = kt.coefficients(NU, 0.8, "garzo-dufty")
    np.testing.assert_allclose(c.nu2g, NU**2 * g_eq24(NU, 0.8), rtol=1e-12)
    np.testing.assert_allclose(c.g, g_eq24(NU, 0.8), rtol=1e-12)
    h = 1e-6
    p = lambda x: 0.5 * x * (1 + 1.8 * x * g_eq24(x, 0.8))  # noqa: E731  Table I's p(ν)
    np.testing.assert_allclose(c.p, p(NU), rtol=1e-12)
    np.testing.assert_allclose(c.dp, (p(NU + h) - p(NU - h)) / (2 * h), rtol=1e-6)
    with pytest.raises(AttributeError):
        c.eta = 0.0  # frozen


@pytest.mark.parametrize("args,match", [
    (("wrong",), "closure = 'wrong' is not known; allowed: paper"),
    (("measured-cooling",), "needs closure_params"),
    (("measured-cooling", {"mu": 0.37}), "mu = 0.37 has no measured cooling ratio"),
    (("ekt", {"c": -1.0}), "must be a positive number"),
    (("enskog", {"c": 1.0}), "do not apply to closure 'enskog'"),
])
def test_closure_input_errors(args, match):
    with pytest.raises(InputError, match=match):
        kt.get_closure(*args)


@pytest.mark.parametrize("closure,extra,factor", [("paper", [], 1.0), ("enskog", [], 2.0),
                                                  ("measured-cooling", ["--mu", "0.2"], None)])
def test_theory_coeffs_cli_reports_closure_and_chi_factor(capsys, closure, extra, factor):
    argv = ["theory", "coeffs", "--closure", closure, "--e", "0.85", "--nu", "0.05,0.3", "--json", *extra]
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["closure"] == closure
    want = calibration.load().cooling_ratio(0.2).value if factor is None else factor
    assert out["chi_factor"] == want
    ref = kt.coefficients([0.05, 0.3], 0.85, closure, {"mu": 0.2} if factor is None else None)
    np.testing.assert_allclose(out["kappa"], ref.kappa, rtol=1e-15)


def test_theory_cli_closure_errors(capsys):
    assert cli.main(["theory", "coeffs", "--closure", "measured-cooling", "--e", "0.85", "--nu", "0.1"]) == 2
    assert "--mu" in capsys.readouterr().err
    assert cli.main(["theory", "coeffs", "--closure", "paper", "--mu", "0", "--e", "0.85", "--nu", "0.1"]) == 2
    assert "--mu applies to --closure measured-cooling" in capsys.readouterr().err


@pytest.mark.parametrize("e", [0.95, 0.85, 0.7])
def test_paper_reference_values(e):
    """``paper``: Table I as printed (κ with √(2π), E4) and Eq. (23), written out with g of Eq. (24)."""
    g = g_eq24(NU, e)
    G = NU * g
    eta = math.sqrt(math.pi / 2) * (1 / ((7 - 3 * e) * g) + (1 + e) * (3 * e + 1) * NU / (4 * (7 - 3 * e))
                                    + ((1 + e) * (3 * e - 1) / (8 * (7 - 3 * e)) + 1 / math.pi) * (1 + e) * NU * G)
    kappa = math.sqrt(2 * math.pi) * (1 / ((1 + e) * (19 - 15 * e) * g) + 3 * (2 * e * e + e + 1) * NU / (8 * (19 - 15 * e))
                                      + (9 * (1 + e) * (2 * e - 1) / (32 * (19 - 15 * e)) + 1 / (2 * math.pi))
                                      * (1 + e) * NU * G)
    h = 1e-6
    dn2g = ((NU + h) ** 2 * g_eq24(NU + h, e) - (NU - h) ** 2 * g_eq24(NU - h, e)) / (2 * h)
    lam = -math.sqrt(math.pi / 2) * 3 * e * (1 - e) / (16 * (19 - 15 * e)) * (4 / g + 3 * (1 + e) * NU) * dn2g / NU
    c = kt.coefficients(NU, e)
    np.testing.assert_allclose(c.p, 0.5 * NU * (1 + (1 + e) * G), rtol=1e-13)
    np.testing.assert_allclose(c.xi, (1 + e) * NU * G / math.sqrt(2 * math.pi), rtol=1e-13)
    np.testing.assert_allclose(c.eta, eta, rtol=1e-13)
    np.testing.assert_allclose(c.kappa, kappa, rtol=1e-13)
    np.testing.assert_allclose(c.lam, lam, rtol=1e-6)
    assert c.chi_factor == 1.0


# -- dem-calibrated: enskog times the ratios measured in homogeneous shear (docs/closures.md §7) -----------------
@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_dem_calibrated_is_enskog_times_the_shipped_fits_with_a_consistent_pressure_derivative(mu):
    """The closure reads its fits from the package calibration (written by analysis/closure/calibrate.py): η, p and
    the loss are enskog's times r(ν), dp/dν is the derivative of the scaled p (checked by central differences), the
    dilute limit is enskog's (r(0) = 1 by the fit's form), ξ is enskog's, and κ, λ are enskog's times their
    channel-measured ratios where the file holds them, else enskog's."""
    from shearstudy import calibration
    from shearstudy.theory import kinetic as kt

    fits = calibration.closure_fits(mu)
    e = 0.85
    nu = np.linspace(0.02, 0.78, 30)
    cal = kt.coefficients(nu, e, "dem-calibrated", {"mu": mu})
    ens = kt.coefficients(nu, e, "enskog")
    assert np.allclose(cal.eta, ens.eta * fits["eta"](nu), rtol=1e-12)
    assert np.allclose(cal.p, ens.p * fits["p"](nu), rtol=1e-12)
    assert np.allclose(cal.chi_factor, 2.0 * fits["loss"](nu), rtol=1e-12)
    for k in ("xi", "g"):
        assert np.allclose(getattr(cal, k), getattr(ens, k), rtol=1e-12)
    for k in ("kappa", "lam"):  # measured in sheared channels where the file holds them (test_conductivity.py)
        ratio = fits[k](nu) if k in fits else 1.0
        assert np.allclose(getattr(cal, k), getattr(ens, k) * ratio, rtol=1e-12)
    h = 1e-6
    inside = nu < min(f.nu_max for f in fits.values()) - 2 * h
    num = (kt.coefficients(nu + h, e, "dem-calibrated", {"mu": mu}).p
           - kt.coefficients(nu - h, e, "dem-calibrated", {"mu": mu}).p) / (2 * h)
    assert np.allclose(cal.dp[inside], num[inside], rtol=1e-6)
    tiny = kt.coefficients(1e-6, e, "dem-calibrated", {"mu": mu})
    assert float(tiny.eta) == pytest.approx(float(kt.coefficients(1e-6, e, "enskog").eta), rel=1e-5)
    chi = cal.model.chi(cal, 0.3, 0.0)
    assert np.allclose(chi, fits["loss"](nu) * ens.model.chi(ens, 0.3, 0.0), rtol=1e-12)
