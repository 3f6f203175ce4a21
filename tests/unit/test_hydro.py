"""FiPy hydrodynamics: conservation, manufactured solution, walls, steady states, energy balance."""

import numpy as np
import pytest

from shearstudy.theory import kinetic
from shearstudy.theory.hydro import HydroSystem, energy_balance, integrate, uniform_state
from shearstudy.theory.hydro.solve import Settings

E = 0.9


def _system(height, h, e=E, model="full", nubar=0.2, theta0=0.5, **kw):
    s = HydroSystem(height, h, e, model, **kw)
    s.set_state(**uniform_state(s.y, nubar, height, theta0=theta0, wall_speed=s.wall_speed))
    return s


# -- conservation and trivial limits ------------------------------------------------
def test_mass_conserved_through_a_sheared_transient():
    s = HydroSystem(20.0, 1.0, E, "full")
    y = s.y
    nu = 0.2 + 0.1 * np.cos(np.pi * y / 20.0) + 0.03 * np.sin(np.pi * y / 10.0)  # not symmetric
    s.set_state(nu=nu, ux=0.1 * y, uy=0.01 * np.cos(np.pi * y / 20.0), theta=0.5)
    m0 = s.mass()
    run = integrate(s, 0.0, [5.0], settings=Settings(lte_tol=1e-3))
    assert run.stats["steps"] > 5
    assert np.max(np.abs(run.states[-1]["nu"] - nu)) > 1e-3  # the density did move
    assert abs(run.outputs[-1]["mass"] - m0) < 1e-11 * m0


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_elastic_unsheared_uniform_state_stays_uniform(model):
    s = _system(10.0, 1.0, e=1.0, model=model, nubar=0.3, theta0=0.7, wall_speed=0.0, Phi=0.0)
    s.set_state(nu=0.3, ux=0.0, uy=0.0, theta=0.7)
    run = integrate(s, 0.0, [50.0])
    st = run.states[-1]
    assert np.max(np.abs(st["nu"] - 0.3)) < 1e-12
    assert np.max(np.abs(st["theta"] - 0.7)) < 1e-12
    assert np.max(np.abs(st["ux"])) < 1e-12 and np.max(np.abs(st["uy"])) < 1e-12


@pytest.mark.parametrize("model", ["full", pytest.param("reduced", marks=pytest.mark.full)])  # one model by default
def test_standing_sound_wave_has_the_adiabatic_period(model):
    """Elastic gas at rest between resting, lossless walls, lowest standing mode ν ∝ cos(k(y + Δ/2)), k = π/Δ.

    Linearised (notes §1, §2): ν_t = −ν₀u′, ν₀u_t = −Π′, θ_t = −(2p₀θ₀/ν₀)u′ (compression work), so
    c² = θ₀[p′(ν₀) + 2p₀²/ν₀²] and T = 2Δ/c.  Checks the transient mass flux, the pressure coupling and
    the compression work together (a factor in any of them moves T by ≳ 10 %); damping by viscosity and
    conduction lengthens T by < 1 % here.
    """
    H, h, nu0, th0, eps = 400.0, 20.0, 0.05, 1.0, 1e-3
    s = HydroSystem(H, h, 1.0, model, Phi=0.0, wall_speed=0.0)
    k = np.pi / H
    p0, dp0 = float(kinetic.p(nu0, 1.0)), float(kinetic.dalpha(nu0, 1.0))
    dnu = eps * np.cos(k * (s.y + H / 2))
    s.set_state(nu=nu0 + dnu, ux=0.0, uy=0.0, theta=th0 * (1 + 2 * p0 / nu0**2 * dnu))  # adiabatic partner
    T = 2 * np.pi / (np.sqrt(th0 * (dp0 + 2 * p0**2 / nu0**2)) * k)
    run = integrate(s, 0.0, np.linspace(0, 1.2 * T, 241)[1:], settings=Settings(lte_tol=1e-6))
    sig = np.array([st["nu"][-1] - nu0 for st in run.states])
    t = np.array([o["t"] for o in run.outputs])
    i = np.flatnonzero(sig[:-1] * sig[1:] < 0)
    zeros = t[i] - sig[i] * (t[i + 1] - t[i]) / (sig[i + 1] - sig[i])
    assert len(zeros) >= 2
    assert abs(2 * (zeros[1] - zeros[0]) / T - 1) < 0.015
    assert abs(run.outputs[-1]["mass"] - nu0 * H) < 1e-12 * nu0 * H


