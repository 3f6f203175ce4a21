"""Tests of the steady state (Sec. V), its fit, the Johnson–Jackson boundary-value problem and ``shearstudy steady``."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from shearstudy import calibration, cli

from shearstudy.theory import kinetic as kt, steady
from shearstudy.errors import InputError, NoSteadyProfile
from shearstudy.profiles import Profiles

NUBAR, HEIGHT = 0.121, 180.0
L = HEIGHT / 2
PAPER = [(0.85, -0.0017, 0.1), (0.798, -0.0017, 0.06)]  # (e, τ, p) of Sec. V
WALL_DENSE = (0.85, -0.0231, 0.1)  # ε = 0.0534 > ε_uniform: heating wins, the centre is a minimum


@pytest.fixture(scope="module")
def paper_states():
    return [steady.solve_steady(e, tau, p, NUBAR, HEIGHT) for e, tau, p in PAPER]


@pytest.fixture(scope="module")
def jj_state():
    return steady.solve_jj(0.85, 0.2, 0.24, NUBAR, HEIGHT)


def _half(state):
    """The state on 0 ≤ y ≤ Δ/2."""
    k = state.y >= 0
    return state.y[k], state.nu[k], state.theta[k], state.ux[k]


def _direct_ode(e, eps, nu0, with_lambda=True):
    """Integrate d/dy(F dν/dy) = G as dν/dy = w/F, dw/dy = G (and ∫ν dy) from ν(0) = ν₀, w(0) = 0.

    Independent of the quadrature (54): an adaptive Runge–Kutta in y, started
    from the Taylor series ν ≈ ν₀ + G₀y²/(2F₀) at a small y₀.
    """
    F0, G0 = steady.F(nu0, e, with_lambda), steady.G(nu0, e, eps)
    y0 = 1e-4

    def rhs(y, z):
        Fv, Gv = steady.F_and_G(z[0], e, eps, with_lambda)
        return [z[1] / Fv, Gv, z[0]]

    z0 = [nu0 + 0.5 * G0 / F0 * y0**2, G0 * y0, nu0 * y0]
    return solve_ivp(rhs, (y0, L), z0, method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)


@pytest.mark.parametrize("case,with_lambda", [(PAPER[0], True), (PAPER[1], True), (WALL_DENSE, True),
                                              (PAPER[0], False)])
def test_quadrature_matches_direct_ode_and_mean(case, with_lambda):
    """The quadrature's ν(y) equals a direct ODE integration from the same ν(0); the ODE's mean is ν̄ (shooting)."""
    e, tau, p = case
    state = steady.solve_steady(e, tau, p, NUBAR, HEIGHT, with_lambda=with_lambda)
    sol = _direct_ode(e, state.eps, state.nu0, with_lambda)
    assert sol.success
    y, nu, _, _ = _half(state)
    inside = y > 1e-3
    np.testing.assert_allclose(sol.sol(y[inside])[0], nu[inside], rtol=1e-8)
    assert sol.y[0, -1] == pytest.approx(state.nu_wall, rel=1e-8)
    assert sol.y[2, -1] / L == pytest.approx(NUBAR, abs=1e-9)  # the channel mean, by an independent integral
    assert state.to_profiles(1.0).mean_nu() == pytest.approx(NUBAR, abs=1e-9)


def test_centre_maximum_and_minimum():
    cluster = steady.solve_steady(*PAPER[0], NUBAR, HEIGHT)
    wall_dense = steady.solve_steady(*WALL_DENSE, NUBAR, HEIGHT)
    assert cluster.centre == "max" and cluster.nu0 > NUBAR > cluster.nu_wall
    assert wall_dense.centre == "min" and wall_dense.nu0 < NUBAR < wall_dense.nu_wall
    for state in (cluster, wall_dense):
        assert np.all(np.diff(_half(state)[1]) * (1 if state.centre == "min" else -1) >= 0)  # monotone half profile


def test_symmetric_and_antisymmetric_parts(paper_states, jj_state):
    """ν, θ even and u_x odd about y = 0, in the node arrays and in slab averages; u_x(0) = 0."""
    for state in [*paper_states, jj_state]:
        probe = np.linspace(0.3, 0.99 * L, 25)
        for name, parity in (("nu", 1), ("theta", 1), ("ux", -1)):
            v = getattr(state, name)
            np.testing.assert_allclose(np.interp(-probe, state.y, v), parity * np.interp(probe, state.y, v),
                                       rtol=1e-12, atol=1e-15)
        assert np.interp(0.0, state.y, state.ux) == pytest.approx(0.0, abs=1e-14)
        prof = state.to_profiles(1.0)
        np.testing.assert_allclose(prof.nu[0], prof.nu[0][::-1], rtol=1e-12)
        np.testing.assert_allclose(prof.theta[0], prof.theta[0][::-1], rtol=1e-10)
        np.testing.assert_allclose(prof.ux[0], -prof.ux[0][::-1], atol=1e-12)
        assert prof.meta["source"] == "steady"


def test_theta_and_shear_from_the_stresses(paper_states):
    """Eqs. (48)–(49): P_yy = p and P_xy = τ at every node (du_x/dy by finite differences)."""
    for (e, tau, p), state in zip(PAPER, paper_states):
        y, nu, theta, ux = _half(state)
        np.testing.assert_allclose(kt.P_yy(nu, theta, 0.0, e), p, rtol=1e-12)
        y_u, idx = np.unique(y, return_index=True)
        dux = np.gradient(ux[idx], y_u)
        shear = kt.P_xy(nu[idx], theta[idx], dux, e)
        np.testing.assert_allclose(shear[5:-5], tau, rtol=2e-3)


def test_energy_budget_closes(paper_states):
    """Over half the channel: −τ u_x(Δ/2) − q_y(Δ/2) = ∫₀^{Δ/2} χ dy (χ integrated here, independently)."""
    for (e, tau, p), state in zip(PAPER, paper_states):
        y, nu, theta, _ = _half(state)
        y_u, idx = np.unique(y, return_index=True)
        loss = simpson(kt.chi(nu[idx], theta[idx], 0.0, e), x=y_u)
        budget = state.energy_budget()
        assert budget["dissipation"] == pytest.approx(loss, rel=1e-5)
        assert budget["heating"] + budget["wall_heat_in"] == pytest.approx(loss, rel=1e-5)
        assert budget["heating"] == pytest.approx(-tau * state.ux_wall, rel=1e-14)


def test_measured_cooling_factor_scales_the_loss_and_the_budget_still_closes():
    """χ × c (the measured homogeneous-cooling ratio at μ = 0, read from the calibration) with the DEM's wall
    stresses (nonrotational, the t ≤ 1000 study in analysis/study_t1000): the loss integrated independently with cooling = c, the
    budget closed; with c = 1 the same stresses have no steady profile at all.  The ``measured-cooling``
    closure is the same model: identical profile."""
    e, tau, p = 0.885, -1.407e-4, 5.237e-4
    c = calibration.load().cooling_ratio(0.0).value
    state = steady.solve_steady(e, tau, p, NUBAR, HEIGHT, cooling=c)
    y, nu, theta, _ = _half(state)
    y_u, idx = np.unique(y, return_index=True)
    loss = simpson(kt.chi(nu[idx], theta[idx], 0.0, e, cooling=c), x=y_u)
    budget = state.energy_budget()
    assert budget["dissipation"] == pytest.approx(loss, rel=1e-5)
    assert budget["heating"] + budget["wall_heat_in"] == pytest.approx(loss, rel=1e-5)
    assert state.cooling == c and 0 < state.nu0 < 0.3
    with pytest.raises(steady.NoSteadyProfile):
        steady.solve_steady(e, tau, p, NUBAR, HEIGHT)
    same = steady.solve_steady(e, tau, p, NUBAR, HEIGHT, closure="measured-cooling", closure_params={"mu": 0.0})
    assert same.closure == "measured-cooling"
    np.testing.assert_array_equal(same.nu, state.nu)
    assert same.p == state.p and same.dissipation == state.dissipation


def test_reduced_model_drops_lambda():
    """Without λ the profile changes for e < 1 but not for elastic disks (λ = 0 at e = 1)."""
    full = steady.solve_steady(0.85, -0.0017, 0.1, NUBAR, HEIGHT)
    reduced = steady.solve_steady(0.85, -0.0017, 0.1, NUBAR, HEIGHT, with_lambda=False)
    assert abs(full.nu0 - reduced.nu0) > 1e-4
    a = steady.solve_steady(1.0, -0.001, 0.1, NUBAR, HEIGHT)
    b = steady.solve_steady(1.0, -0.001, 0.1, NUBAR, HEIGHT, with_lambda=False)
    assert a.nu0 == pytest.approx(b.nu0, rel=1e-12)


def test_uniform_shear_limit():
    """At ε = (1−e)ξη/(2α²) at ν̄, G(ν̄) = 0 and the profile is uniform."""
    e, p = 0.85, 0.1
    a = kt.alpha(NUBAR, e)
    eps = (1 - e) * kt.xi(NUBAR, e) * kt.eta(NUBAR, e) / (2 * a * a)
    state = steady.solve_steady(e, -math.sqrt(eps) * p, p, NUBAR, HEIGHT)
    np.testing.assert_allclose(state.nu, NUBAR, rtol=1e-12)
    assert state.ux_wall == pytest.approx(2 * math.sqrt(eps * p) * math.sqrt(a) / kt.eta(NUBAR, e) * L, rel=1e-12)


def test_no_profile_gives_the_admissible_range():
    with pytest.raises(NoSteadyProfile) as info:
        steady.solve_steady(0.85, -0.0017, 0.1, 0.7, HEIGHT)
    msg = str(info.value)
    assert "no steady profile" in msg and "admissible mean area fractions found" in msg
    low, high = (float(v) for v in msg.split("found: ")[1].split(";")[0].split(" .. "))
    assert low < NUBAR < high < 0.7  # the paper's ν̄ is admissible, 0.7 is not
    with pytest.raises(NoSteadyProfile, match="wrong sign"):
        steady.solve_steady(0.85, -0.03, 0.1, NUBAR, HEIGHT, centre="max")  # heating beats loss everywhere


@pytest.mark.parametrize("kwargs,match", [
    ({"e": 0.0}, "0 < e <= 1"), ({"e": 1.2}, "0 < e <= 1"),
    ({"nubar": 0.0}, "0 < nu < nu_c"), ({"nubar": 0.82}, "0 < nu < nu_c"), ({"nubar": -0.1}, "0 < nu < nu_c"),
    ({"height": 0.0}, "positive"), ({"height": -5.0}, "positive"), ({"p": 0.0}, "positive"),
])
def test_input_errors(kwargs, match):
    args = dict(e=0.85, tau=-0.0017, p=0.1, nubar=NUBAR, height=HEIGHT) | kwargs
    with pytest.raises(InputError, match=match):
        steady.solve_steady(**args)
    if {"e", "nubar", "height"} & set(kwargs):
        jj = {k: args[k] for k in ("e", "nubar", "height")}
        with pytest.raises(InputError, match=match):
            steady.solve_jj(phi=0.2, Phi=0.24, **jj)


def _noisy(state, rng, rel=0.03):
    prof = state.to_profiles(1.0)
    for name in ("nu", "theta", "ux"):
        v = getattr(prof, name)
        err = rel * np.abs(v) + 1e-4
        setattr(prof, name, v + err * rng.standard_normal(v.shape))
        setattr(prof, name + "_err", err)
    return prof


@pytest.mark.parametrize("case", [PAPER[0], pytest.param((0.85, -0.012, 0.1), marks=pytest.mark.full)])
def test_fit_recovers_synthetic_profiles_within_errors(case, tmp_path):
    """Noisy slab profiles of a known state, written to a file: the fit finds ε, p, τ within 3σ."""
    e, tau, p = case
    truth = steady.solve_steady(e, tau, p, NUBAR, HEIGHT)
    path = _noisy(truth, np.random.default_rng(7)).save(tmp_path / "profiles.npz")
    fit = steady.fit_steady(path, e)
    for name, value in (("eps", truth.eps), ("p", p), ("tau", tau)):
        err = getattr(fit, name + "_err")
        assert 0 < err and abs(getattr(fit, name) - value) < 3 * err, name
    assert fit.p_err < 0.05 * p and fit.tau_err < 0.05 * abs(tau)
    # (τ/p)² from the separately fitted stresses is ε again
    eps_s_err = 2 * fit.eps_from_stresses * math.hypot(fit.tau_err / fit.tau, fit.p_err / fit.p)
    assert abs(fit.eps_from_stresses - truth.eps) < 3 * eps_s_err
    if truth.eps > 1e-3:  # where ν(y) depends on ε strongly, ε is determined to a few per cent;
        assert fit.eps_err < 0.1 * truth.eps  # in the paper's cluster regime ν(y) barely depends on ε
    assert all(0.5 < c < 1.5 for c in fit.chi2.values())  # the stated errors are the real noise
    assert fit.state.p == fit.p and fit.state.tau == fit.tau and fit.window == 0
    # the fit's curves are the fitted ε's ν(y) with θ × p and u_x × τ/√p: they match the truth's slabs
    edges = np.linspace(-HEIGHT / 2, HEIGHT / 2, 181)
    got, want = fit.state.slab_averages(edges), truth.slab_averages(edges)
    for name in ("nu", "theta", "ux"):
        scale = np.max(np.abs(want[name]))
        assert np.max(np.abs(got[name] - want[name])) < 0.05 * scale, name


def test_jj_boundary_value_problem_is_self_consistent(jj_state):
    """The JJ solution: wall conditions hold, the energy balance closes, and its own p, τ reproduce it."""
    s, e, phi, Phi = jj_state, 0.85, 0.2, 0.24
    assert s.method == "bvp" and s.p > 0 and s.tau < 0
    y, nu, theta, ux = _half(s)
    # momentum (29)-(30) and energy (31)-(32) at y = +Δ/2
    assert -s.tau == pytest.approx(kt.jj_shear(s.nu_wall, s.theta_wall, 1 - s.ux_wall, e, phi), rel=1e-8)
    assert -s.q_wall == pytest.approx(kt.jj_energy(s.nu_wall, s.theta_wall, 1 - s.ux_wall, e, phi, Phi), rel=1e-6)
    # notes §4: |τ|·u_w = ∫₀^{Δ/2} χ dy + Γ_wall, χ integrated here
    gamma = math.pi / 4 * Phi * s.nu_wall * kt.g(s.nu_wall, e) * s.theta_wall**1.5
    assert -s.tau * 1.0 == pytest.approx(simpson(kt.chi(nu, theta, 0.0, e), x=y) + gamma, rel=1e-6)
    assert simpson(nu, x=y) / L == pytest.approx(NUBAR, rel=1e-8)
    # fed back into the quadrature with its own stresses, the profile reproduces itself
    again = steady.solve_steady(e, s.tau, s.p, NUBAR, HEIGHT)
    assert again.centre == s.centre
    for name in ("nu0", "nu_wall", "theta0", "theta_wall", "ux_wall"):
        assert getattr(again, name) == pytest.approx(getattr(s, name), rel=1e-6), name
    np.testing.assert_allclose(np.interp(again.y, s.y, s.nu), again.nu, rtol=1e-6)  # s.y is a dense grid


def test_jj_wall_parameter_errors():
    with pytest.raises(InputError, match="phi"):
        steady.solve_jj(0.85, 0.0, 0.24, NUBAR, HEIGHT)
    with pytest.raises(InputError, match="Phi"):
        steady.solve_jj(0.85, 0.2, -1.0, NUBAR, HEIGHT)


def test_steady_cli_json(capsys, tmp_path):
    argv = ["steady", "--e", "0.85", "--tau", "-0.0017", "--p", "0.1", "--nubar", "0.121", "--height", "180",
            "--json", "--save", str(tmp_path / "s.npz")]
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    state = steady.solve_steady(0.85, -0.0017, 0.1, NUBAR, HEIGHT)
    for key in ("nu0", "nu_wall", "theta0", "theta_wall", "ux_wall"):
        assert out[key] == pytest.approx(getattr(state, key), rel=1e-12)
    assert len(out["y"]) == len(out["nu"]) == len(out["theta"]) == len(out["ux"]) == state.y.size
    assert Profiles.load(tmp_path / "s.npz").mean_nu() == pytest.approx(NUBAR, abs=1e-9)


def test_steady_cli_jj_prints_stresses(capsys, jj_state):
    argv = ["steady", "--e", "0.85", "--phi", "0.2", "--Phi", "0.24", "--nubar", "0.121", "--height", "180", "--json"]
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["p"] == pytest.approx(jj_state.p, rel=1e-10) and out["tau"] == pytest.approx(jj_state.tau, rel=1e-10)


def test_steady_cli_errors(capsys):
    assert cli.main(["steady", "--e", "0.85", "--tau", "-0.0017", "--p", "0.1", "--nubar", "0.7", "--height", "180"]) == 2
    assert "admissible" in capsys.readouterr().err
    assert cli.main(["steady", "--e", "0.85", "--tau", "-0.0017", "--nubar", "0.1", "--height", "180"]) == 2
    assert "--p" in capsys.readouterr().err
    assert cli.main(["steady", "--e", "0.85", "--tau", "-0.0017", "--p", "0.1", "--nubar", "0.1", "--height", "0"]) == 2
    err = capsys.readouterr().err
    assert "--height" in err and "> 0" in err and "'0'" in err


# -- closures through the steady solvers ---------------------------------------------------------------------------
@pytest.mark.parametrize("closure", ["enskog", "garzo-dufty", "ekt"])
def test_quadrature_matches_direct_ode_for_other_closures(closure):
    """The quadrature's ν(y) with a closure equals a direct Runge–Kutta integration of d/dy(Fν′) = G with the
    same closure's F, G (steady.F_and_G), and its channel mean is ν̄ by an independent integral."""
    e, tau, p = 0.85, -0.0017, 0.1
    state = steady.solve_steady(e, tau, p, NUBAR, HEIGHT, closure=closure)
    assert state.closure == closure
    eps, nu0 = state.eps, state.nu0
    F0, G0 = (float(v) for v in steady.F_and_G(nu0, e, eps, closure=closure))
    y0 = 1e-4

    def rhs(y, z):
        Fv, Gv = steady.F_and_G(z[0], e, eps, closure=closure)
        return [z[1] / Fv, Gv, z[0]]

    sol = solve_ivp(rhs, (y0, L), [nu0 + 0.5 * G0 / F0 * y0**2, G0 * y0, nu0 * y0], method="DOP853", rtol=1e-12,
                    atol=1e-14, dense_output=True)
    y, nu, _, _ = _half(state)
    inside = y > 1e-3
    np.testing.assert_allclose(sol.sol(y[inside])[0], nu[inside], rtol=1e-7)
    assert sol.y[2, -1] / L == pytest.approx(NUBAR, abs=1e-9)


