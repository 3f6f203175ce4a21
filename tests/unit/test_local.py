"""The local continuum tests (shearstudy.study.local) on synthetic steady states whose answers are known.

Synthetic slabs are built from a closure's own coefficients (Eqs. 21–23), from the Johnson–Jackson conditions
with chosen (φ, Φ) (Eqs. 29–32), and from an analytic solution of the steady energy balance; the tests check that
the analysis returns exactly those coefficients and constants, that uniform stresses with Gaussian noise give an
RMS pull ≈ 1, and hand-computed gradients, window averages, region statistics and error propagation.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from shearstudy.errors import InputError
from shearstudy.study import local
from shearstudy.study.local import steady as local_steady
from shearstudy.theory import kinetic

E = 0.8


def _run(y_edges, **kw) -> local.SteadyRun:
    """A SteadyRun on ``y_edges``: fields default to harmless constants, errors to 1 % of |value| (or 1e-6)."""
    n = len(y_edges) - 1
    base = {"nu": 0.2, "ux": 0.0, "theta": 0.2, "Pxy": -0.01, "Pyy": 0.03, "qy": 0.0, "chi": 1e-3, "Pyy_c": 0.01}
    fields = {}
    for name, default in base.items():
        v = np.broadcast_to(np.asarray(kw.pop(name, default), float), (n,)).copy()
        e = kw.pop(name + "_err", None)
        fields[name] = v
        fields[name + "_err"] = (np.maximum(0.01 * np.abs(v), 1e-6) if e is None
                                 else np.broadcast_to(np.asarray(e, float), (n,)).copy())
    args = dict(label=kw.pop("label", "synthetic"), seeds=(kw.pop("seed", 1),), e=kw.pop("e", E), tangential=False,
                nubar=kw.pop("nubar", 0.2), L=kw.pop("L", 40.0), y_edges=np.asarray(y_edges, float), t0=0.0, t1=1.0,
                n_windows=10, ebar=kw.pop("ebar", E))
    return local.SteadyRun(**args, **fields, **kw)


# -- elementary operations, by hand -------------------------------------------------------------------------
def test_slab_gradient_is_the_central_difference_of_eq_28():
    y = np.array([0.0, 1.0, 2.0, 3.0])
    f = y**2
    g, ge = local.slab_gradient(f, np.full(4, 0.1), y)
    assert g == pytest.approx([1.0, 2.0, 4.0, 5.0])  # one-sided at the ends, (f_{k+1} − f_{k−1})/2 inside
    s = math.sqrt(0.02)
    assert ge == pytest.approx([s, s / 2, s / 2, s])


def test_window_average_uses_batch_means_and_never_less_than_the_block_errors():
    x = np.array([[1.0], [2.0], [3.0], [4.0]])
    mean, err = local.window_average(x, np.full((4, 1), 0.1), n_batches=2)
    assert mean[0] == pytest.approx(2.5)
    # batch means 1.5 and 3.5: standard deviation √2, error √2/√2 = 1 (> within-window √(4·0.01)/4 = 0.05)
    assert err[0] == pytest.approx(1.0)
    mean, err = local.window_average(np.full((4, 1), 3.0), np.full((4, 1), 0.2), n_batches=4)
    assert mean[0] == 3.0 and err[0] == pytest.approx(math.sqrt(4 * 0.04) / 4)
    # weighted (ν-weighted θ): (1·1 + 3·3)/(1 + 3)
    mean, _ = local.window_average(np.array([[1.0], [3.0]]), weights=np.array([[1.0], [3.0]]), n_batches=2)
    assert mean[0] == pytest.approx(2.5)


def test_propagation_of_independent_errors_by_hand():
    val, err = local.propagate(lambda a, b: a * b, {"a": np.array(2.0), "b": np.array(3.0)},
                               {"a": np.array(0.1), "b": np.array(0.3)})
    assert val == pytest.approx(6.0)
    assert err == pytest.approx(math.hypot(3.0 * 0.1, 2.0 * 0.3), rel=1e-6)


def test_regions_are_the_wall_layer_then_the_dense_band_then_the_dilute_bulk():
    y = np.arange(-4.5, 5.0, 1.0)  # slab centres of a 10σ channel
    nu = np.array([0.3, 0.1, 0.1, 0.3, 0.3, 0.1, 0.25, 0.1, 0.1, 0.3])
    reg = local.classify_slabs(y, nu, 10.0, wall_layer=2.0, nu_dense=0.25)
    assert list(reg) == ["wall", "wall", "dilute", "dense", "dense", "dilute", "dense", "dilute", "wall", "wall"]


def test_the_band_frame_has_no_wall_layer():
    """A band-frame slab keeps a distance from the band, not from a wall: the dilute ends of its off-centre ỹ
    range (the gas farthest from the band) are dilute, not a wall layer (they were, drawn as grey "wall" points at
    ν ≈ 0.01–0.03); the same profile on x-averaged slabs keeps its wall layer."""
    edges = np.arange(-8.0, 7.0, 1.0)  # an off-centre range of ỹ slabs, from −8 to 6
    y = 0.5 * (edges[1:] + edges[:-1])
    nu = 0.02 + 0.6 * np.exp(-y**2 / 4)  # the band at ỹ = 0, dilute gas at the ends
    band = local.constitutive_test(_run(edges, nu=nu, frame="band"), closures=["paper"], wall_layer=3.0)
    assert set(band.region) == {"dense", "dilute"} and band.wall_layer == 0.0
    assert list(band.region[:2]) == list(band.region[-2:]) == ["dilute", "dilute"]
    assert band.stat("paper", "contact", "wall").n == 0 and band.stat("paper", "contact", "dilute").n > 4
    xavg = local.constitutive_test(_run(edges, nu=nu), closures=["paper"], wall_layer=3.0)
    assert list(xavg.region[:3]) == list(xavg.region[-3:]) == ["wall"] * 3 and xavg.wall_layer == 3.0


def test_slabs_move_between_band_frame_lattices_by_whole_slabs():
    src = np.arange(-3.0, 4.0)  # 6 slabs from −3 to 3
    tgt = np.arange(-5.0, 2.0)  # 6 slabs from −5 to 1
    a = np.arange(12.0).reshape(2, 6)
    moved = local_steady._on_edges({"a": a, "t_end": np.array([1.0, 2.0])}, src, tgt)
    # target slab k spans [−5 + k, −4 + k]: slabs 2..5 are source slabs 0..3, slabs 0, 1 have no source
    assert np.isnan(moved["a"][:, :2]).all()
    assert moved["a"][:, 2:].tolist() == [[0.0, 1.0, 2.0, 3.0], [6.0, 7.0, 8.0, 9.0]]
    assert moved["t_end"].tolist() == [1.0, 2.0]  # not per slab: untouched
    with pytest.raises(InputError, match="lattice"):
        local_steady._on_edges({"a": a}, src + 0.5, tgt)


def test_band_frame_seeds_combine_on_the_union_of_their_slabs():
    a = _run(np.arange(-3.0, 3.0), nu=0.3, seed=1, frame="band")
    b = _run(np.arange(-5.0, 2.0), nu=0.5, seed=2, frame="band")
    c = local.combine_runs([a, b])
    assert c.y_edges[0] == -5.0 and c.y_edges[-1] == 2.0 and c.seeds == (1, 2)
    assert c.nu.tolist() == pytest.approx([0.5, 0.5, 0.4, 0.4, 0.4, 0.4, 0.3])  # one seed where only one reaches
    with pytest.raises(InputError, match="frame"):
        local.combine_runs([a, _run(np.arange(-3.0, 3.0))])


def test_region_statistics_by_hand():
    s = local.region_stat([1.0, 2.0, 3.0], [0.1, 0.1, 0.1])
    assert (s.n, s.mean, s.median) == (3, 2.0, 2.0)
    assert s.mean_err == pytest.approx(1.0 / math.sqrt(3))  # scatter beats √Σerr²/n = 0.058
    assert s.median_err == pytest.approx(math.sqrt(math.pi / 2) / math.sqrt(3))
    assert s.pull == pytest.approx(math.sqrt(3)) and s.verdict == "consistent"
    s = local.region_stat([2.0, 2.0, 2.0], [0.1, 0.1, 0.1])
    assert s.mean_err == pytest.approx(math.sqrt(0.03) / 3) and s.verdict == "fails"
    assert local.region_stat([], []).verdict == "no slabs"


# -- 2. constitutive test ------------------------------------------------------------------------------------
def _closure_state(closure: str, n: int = 20, height: float = 20.0):
    """Linear ν, θ, u_x (every finite difference exact) and the fluxes a closure gives them (Eqs. 21–23)."""
    edges = np.linspace(-height / 2, height / 2, n + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    nu = 0.22 + 0.006 * y
    theta = 0.15 - 0.003 * y
    ux = 0.08 * y
    dnu, dth, dux = 0.006, -0.003, 0.08
    c = kinetic.coefficients(nu, E, closure)
    Pyy = kinetic.P_yy(nu, theta, 0.0, E, coeffs=c)  # = p θ at ∂_y u_y = 0
    Pxy = kinetic.P_xy(nu, theta, dux, E, coeffs=c)
    qy = kinetic.q_y(nu, theta, dth, dnu, E, coeffs=c)
    chi = kinetic.chi(nu, theta, 0.0, E, closure=closure, coeffs=c)
    Pyy_c = 0.5 * (1 + E) * c.nu2g * theta  # the collisional part of pθ = ½[ν + (1+e)ν²g]θ
    return _run(edges, nu=nu, theta=theta, ux=ux, Pyy=Pyy, Pxy=Pxy, qy=qy, chi=chi, Pyy_c=Pyy_c,
                theta_err=1e-3 * theta), c


@pytest.mark.parametrize("closure", ["paper", "enskog", "garzo-dufty"])
def test_slabs_built_from_a_closure_return_its_coefficients(closure):
    run, c = _closure_state(closure)
    t = local.constitutive_test(run, closures=[closure], wall_layer=3.0, nu_dense=0.24)
    comp = t.comparisons[closure]
    assert comp["pressure"].measured == pytest.approx(c.p / run.nu, rel=1e-9)
    assert comp["viscosity"].measured == pytest.approx(0.5 * c.eta, rel=1e-9)
    assert comp["conductivity"].measured == pytest.approx(c.kappa, rel=1e-9)
    loss = (1 - E**2) / math.sqrt(2 * math.pi) * c.chi_factor  # Eq. (23) over ν²gθ^{3/2}
    assert comp["loss"].measured == pytest.approx(np.full(run.y.size, loss), rel=1e-9)
    assert comp["contact"].measured == pytest.approx(c.g, rel=1e-9)
    # below the switch of Eq. (24) its g is Henderson's g_c alone
    assert local.contact_against_henderson(t)["all"].mean == pytest.approx(1.0, rel=1e-9)
    for el in local.ELEMENTS:
        assert comp[el].ratio == pytest.approx(np.ones(run.y.size), rel=1e-9)
        # the contact value is not defined in the wall layer (its P^c_yy holds the wall disks' contacts)
        assert np.array_equal(comp[el].used, t.region != "wall") if el == "contact" else comp[el].used.all()
        for reg in local.REGIONS:
            s = t.stat(closure, el, reg)
            if el == "contact" and reg == "wall":
                assert s.n == 0
                continue
            assert s.n > 0 and s.mean == pytest.approx(1.0, rel=1e-9) and s.verdict == "consistent"
    assert sorted(set(t.region)) == ["dense", "dilute", "wall"]


def test_contact_value_by_hand_uses_the_normal_restitution():
    # one dense slab: P^c_yy = 0.0123, ν = 0.5, θ = 0.01 and ē = 0.9 (the closures' e = 0.8 plays no part)
    edges = np.arange(-3.0, 4.0)
    run = _run(edges, nu=0.5, theta=0.01, Pyy_c=0.0123, ebar=0.9)
    t = local.constitutive_test(run, closures=["paper"], wall_layer=1.0, nu_dense=0.4)
    g_eff = 0.0123 / (0.5 * 1.9 * 0.25 * 0.01)  # P^c_yy/[½(1+ē)ν²θ] = 5.1789
    assert t.comparisons["paper"]["contact"].measured == pytest.approx(np.full(6, g_eff), rel=1e-12)
    henderson = (1 - 7 * 0.5 / 16) / 0.5**2  # g_c(0.5) = 3.125
    assert kinetic.g_henderson(0.5) == pytest.approx(henderson, rel=1e-12)
    assert local.contact_against_henderson(t)["dense"].mean == pytest.approx(g_eff / henderson, rel=1e-9)
    # Eq. (24) leaves g_c for its dense fit g_f = 1/[(1+e)ν(√(ν_c/ν) − 1)] above ν₀ = 0.7006 (width 0.0111)
    assert float(kinetic.g(0.3, 0.9)) == pytest.approx(float(kinetic.g_henderson(0.3)), rel=1e-12)
    nu = 0.78
    g_f = 1 / (1.9 * nu * (math.sqrt(0.82 / nu) - 1))
    s = 1 / (1 + math.exp(-(nu - 0.7006) / 0.0111))
    assert float(kinetic.g(nu, 0.9)) == pytest.approx(s * g_f + (1 - s) * float(kinetic.g_henderson(nu)), rel=1e-12)


def test_slabs_of_one_closure_analysed_with_another_give_the_ratio_of_their_coefficients():
    run, ens = _closure_state("enskog")
    t = local.constitutive_test(run, closures=["paper"], wall_layer=3.0)
    pap = kinetic.coefficients(run.nu, E, "paper")
    comp = t.comparisons["paper"]
    assert comp["viscosity"].ratio == pytest.approx(ens.eta / pap.eta, rel=1e-9)
    assert comp["loss"].ratio == pytest.approx(np.full(run.y.size, 2.0), rel=1e-9)  # E3: Enskog loss is twice Eq. (23)
    assert comp["pressure"].ratio == pytest.approx(np.ones(run.y.size), rel=1e-9)  # one equation of state
    # κ_eff is solved with the paper's λ, so it is not simply κ_enskog
    kap = -(run.qy + pap.lam * run.theta**1.5 * 0.006) / (np.sqrt(run.theta) * -0.003)
    assert comp["conductivity"].measured == pytest.approx(kap, rel=1e-9)
    assert t.stat("paper", "loss").verdict == "fails"


def test_pressure_ratio_error_is_the_quadrature_of_the_relative_errors():
    run, c = _closure_state("paper")
    run = local.SteadyRun(**{**run.__dict__, "Pyy_err": 0.03 * run.Pyy, "theta_err": 0.04 * run.theta,
                             "nu_err": np.zeros_like(run.nu)})
    t = local.constitutive_test(run, closures=["paper"], wall_layer=0.0)
    comp = t.comparisons["paper"]["pressure"]
    assert comp.ratio_err == pytest.approx(np.full(run.y.size, 0.05), rel=1e-5)


def test_unresolved_gradients_are_left_out():
    run, _ = _closure_state("paper")
    noisy = local.SteadyRun(**{**run.__dict__, "theta_err": np.full(run.y.size, 0.01)})  # |Δθ| = 0.006 over 2σ
    t = local.constitutive_test(noisy, closures=["paper"], n_sigma=2.0)
    assert not t.comparisons["paper"]["conductivity"].used.any()
    assert t.stat("paper", "conductivity").verdict == "no slabs"
    assert t.comparisons["paper"]["pressure"].used.all()


def test_table_names_every_element_region_and_closure():
    run, _ = _closure_state("enskog")  # the paper's loss is half of it: a failing element to mark
    t = local.constitutive_test(run, closures=["paper", "enskog"], wall_layer=3.0)
    table = t.table()
    for word in (*local.ELEMENTS, *local.REGIONS, "paper", "enskog", "✗"):
        assert word in table
    assert "nan" not in table.lower()


# -- 1. momentum balance --------------------------------------------------------------------------------------
def test_uniform_stresses_with_gaussian_noise_give_rms_pull_one():
    rng = np.random.default_rng(7)
    n = 4000
    edges = np.linspace(-n / 2, n / 2, n + 1)
    err_x, err_y = rng.uniform(0.5e-3, 2e-3, n), rng.uniform(1e-3, 3e-3, n)
    run = _run(edges, Pxy=-0.01 + err_x * rng.standard_normal(n), Pxy_err=err_x,
               Pyy=0.05 + err_y * rng.standard_normal(n), Pyy_err=err_y,
               tau_top=-0.01, tau_top_err=1e-5, tau_bot=-0.01, tau_bot_err=1e-5,
               p_top=0.05, p_top_err=2e-5, p_bot=0.05, p_bot_err=2e-5)
    mb = local.momentum_balance(run)
    assert mb.pxy_rms_over_err == pytest.approx(1.0, abs=0.05)
    assert mb.pyy_rms_over_err == pytest.approx(1.0, abs=0.05)
    assert mb.tau_wall_err == pytest.approx(0.5 * math.hypot(1e-5, 1e-5))
    # a stress 3 errors off the walls' fails it
    off = local.SteadyRun(**{**run.__dict__, "Pxy": run.Pxy + 3 * err_x})
    assert local.momentum_balance(off).pxy_rms_over_err == pytest.approx(math.sqrt(10), abs=0.1)


def test_seeds_combine_to_their_mean_with_the_larger_error():
    edges = np.linspace(-2, 2, 5)
    a = _run(edges, Pxy=-0.010, Pxy_err=1e-4, tau_top=-0.01, tau_top_err=1e-4, seed=1)
    b = _run(edges, Pxy=-0.012, Pxy_err=1e-4, tau_top=-0.01, tau_top_err=1e-4, seed=2)
    c = local.combine_runs([a, b])
    assert c.seeds == (1, 2)
    assert c.Pxy == pytest.approx(np.full(4, -0.011))
    assert c.Pxy_err == pytest.approx(np.full(4, 0.001))  # seed scatter: std 0.002/√2 over √2 seeds
    assert c.tau_top_err == pytest.approx(math.sqrt(2e-8) / 2)  # within-seed beats zero scatter


# -- 3. wall laws --------------------------------------------------------------------------------------------
def _jj_run(phi, Phi, seed=1, label="case", height=10.0, n=10):
    """A channel whose wall slabs obey Eqs. (29)–(32) with (φ, Φ), and whose global balance closes."""
    edges = np.linspace(-height / 2, height / 2, n + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    nu = np.full(n, 0.2)
    nu[[0, -1]] = 0.15
    theta = np.full(n, 0.12)
    theta[[0, -1]] = 0.18
    ux = 0.06 * y
    slip = 1.0 - ux[-1]
    omega = kinetic.nu2g(0.15, E) / 0.15 * math.sqrt(0.18)  # Eq. (30)
    tau = -math.pi / 4 * phi * omega * slip  # Eq. (29)
    gamma = math.pi / 4 * Phi * omega * 0.18  # Eq. (32)
    qy = np.zeros(n)
    qy[-1] = slip * tau + gamma  # Eq. (31) at the top: −q_y = −slip τ − Γ
    qy[0] = -(slip * tau + gamma)  # and its mirror at the bottom
    chi = np.full(n, (2 * abs(tau) - 2 * gamma) / height)  # ∫χ = wall power − 2Γ
    return _run(edges, nu=nu, theta=theta, ux=ux, qy=qy, chi=chi, seed=seed, label=label,
                tau_top=tau, tau_top_err=0.02 * abs(tau), tau_bot=tau, tau_bot_err=0.02 * abs(tau),
                p_top=0.03, p_top_err=1e-4, p_bot=0.03, p_bot_err=1e-4, gamma_wall=gamma, gamma_wall_err=0.02 * gamma,
                wall_power=2 * abs(tau), wall_power_err=0.02 * abs(tau), dEdt=0.0, dEdt_err=1e-6)


def test_wall_laws_return_the_constants_the_walls_were_built_with():
    wl = local.wall_laws([_jj_run(0.2, 0.24, seed=1), _jj_run(0.2, 0.24, seed=2)])
    assert len(wl.points) == 4
    for p in wl.points:
        assert p.phi == pytest.approx(0.2, rel=1e-9)
        assert p.Phi == pytest.approx(0.24, rel=1e-9)
        assert p.Phi_q == pytest.approx(0.24, rel=1e-9)
        assert p.Phi_balance == pytest.approx(0.24, rel=1e-9)
        assert p.jj_residual == pytest.approx(0.0, abs=1e-12)
        assert p.slip == pytest.approx(1.0 - 0.06 * 4.5)
    # φ's error: τ (2 %), u_x at the wall slab (1 %) and ν, θ (1 % each, through Ω = νgθ^½), by hand
    p = wl.points[1]
    dlnO_dnu = (math.log(kinetic.nu2g(0.15 * 1.000001, E) / 0.15 / 1.000001)
                - math.log(kinetic.nu2g(0.15 * 0.999999, E) / 0.15 / 0.999999)) / 2e-6  # d ln(νg)/d ln ν
    rel = math.sqrt(0.02**2 + (0.01 * abs(p.slip - 1.0) / p.slip) ** 2 + (0.01 * dlnO_dnu) ** 2 + (0.5 * 0.01) ** 2)
    assert p.phi_err == pytest.approx(0.2 * rel, rel=1e-4)
    for q in ("phi", "Phi", "Phi_q"):
        c = wl.constancy[(q, "all")]
        assert c.n == 4 and c.constant and c.chi2 == pytest.approx(0.0, abs=1e-12)
    assert wl.describes_all() is True


def test_wall_laws_flag_cases_with_different_constants():
    runs = {"smooth": [_jj_run(0.2, 0.24, seed=1)], "rough": [_jj_run(0.4, 0.24, seed=1)]}
    wl = local.wall_laws(runs)
    assert wl.cases == ("smooth", "rough")
    assert wl.constancy[("phi", "smooth")].constant and wl.constancy[("phi", "rough")].constant
    assert wl.constancy[("phi", "all")].constant is False
    assert wl.constancy[("Phi", "all")].constant
    assert wl.describes_all() is False
    assert "rough" in wl.table() and "nan" not in wl.table().lower()


# -- 4. heat flux ----------------------------------------------------------------------------------------------
def _energy_state(height=10.0, n=10, noise=None, rng=None):
    """u_x = a y, uniform χ = c and τ: the steady energy balance gives q_y = −(τa + c) y with Γ = |τ| − cΔ/2."""
    edges = np.linspace(-height / 2, height / 2, n + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    a, c, tau = 0.06, 8e-4, -0.0065
    gamma = abs(tau) - c * height / 2
    q = -(tau * a + c) * y
    q_err = np.full(n, 2e-4)
    if noise is not None:
        q = q + q_err * rng.standard_normal(n)
    return _run(edges, ux=a * y, ux_err=0.0, chi=c, chi_err=0.0, qy=q, qy_err=q_err, tau_top=tau, tau_top_err=0.0,
                tau_bot=tau, tau_bot_err=0.0, gamma_wall=gamma, gamma_wall_err=0.0), -(tau * a + c) * y


def test_heat_flux_integrated_from_either_wall_is_the_analytic_solution():
    run, exact = _energy_state()
    hf = local.heat_flux_check(run)
    assert hf.q_top == pytest.approx(exact, abs=1e-12)
    assert hf.q_bot == pytest.approx(exact, abs=1e-12)
    assert hf.balance_residual == pytest.approx(0.0, abs=1e-12)
    assert hf.top_rms_over_err == pytest.approx(0.0, abs=1e-8)


def test_heat_flux_with_gaussian_noise_gives_rms_pull_one():
    run, _ = _energy_state(height=4000.0, n=4000, noise=True, rng=np.random.default_rng(3))
    hf = local.heat_flux_check(run)
    assert hf.top_rms_over_err == pytest.approx(1.0, abs=0.05)
    assert hf.bot_rms_over_err == pytest.approx(1.0, abs=0.05)


def test_heat_flux_errors_accumulate_from_the_wall():
    run, _ = _energy_state()
    run = local.SteadyRun(**{**run.__dict__, "chi_err": np.full(10, 1e-4)})
    hf = local.heat_flux_check(run)
    # from the top, slab k carries its own half slab and every slab above: h²(¼ + (n−1−k)) 1e-8
    k = np.arange(10)
    assert hf.q_top_err == pytest.approx(1e-4 * np.sqrt(0.25 + (9 - k)), rel=1e-9)
    assert hf.q_bot_err == pytest.approx(1e-4 * np.sqrt(0.25 + k), rel=1e-9)


# -- bad input -----------------------------------------------------------------------------------------------
def test_bad_input_is_a_one_line_input_error(tmp_path):
    run, _ = _closure_state("paper")
    cases = [
        lambda: local.steady_run(tmp_path / "nothing", 10.0),
        lambda: local.momentum_balance(tmp_path, t0=None),
        lambda: local.window_average(np.ones((3, 2)), n_batches=1),
        lambda: local.classify_slabs([0.0], [0.2], 10.0, wall_layer=6.0, nu_dense=0.3),
        lambda: local.constitutive_test(run, nu_dense=1.5),
        lambda: local.constitutive_test(run, n_sigma=0),
        lambda: local.constitutive_test(run, closures=["nope"]),
        lambda: local.constitutive_test(run, wall_layer=-1.0),
        lambda: local.constitutive_test(run, closures=["paper"]).stat("paper", "viscosty"),
        lambda: local.combine_runs([run, _run(np.linspace(-1, 1, 3))]),
        lambda: local.heat_flux_check(_run(np.linspace(-1, 1, 3), chi=np.nan)),
        lambda: local.slab_gradient([1.0, 2.0], [0.1], [0.0, 1.0]),
        lambda: local.momentum_balance({"a": [run]}),
    ]
    for make in cases:
        with pytest.raises(InputError) as exc:
            make()
        msg = str(exc.value)
        assert msg and "\n" not in msg


def test_steady_run_rejects_a_window_outside_the_run(tmp_path):
    with pytest.raises(InputError, match="t0"):
        local.steady_run(tmp_path, -1.0)


# -- figures -------------------------------------------------------------------------------------------------
@pytest.fixture
def plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    yield plt
    plt.close("all")


def _check_axes(ax):
    from matplotlib.container import ErrorbarContainer

    assert "[" in ax.get_xlabel() and "]" in ax.get_xlabel()
    assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel()
    assert ax.get_title().count("\n") <= 1
    assert any(isinstance(c, ErrorbarContainer) for c in ax.containers)


def _legend_off_the_data(fig):
    fig.canvas.draw()
    legends = list(fig.legends) + [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    assert legends
    r = fig.canvas.get_renderer()
    boxes = [a.get_window_extent(r) for a in fig.axes if a.get_visible()]
    for leg in legends:
        lb = leg.get_window_extent(r)
        for b in boxes:
            overlap_w = min(lb.x1, b.x1) - max(lb.x0, b.x0)
            overlap_h = min(lb.y1, b.y1) - max(lb.y0, b.y0)
            assert overlap_w <= 1 or overlap_h <= 1, "legend overlaps a panel"


def test_figures_label_units_show_errors_and_keep_legends_off_the_data(plt):
    from shearstudy.study import figures_local as fl

    rng = np.random.default_rng(1)
    run, _ = _closure_state("paper")
    run = local.SteadyRun(**{**run.__dict__, "tau_top": -0.01, "tau_top_err": 1e-4, "tau_bot": -0.01,
                             "tau_bot_err": 1e-4, "p_top": 0.03, "p_top_err": 1e-4, "p_bot": 0.03, "p_bot_err": 1e-4})
    fig = fl.plot_momentum_balance(local.momentum_balance(run))
    for a in fig.axes:
        _check_axes(a)
    _legend_off_the_data(fig)
    t = local.constitutive_test(run, closures=["paper", "enskog"], wall_layer=3.0)
    fig = fl.plot_constitutive(t)
    assert len(fig.axes) == len(local.ELEMENTS)
    for a in fig.axes:
        _check_axes(a)
        assert len(a.lines) >= 2  # the closure curves
    _legend_off_the_data(fig)
    ax = fl.plot_region_ratios(t)
    assert "[" in ax.get_ylabel()
    _legend_off_the_data(ax.figure)
    fig = fl.plot_wall_laws(local.wall_laws([_jj_run(0.2, 0.24), _jj_run(0.2, 0.24, seed=2)]))
    for a in fig.axes:
        assert "[" in a.get_ylabel() and a.get_title().count("\n") <= 1
    _legend_off_the_data(fig)
    # pairs at contact: an ideal gas of Gaussian velocities in a flat band frame (tests/unit/test_pairs.py)
    from shearstudy.dem.band import Centreline

    sums = []
    for _ in range(2):
        x, y = rng.uniform(0, 100, 20000), rng.uniform(-20, 20, 20000)
        sums.append(local.pairs.snapshot_sums(x, y, rng.normal(size=x.size), rng.normal(size=x.size), 100.0, 40.0,
                                              Centreline.flat(0.0, 100.0, 40.0), np.arange(-10.0, 10.5, 2.0)))
    cp = local.pairs.combine_sums(sums)
    fig = fl.plot_contact_pairs(cp, E, g_eff=cp.g_contact, g_eff_err=cp.g_contact_err, label="ideal gas")
    assert len(fig.axes) == 2
    for a in fig.axes:
        _check_axes(a)
    _legend_off_the_data(fig)
    energy, _ = _energy_state(noise=True, rng=rng)
    _, given = plt.subplots()
    ax = fl.plot_heat_flux(local.heat_flux_check(energy), ax=given)
    assert ax is given
    _check_axes(ax)


def test_importing_the_figures_selects_no_backend():
    code = ("import matplotlib; import shearstudy.study.figures_local; "
            "assert matplotlib.get_backend().lower() == 'svg', matplotlib.get_backend()")
    env = {**os.environ, "MPLBACKEND": "svg"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)


def test_momentum_storage_by_hand():
    """Two slabs of width 2σ; ν u goes from (0.1, 0.3) to (0.3, 0.3) over three windows spanning T = 6.

    M_below at the slab centres = (½·0.2, 0.2 + ½·0.6) → (½·0.6, 0.6 + ½·0.6); M_above = (½·0.2 + 0.6, ½·0.6) →
    (½·0.6 + 0.6, ½·0.6).  D = below − above: (−0.6, 0.2) → (−0.6, 0.6), so S = ½ΔD/T = (0, 0.4/12)."""
    from shearstudy.study.local.steady import momentum_storage

    nu = np.array([[0.1, 0.3], [0.2, 0.3], [0.3, 0.3]])
    u = np.ones_like(nu)
    S, err = momentum_storage(nu, u, np.array([2.0, 2.0]), 6.0)
    assert S == pytest.approx([0.0, 0.4 / 12])
    # D steps by (0, 0.2) per window: no scatter about the trend in slab 0, a constant step in slab 1
    assert err == pytest.approx([0.0, 0.0], abs=1e-15)
    # an empty slab (NaN) holds no momentum; one window gives no storage
    S_nan, _ = momentum_storage(np.array([[np.nan, 0.3], [0.2, 0.3]]), np.ones((2, 2)), np.array([2.0, 2.0]), 4.0)
    assert np.all(np.isfinite(S_nan))
    assert np.all(np.isnan(momentum_storage(nu[:1], u[:1], np.array([2.0, 2.0]), 2.0)[0]))
    # a steady state stores nothing
    assert momentum_storage(np.full((4, 3), 0.2), np.ones((4, 3)), np.ones(3), 8.0)[0] == pytest.approx(np.zeros(3))


def test_the_band_frame_balance_draws_the_storage_on_the_curves_that_have_it(plt):
    """In the band frame the storage is measured only on the curves inside the channel in every window (NaN on
    the others): the figure draws F + S on those slabs and gives both pulls, not "storage not measured"."""
    import dataclasses

    from shearstudy.study import figures_local as fl

    run, _ = _closure_state("paper")
    run = local.SteadyRun(**{**run.__dict__, "tau_top": -0.01, "tau_top_err": 1e-4, "tau_bot": -0.01,
                             "tau_bot_err": 1e-4, "p_top": 0.03, "p_top_err": 1e-4, "p_bot": 0.03, "p_bot_err": 1e-4})
    mb = local.momentum_balance(run)
    n = mb.y.size
    inside = np.zeros(n, bool)
    inside[3:n - 3] = True
    part = lambda v: np.where(inside, v, np.nan)  # noqa: E731
    mb = dataclasses.replace(mb, frame="band", Fxy=part(np.full(n, -0.01)), Fxy_err=np.full(n, 1e-4),
                             Sxy=part(np.zeros(n)), Sxy_err=np.full(n, 1e-5), Fyy=part(np.full(n, 0.03)),
                             Fyy_err=np.full(n, 1e-4), Syy=part(np.zeros(n)), Syy_err=np.full(n, 1e-5))
    fig = fl.plot_momentum_balance(mb)
    for a in fig.axes[:2]:
        assert "with storage" in a.get_title() and "not measured" not in a.get_title()
        drawn = [c for c in a.containers if "storage" in (c.get_label() or "")]
        assert len(drawn) == 1 and drawn[0].lines[0].get_xdata().size == inside.sum()