def test_newton_and_picard_sweeps_solve_the_same_steps():
    """Newton on the numpy residual and FiPy's own sweep loop land on the same implicit steps (same equations)."""
    runs = {}
    for nl in ("newton", "picard"):
        s = HydroSystem(10.0, 1.0, E, "full")
        y = s.y
        s.set_state(nu=0.2 + 0.05 * np.cos(np.pi * y / 10.0) + 0.02 * np.sin(np.pi * y / 5.0), ux=0.1 * y,
                    uy=0.01 * np.cos(np.pi * y / 10.0), theta=0.5)
        # one fixed step size (no adaptivity: dt0 = dt_max and a loose lte), tight nonlinear tolerance
        st = Settings(dt0=0.25, dt_max=0.25, lte_tol=1.0, sweep_tol=1e-11, max_sweeps=200, nonlinear=nl)
        runs[nl] = integrate(s, 0.0, [2.0], settings=st)
    a, b = runs["newton"].states[-1], runs["picard"].states[-1]
    assert runs["newton"].stats["steps"] == runs["picard"].stats["steps"] == 8
    assert max(np.max(np.abs(a[k] - b[k])) for k in ("nu", "ux", "uy", "theta")) < 1e-9
    assert np.max(np.abs(a["uy"] - runs["newton"].states[0]["uy"])) > 1e-4  # the state did change


# -- Johnson–Jackson walls against analytic 1D solutions -------------------------------
def test_momentum_wall_gives_the_analytic_couette_slope():
    """Uniform ν, θ (elastic, slow walls, no wall loss): u_x = a y with D a = c (U_w − a Δ/2).

    D = (η/2)θ^½ and c = (π/4)φνgθ^½ (Eqs. 29–30) — the slope checks the π/4,
    φ, g and the Robin elimination at the wall face.
    """
    U, height, phi = 0.01, 4.0, 0.2
    s = HydroSystem(height, 0.5, 1.0, "full", phi=phi, Phi=0.0, wall_speed=U)
    s.set_state(nu=0.1, ux=0.0, uy=0.0, theta=1.0)
    # no loss at all (e = 1, Φ = 0): θ creeps up, there is no steady state; the slope relaxes in t ~ 1
    run = integrate(s, 0.0, [60.0], settings=Settings(dt_max=10.0, lte_tol=1e-4))
    st = run.states[-1]
    nu, th = float(np.mean(st["nu"])), float(np.mean(st["theta"]))
    assert np.ptp(st["nu"]) < 1e-6 and np.ptp(st["theta"]) < 1e-5 * th
    D = 0.5 * kinetic.eta(nu, 1.0) * np.sqrt(th)
    c = float(kinetic.jj_shear(nu, th, 1.0, 1.0, phi))
    a = c * U / (D + c * height / 2)
    slope = np.polyfit(s.y, st["ux"], 1)[0]
    assert abs(slope / a - 1) < 1e-4
    assert abs(run.outputs[-1]["ux_wall"][1] - a * height / 2) < 1e-4 * U
    # the slip is what distinguishes the Robin condition from no-slip: a Δ/2 is well below U
    assert a * height / 2 < 0.9 * U