@pytest.mark.parametrize("closure", ["enskog", "garzo-dufty", "ekt"])
def test_steady_energy_budget_closes_with_the_closures_loss(closure):
    """Heating + wall heat = ∫χ dy with χ of the closure (integrated here; ekt with u_x′ from the profile)."""
    e, tau, p = 0.85, -0.0017, 0.1
    state = steady.solve_steady(e, tau, p, NUBAR, HEIGHT, closure=closure)
    y, nu, theta, ux = _half(state)
    y_u, idx = np.unique(y, return_index=True)
    dux = 2 * abs(tau) / (kt.eta(nu[idx], e, closure) * np.sqrt(theta[idx]))  # Eq. (48)
    loss = simpson(kt.chi(nu[idx], theta[idx], 0.0, e, closure=closure, dux=dux), x=y_u)
    budget = state.energy_budget()
    assert budget["dissipation"] == pytest.approx(loss, rel=1e-5)
    assert budget["heating"] + budget["wall_heat_in"] == pytest.approx(loss, rel=1e-5)


def test_enskog_jj_state_satisfies_its_wall_conditions_and_balance():
    """JJ with the enskog closure: both wall conditions, and |τ| u_w = ∫χ_enskog dy + Γ_wall."""
    e, phi, Phi = 0.85, 0.2, 0.24
    s = steady.solve_jj(e, phi, Phi, NUBAR, HEIGHT, closure="enskog")
    assert s.closure == "enskog" and s.method == "bvp"
    y, nu, theta, ux = _half(s)
    assert -s.tau == pytest.approx(kt.jj_shear(s.nu_wall, s.theta_wall, 1 - s.ux_wall, e, phi), rel=1e-8)
    assert -s.q_wall == pytest.approx(kt.jj_energy(s.nu_wall, s.theta_wall, 1 - s.ux_wall, e, phi, Phi), rel=1e-6)
    gamma = math.pi / 4 * Phi * s.nu_wall * kt.g(s.nu_wall, e) * s.theta_wall**1.5
    loss = simpson(kt.chi(nu, theta, 0.0, e, closure="enskog"), x=y)
    assert -s.tau == pytest.approx(loss + gamma, rel=1e-6)
    paper = steady.solve_jj(e, phi, Phi, NUBAR, HEIGHT)
    assert abs(s.p / paper.p - 1) > 0.05  # the closure matters here