def test_energy_wall_gives_the_lumped_cooling_law():
    """No shear, elastic, small Biot number: νΔ dθ/dt = −2·(π/4)Φνgθ^{3/2}·2 (Eq. 32 at both walls).

    So θ(t) = θ₀/(1 + πΦgθ₀^½ t/(2Δ))² to O(Bi); a wrong π/4, Φ or g shows.
    """
    height, Phi, nu0, th0, T = 4.0, 0.004, 0.05, 1.0, 200.0
    s = HydroSystem(height, 1.0, 1.0, "full", phi=0.2, Phi=Phi, wall_speed=0.0)
    s.set_state(nu=nu0, ux=0.0, uy=0.0, theta=th0)
    # lte_tol 1e-4: at 1e-3 the accumulated BDF2 time error alone is ~1 % at T = 1000
    run = integrate(s, 0.0, [T], settings=Settings(dt_max=100.0, lte_tol=1e-4))
    st = run.states[-1]
    g = kinetic.g(nu0, 1.0)
    analytic = th0 / (1 + np.pi * Phi * g * np.sqrt(th0) * T / (2 * height)) ** 2
    mean = float(np.sum(st["nu"] * st["theta"]) / np.sum(st["nu"]))
    assert analytic < 0.8 * th0  # the walls really cooled the gas
    biot = 0.25 * np.pi * Phi * nu0 * g * (height / 2) / (kinetic.kappa(nu0, 1.0) * nu0 / nu0)
    assert abs(mean / analytic - 1) < 3 * biot + 1e-3


# -- manufactured solution ------------------------------------------------------------
GAUSS = (np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)]), np.array([5, 8, 5]) / 18.0)


class Manufactured:
    """ν, u_x, u_y, θ smooth, u_y = 0 on the walls; the forcing makes them a steady solution."""

    def __init__(self, height, e, model):
        self.L, self.e, self.full = height, e, model == "full"

    def fields(self, y):
        k = np.pi / self.L
        c, s = np.cos(k * y), np.sin(k * y)
        nu = 0.25 + 0.1 * c + 0.03 * s
        dnu = k * (-0.1 * s + 0.03 * c)
        ux = 0.6 * s + 0.1 * np.sin(2 * k * y)
        dux = 0.6 * k * c + 0.2 * k * np.cos(2 * k * y)
        uy = 0.02 * c
        duy = -0.02 * k * s
        th = 0.5 + 0.2 * c - 0.05 * s
        dth = k * (-0.2 * s - 0.05 * c)
        return nu, dnu, ux, dux, uy, duy, th, dth

    def fluxes(self, y):
        """Fluxes of the notes §1 conservative rows, in the model's form, and the local θ sources."""
        e = self.e
        nu, dnu, ux, dux, uy, duy, th, dth = self.fields(y)
        Pxy = kinetic.P_xy(nu, th, dux, e)
        if self.full:
            Pyy = kinetic.P_yy(nu, th, duy, e)
        else:
            Pyy = kinetic.p(nu, e) * th + kinetic.P_xy(nu, th, duy, e)
        adv = 1.0 if self.full else 0.0
        q = kinetic.q_y(nu, th, dth, dnu, e, with_lambda=self.full)
        F = {"nu": nu * uy, "ux": adv * nu * ux * uy + Pxy, "uy": adv * nu * uy * uy + Pyy,
             "theta": 0.5 * nu * uy * th + q}
        chi = kinetic.chi(nu, th, duy if self.full else 0.0, e)
        local = {"theta": -Pxy * dux - Pyy * duy - chi}
        if not self.full:  # ν ∂_t u form: the flux divergence of u·ν u_y is absent, nothing else
            pass
        return F, local

    def forcing(self, sys):
        h, y0 = sys.h, sys.y_edges
        F0, _ = self.fluxes(y0)
        out = {k: np.diff(F0[k]) / h for k in F0}
        # cell averages of the local sources by 3-point Gauss
        loc = np.zeros(sys.N)
        for xg, wg in zip(*GAUSS):
            _, l = self.fluxes(sys.y + 0.5 * h * xg)
            loc += wg * l["theta"]
        out["theta"] = out["theta"] - loc
        # walls: the exact solution does not satisfy Johnson–Jackson; its mismatch is an extra flux into the gas in
        # the wall conditions themselves (added to the boundary cell instead, the Robin elimination would spread
        # it over the wall gradient and cost an order)
        e = self.e
        wall = {"ux": [0.0, 0.0], "theta": [0.0, 0.0]}
        for w, (f, n_out) in enumerate(((0, -1.0), (-1, 1.0))):
            yw = sys.y_edges[f]
            nu, _, ux, _, _, _, th, _ = (np.asarray(v) for v in self.fields(yw))
            U_w = n_out * sys.wall_speed
            flux_in_x = float(kinetic.jj_shear(nu, th, 1.0, e, sys.phi)) * (U_w - ux)
            heat_in = float(kinetic.jj_energy(nu, th, U_w - ux, e, sys.phi, sys.Phi))
            wall["ux"][w] = float(-n_out * F0["ux"][f] - flux_in_x)
            wall["theta"][w] = float(-n_out * F0["theta"][f] - heat_in)
        return out, wall


def _mms_error(N, model):
    height = 10.0
    mms = Manufactured(height, E, model)
    s = HydroSystem(height, height / N, E, model)
    nu, _, ux, _, uy, _, th, _ = mms.fields(s.y)
    s.set_state(nu=nu, ux=ux, uy=uy, theta=th)
    s.forcing, s.wall_forcing = mms.forcing(s)
    integrate(s, 0.0, [], steady=True, settings=Settings(dt0=0.1, steady_tol=1e-11))
    st = s.state()
    return max(np.max(np.abs(st["nu"] - nu)), np.max(np.abs(st["ux"] - ux)),
               np.max(np.abs(st["uy"] - uy)), np.max(np.abs(st["theta"] - th) / th))


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_manufactured_solution_converges_at_second_order(model):
    """Every term of the discrete equations (interior, walls, forcing-free parts) is consistent to O(h²).

    Max-norm errors of the steady forced problem on 16, 32, 64 cells; the
    boundary cells' one-sided wall gradients are O(h) locally, so the observed
    orders approach 2 from below (1.87, 1.93).
    """
    errs = [_mms_error(N, model) for N in (16, 32, 64)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[-1] < 1e-3
    assert np.all(orders > 1.8), (errs, orders)
    assert orders[-1] > orders[0]  # approaching 2 from below


def test_numpy_residual_is_fipys_assembly():
    """The Newton residual is FiPy's own matrix equation A x − b for the same coefficients (both models)."""
    for model in ("full", "reduced"):
        s = HydroSystem(12.0, 1.0, 0.9, model)
        y = s.y
        s.set_state(nu=0.2 + 0.1 * np.cos(np.pi * y / 12) + 0.03 * np.sin(np.pi * y / 6), ux=0.1 * y,
                    uy=0.01 * np.cos(np.pi * y / 12), theta=0.5 + 0.1 * np.sin(y / 5))
        s.update_old()
        v = np.array(s.var.value)
        v[0] += 0.003 * np.sin(y)
        v[3] *= 1.01
        v[4] *= 1.002
        s.var.setValue(v)
        s.a0, s.hist = 1.5, 1e-3 * np.cos(y)[None, :] * np.ones((5, 1))
        dt = 0.37
        s.update()
        from fipy.solvers.scipy import LinearLUSolver

        s.equation.cacheMatrix()
        s.equation.cacheRHSvector()
        s.equation.justResidualVector(var=s.var, dt=dt, solver=LinearLUSolver())
        A = s.equation.matrix.matrix.toarray()
        fipy_res = A @ np.asarray(s.var.value).ravel() - np.asarray(s.equation.RHSvector)
        ours = s.residual(dt=dt).ravel()
        assert np.max(np.abs(ours)) > 1e-2  # a state far from solving the step
        assert np.max(np.abs(fipy_res - ours)) < 1e-13


# -- steady states: the JJ case of the theory issue (wall-dense, e = 0.85, Δ = 180) -------------
CASE = dict(e=0.85, nubar=0.121, height=180.0, phi=0.2, Phi=0.24)


def _steady(model, h):
    s = HydroSystem(CASE["height"], h, CASE["e"], model, phi=CASE["phi"], Phi=CASE["Phi"])
    s.set_state(**uniform_state(s.y, CASE["nubar"], CASE["height"], theta0=1.0))
    return integrate(s, 0.0, [], steady=True)


@pytest.fixture(scope="module")
def steady_runs():
    return {(model, h): _steady(model, h) for model in ("full", "reduced") for h in (2.0, 1.0)}


def _against_quadrature(run, with_lambda):
    from shearstudy.theory.steady import solve_steady

    s, out, st = run.system, run.outputs[-1], run.states[-1]
    ref = solve_steady(s.e, out["tau"], out["p"], s.mass() / s.height, s.height, with_lambda=with_lambda)
    return ({"nu": np.max(np.abs(st["nu"] - np.interp(s.y, ref.y, ref.nu))),
             "theta": np.max(np.abs(st["theta"] / np.interp(s.y, ref.y, ref.theta) - 1)),
             "ux": np.max(np.abs(st["ux"] - np.interp(s.y, ref.y, ref.ux)))}, ref)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_steady_state_closes_the_energy_balance(steady_runs, model):
    """Wall shear work = bulk loss ∫χ + wall loss Γ (notes §4), from the discrete fluxes, to solver tolerance."""
    run = steady_runs[(model, 1.0)]
    bal = run.steady["energy_balance"]
    assert bal["wall_work"] > 0 and bal["bulk_loss"] > 0 and bal["wall_loss"] > 0
    assert bal["wall_loss"] > 0.05 * bal["wall_work"]  # both loss channels matter in this case
    assert abs(bal["residual"]) < 1e-10 * bal["wall_work"], bal
    assert abs(bal["residual"]) == pytest.approx(abs(energy_balance(run.system)["residual"]), abs=1e-15)
    # mass kept through the continuation
    assert run.system.mass() == pytest.approx(CASE["nubar"] * CASE["height"], rel=1e-12)


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_steady_state_matches_the_quadrature_with_its_own_stresses(steady_runs, model):
    """ν, θ, u_x of the FiPy steady state against steady.solve_steady with the p, τ the solution implies:
    second-order agreement in h (the reduced model against the quadrature without λ)."""
    errs = {}
    for h in (2.0, 1.0):
        run = steady_runs[(model, h)]
        st, out = run.states[-1], run.outputs[-1]
        assert np.max(np.abs(st["uy"])) < 1e-12
        assert np.ptp(st["Pi"]) < 1e-10 * out["p"]  # P_yy uniform
        errs[h], ref = _against_quadrature(run, with_lambda=(model == "full"))
        # a wall-dense state: ν rises from ≈ 0.10 at the centre to ≈ 0.22 next to the walls
        assert np.ptp(st["nu"]) > 0.1 and ref.centre == "min"
    assert errs[1.0]["nu"] < 3e-4 and errs[1.0]["theta"] < 2e-3 and errs[1.0]["ux"] < 1e-4, errs
    for k in ("nu", "theta", "ux"):
        assert 3.0 < errs[2.0][k] / errs[1.0][k] < 5.0, (k, errs)  # ≈ 4: second order


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_steady_stresses_match_the_jj_boundary_value_problem(steady_runs, model):
    """p, τ and ν(0) of the FiPy steady state against steady.solve_jj (same walls, solved for p, τ), O(h²)."""
    from shearstudy.theory.steady import solve_jj

    jj = solve_jj(CASE["e"], CASE["phi"], CASE["Phi"], CASE["nubar"], CASE["height"], with_lambda=(model == "full"))
    rel = {}
    for h in (2.0, 1.0):
        out = steady_runs[(model, h)].outputs[-1]
        rel[h] = (abs(out["p"] / jj.p - 1), abs(out["tau"] / jj.tau - 1), abs(out["nu0"] - jj.nu0))
    assert max(rel[1.0][:2]) < 3e-3 and rel[1.0][2] < 1e-3, rel
    assert all(2.5 < a / b < 5.5 for a, b in zip(rel[2.0], rel[1.0])), rel


def test_full_and_reduced_steady_states_differ_only_through_lambda(steady_runs):
    """The reduced model's steady state is the quadrature without λ; λ matters here, so the models differ."""
    full, red = steady_runs[("full", 1.0)], steady_runs[("reduced", 1.0)]
    err_red_vs_nolam, _ = _against_quadrature(red, with_lambda=False)
    err_red_vs_lam, _ = _against_quadrature(red, with_lambda=True)
    assert err_red_vs_nolam["nu"] < 3e-4
    assert err_red_vs_lam["nu"] > 10 * err_red_vs_nolam["nu"]  # the wrong quadrature is clearly worse
    diff = np.max(np.abs(full.states[-1]["nu"] - red.states[-1]["nu"]))
    err_full, _ = _against_quadrature(full, with_lambda=True)
    assert diff > 10 * max(err_full["nu"], err_red_vs_nolam["nu"]), (diff, err_full, err_red_vs_nolam)


# -- closures ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("closure", ["enskog", pytest.param("ekt", marks=pytest.mark.full),  # the other two with -m full
                                     pytest.param("garzo-dufty", marks=pytest.mark.full)])