# -- the fit: sign of τ against the measured one -------------------------------------------------------------
def test_fit_reports_whether_tau_has_the_measured_sign():
    """The same synthetic profile fitted with the measured sign supplied: right sign → sign_ok; a profile whose
    u_x is reversed fits a positive τ, which the fit flags against a measured negative one."""
    e, tau, p, height = 0.85, -0.012, 0.1, 60.0
    truth = steady.solve_steady(e, tau, p, NUBAR, height)
    prof = _noisy(truth, np.random.default_rng(3))
    good = steady.fit_steady(prof, e, tau_sign=-0.0046)
    assert good.tau < 0 and good.sign_ok is True and good.tau_sign == -1
    assert good.summary()["sign_ok"] is True
    assert replace(good, tau_sign=None).sign_ok is None  # no measured sign: nothing to check
    prof.ux = -prof.ux
    bad = steady.fit_steady(prof, e, tau_sign=-0.0046)
    assert bad.tau > 0 and bad.sign_ok is False
    assert bad.tau == pytest.approx(-good.tau, rel=1e-6)  # the rest of the fit is the mirror image
    with pytest.raises(InputError, match="tau_sign"):
        steady.fit_steady(prof, e, tau_sign=0.0)


def _run_folder(tmp_path, state, fx_sign=-1.0, e=0.85):
    """A minimal DEM run folder: profiles.npz, summary.json with the theory restitution, wall forces."""
    run = tmp_path / "run"
    run.mkdir()
    prof = _noisy(state, np.random.default_rng(11))
    prof.t_start, prof.t_end = np.array([10.0]), np.array([20.0])
    prof.save(run / "profiles.npz")
    (run / "summary.json").write_text(json.dumps({"status": "finished", "theory": {"e": e, "mu": 0.0}}))
    t = np.linspace(0.0, 30.0, 31)
    rows = "\n".join(f"{x},{0.5 * fx_sign},{-0.5 * fx_sign}" for x in t)
    (run / "timeseries.csv").write_text("t,fx_top,fx_bot\n" + rows + "\n")
    return run


def test_steady_cli_fit_takes_e_from_the_run_folder_and_prints_no_nan(capsys, tmp_path):
    truth = steady.solve_steady(0.85, -0.012, 0.1, NUBAR, 60.0)
    (tmp_path / "good").mkdir()
    run = _run_folder(tmp_path / "good", truth)
    assert cli.main(["steady", "--fit", str(run)]) == 0
    text = capsys.readouterr().out
    assert "nan" not in text.lower()
    assert "from the run folder" in text and "energy balance: not available" in text and "FAILED" not in text
    # walls pushed the other way: the fitted τ has the opposite sign, and the fit is marked failed
    (tmp_path / "bad").mkdir()
    bad = _run_folder(tmp_path / "bad", truth, fx_sign=1.0)
    assert cli.main(["steady", "--fit", str(bad), "--json"]) == 0
    out = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"{c} in the JSON"))
    assert out["fit"]["e"] == 0.85 and out["fit"]["sign_ok"] is False and out["fit"]["tau_sign"] == 1
    assert out["energy"]["dissipation"] is None and "energy.dissipation" in out["missing"]


def test_steady_cli_fit_errors(capsys, tmp_path):
    assert cli.main(["steady", "--fit", str(tmp_path / "nowhere")]) == 2
    assert "no such run folder" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["steady", "--fit", str(empty)]) == 2
    assert "no profiles.npz" in capsys.readouterr().err
    assert cli.main(["steady", "--tau", "-0.0017", "--p", "0.1", "--nubar", "0.1", "--height", "180"]) == 2
    assert "--e" in capsys.readouterr().err