def test_closure_steady_state_balances_and_matches_its_quadrature(closure):
    """With another closure the FiPy steady state still closes its energy balance (bulk loss from the closure's χ),
    and ν(y) matches steady.solve_steady with the same closure and the stresses the solution implies (O(h²):
    the h = 2 tolerance of the paper's case, 4 × the h = 1 one)."""
    s = HydroSystem(CASE["height"], 2.0, CASE["e"], "full", phi=CASE["phi"], Phi=CASE["Phi"], closure=closure)
    s.set_state(**uniform_state(s.y, CASE["nubar"], CASE["height"], theta0=1.0))
    run = integrate(s, 0.0, [], steady=True)
    bal = run.steady["energy_balance"]
    assert abs(bal["residual"]) < 1e-10 * bal["wall_work"]
    st, out = run.states[-1], run.outputs[-1]
    chi = kinetic.chi(st["nu"], st["theta"], 0.0, s.e, closure=closure, dux=np.gradient(st["ux"], s.y))
    assert bal["bulk_loss"] == pytest.approx(float(np.sum(chi) * s.h), rel=2e-2)  # cell χ vs a smooth estimate
    from shearstudy.theory.steady import solve_steady

    ref = solve_steady(s.e, out["tau"], out["p"], s.mass() / s.height, s.height, closure=closure)
    assert np.max(np.abs(st["nu"] - np.interp(s.y, ref.y, ref.nu))) < 1.2e-3
    assert run.profiles().meta["closure"] == closure


def test_a_steady_solver_that_gives_up_keeps_what_it_computed(monkeypatch):
    """When Newton on the steady equations fails, integrate raises RunAborted carrying the run: the outputs so far
    and the last state the continuation reached ("last"), with the reason."""
    from shearstudy.errors import RunAborted
    from shearstudy.theory.hydro import solve

    real = solve.newton_step

    def failing(sys, dt, *args, **kw):
        if dt is None:
            raise solve.StepFailed("sweeps", "Newton did not converge (forced by the test)")
        return real(sys, dt, *args, **kw)

    monkeypatch.setattr(solve, "newton_step", failing)
    s = _system(20.0, 2.0, nubar=0.15)
    with pytest.raises(RunAborted, match="forced by the test") as info:
        integrate(s, 0.0, [1.0], steady=True)
    run = info.value.run
    assert [o["label"] for o in run.outputs] == ["initial", "t", "last"]
    assert run.outputs[-1]["t"] > 1.0 and np.all(np.isfinite(run.states[-1]["nu"]))
    assert run.profiles().nu.shape[0] == 3