def test_steady_cli_closure(capsys):
    argv = ["steady", "--e", "0.85", "--tau", "-0.0017", "--p", "0.1", "--nubar", "0.121", "--height", "180",
            "--closure", "enskog", "--json"]
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    state = steady.solve_steady(0.85, -0.0017, 0.1, NUBAR, HEIGHT, closure="enskog")
    assert out["closure"] == "enskog" and out["nu0"] == pytest.approx(state.nu0, rel=1e-12)


@pytest.mark.parametrize("command", ["steady", "hydro", "theory"])
def test_subcommands_have_a_description_and_help_for_every_option(command):
    """Every option of steady, hydro and theory (and its subcommands) has a help text; metavars are distinct."""
    import argparse

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    parsers = [sub]
    for action in sub._actions:
        if isinstance(action, argparse._SubParsersAction):
            parsers += list(action.choices.values())
    for p in parsers:
        assert p.description, p.prog
        metavars = []
        for action in p._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            assert action.help, (p.prog, action.option_strings)
            if action.metavar is not None:
                metavars.append(action.metavar)
        assert len(metavars) == len(set(metavars)), (p.prog, metavars)
    if command == "hydro":
        uniform = next(a for a in sub._actions if "--uniform" in a.option_strings)
        assert "--e" in uniform.help


@pytest.mark.parametrize("kwargs,match", [({"window": 3}, "window = 3 is outside the allowed range -1 .. 0"),
                                          ({"window": "x"}, "window = 'x'"),
                                          ({"closure": "nope"}, "closure = 'nope' is not known")])
def test_fit_input_errors(kwargs, match):
    prof = steady.solve_steady(0.85, -0.012, 0.1, NUBAR, 60.0).to_profiles(1.0)
    with pytest.raises(InputError, match=match):
        steady.fit_steady(prof, 0.85, **kwargs)
