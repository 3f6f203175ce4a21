"""The local continuum tests (shearstudy.study.local) on small real steady runs.

Two seeds of a small, strongly inelastic frictionless sheared gas (100 disks, Δ = 10σ, e = 0.8; steady after
t ≈ 10, as in ``test_stress.py``) and one frictional seed, with the stress and dissipation measurements on.  The
windows after t = 10 are the steady state.  What is checked: the stress measurement's momentum balance, the
equation of state common to every closure, that Eq. (23) as printed underestimates the loss (docs/physics.md §3,
E3), the wall constants of Eqs. (29)–(32) and the energy balance closed by the measured heat flux.
"""

import math

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.deck import stress_every
from shearstudy.dem.run import run_scene
from shearstudy.study import local
from small_systems import needs_plugin

T0 = 10.0
WALL_LAYER = 2.0  # a 10σ channel: the slabs within 2σ of a wall crest are the wall layer


def _run(folder, seed, frictional, **more):
    values = {"particles.n": 100, "box.height": 10.0, "box.nubar": 0.2, "contact.target_e": 0.8,
              "initial.theta": 0.3, "time.t_end": 60.0, "measure.window": 5.0, "measure.stress": True,
              "measure.dissipation": True, "time.seed": seed, **more}
    if not frictional:
        values["contact.tangential"] = False
    run_scene(scene_mod.shipped("quick").with_values(values), folder, progress=False)
    return local.steady_run(folder, T0, label="frictional" if frictional else "frictionless")


@pytest.fixture(scope="module")
def frictionless(tmp_path_factory):
    base = tmp_path_factory.mktemp("local")
    return [_run(base / f"seed{s}", s, False) for s in (3, 4)]


@pytest.fixture(scope="module")
def frictional(tmp_path_factory):
    return [_run(tmp_path_factory.mktemp("local_fr") / "seed3", 3, True)]


def test_momentum_balance_of_the_stress_measurement(frictionless):
    mb = local.momentum_balance(frictionless)
    assert mb.seeds == (3, 4)
    assert mb.pxy_rms_over_err < 2.0 and mb.pyy_rms_over_err < 2.0, (mb.pxy_rms_over_err, mb.pyy_rms_over_err)
    assert abs(mb.tau_top - mb.tau_bot) < 3 * math.hypot(mb.tau_top_err, mb.tau_bot_err)
    assert abs(mb.tau_wall) > 5 * mb.tau_wall_err and mb.tau_wall < 0  # a resolved stress, τ < 0 (top at +U/2)
    assert mb.p_wall > 5 * mb.p_wall_err


def test_steady_runs_hold_every_measured_field(frictionless, frictional):
    for r in frictionless + frictional:
        assert r.n_windows == 10
        for name in ("nu", "ux", "theta", "Pxy", "Pyy", "qy", "chi"):
            assert np.all(np.isfinite(getattr(r, name))) and np.all(getattr(r, name + "_err") > 0), name
        assert r.gamma_wall > 3 * r.gamma_wall_err
        assert r.channel_nu == pytest.approx(0.2, abs=0.03)  # ν̄ of the scene (disks sit inside the crests)


def test_local_constitutive_elements(frictionless):
    t = local.constitutive_test(frictionless, closures=("paper", "enskog", "garzo-dufty"), wall_layer=WALL_LAYER)
    assert set(t.region) == {"dense", "dilute", "wall"}
    for c in t.closures:
        # one equation of state, Henderson's g (Eq. 24) in every closure: it holds in the bulk
        for reg in ("dense", "dilute"):
            s = t.stat(c, "pressure", reg)
            assert s.n >= 3 and 0.85 < s.mean < 1.15, (c, reg, s)
        s = t.stat(c, "viscosity")
        assert s.n >= 8 and 0.5 < s.mean < 2.5, (c, s)
    # Eq. (23) as printed is half the Enskog loss (E3): the DEM loses about twice what it predicts
    paper, enskog = t.stat("paper", "loss"), t.stat("enskog", "loss")
    assert paper.mean > 1.5 and paper.verdict == "fails", paper
    assert 0.7 < enskog.mean < 1.6, enskog
    assert "pressure" in t.table()


def test_collisional_pressure_gives_the_contact_value_of_eq_24(frictionless, frictional):
    # P^c_yy = ½(1+ē)ν²gθ for hard disks; these slabs (ν ≲ 0.35) are where Eq. (24) is Henderson's g_c and
    # holds, so the DEM's contact value agrees with it, with and without friction (the normal impulse is ē's)
    for runs in (frictionless, frictional):
        t = local.constitutive_test(runs, closures=("paper",), wall_layer=WALL_LAYER)
        for reg in ("dense", "dilute"):
            s = t.stat("paper", "contact", reg)
            assert s.n >= 3 and abs(s.mean - 1) < max(0.1, 3 * s.mean_err), (reg, s)
        assert local.contact_against_henderson(t)["all"].mean == pytest.approx(t.stat("paper", "contact").mean,
                                                                                rel=1e-3)
        assert t.ebar == pytest.approx(0.8, abs=0.01)  # contact.target_e sets ē; with friction the closures' e is lower
        assert runs[0].e < t.ebar - 0.01 if runs is frictional else runs[0].e == pytest.approx(t.ebar)


def test_wall_constants_of_eqs_29_to_32(frictionless, frictional):
    wl = local.wall_laws({"frictionless": frictionless, "frictional": frictional})
    assert len(wl.points) == 6
    phi = wl.constancy[("phi", "frictionless")]
    assert phi.n == 4 and phi.constant, phi  # one roughness for both walls of both seeds
    assert 0.1 < phi.mean < 0.4 and phi.mean_err < 0.3 * phi.mean, phi
    assert wl.constancy[("Phi", "frictionless")].constant
    for p in wl.points:
        assert p.slip > 0.3 and p.phi > 3 * p.phi_err and p.Phi > 3 * p.Phi_err, p
        # the wall loss measured at the contacts and from the global energy balance agree
        assert abs(p.Phi - p.Phi_balance) < 3 * math.hypot(p.Phi_err, p.Phi_balance_err), p
        if p.case == "frictionless":  # (with friction q^c_y lacks the couple part, docs/physics.md §8)
            # the energy condition (31) with the wall slab's values holds to within half the slip heating
            assert abs(p.jj_residual) < 0.5 * p.slip * abs(p.tau), p


def test_heat_flux_from_the_energy_balance(frictionless, frictional):
    for runs in (frictionless, frictional):
        hf = local.heat_flux_check(runs)
        assert hf.top_rms_over_err < 2.0 and hf.bot_rms_over_err < 2.0, (hf.top_rms_over_err, hf.bot_rms_over_err)
        assert abs(hf.balance_residual) < 3 * hf.balance_residual_err, (hf.balance_residual, hf.balance_residual_err)
        # heat flows from the walls into the channel (q_y > 0 at the bottom, < 0 at the top), measured and integrated
        assert hf.qy[0] > 0 > hf.qy[-1] and hf.q_bot[0] > 0 > hf.q_top[-1]


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    """A moderately dense, mildly inelastic sheared gas (600 disks, Δ = 20σ, ν̄ = 0.4, e = 0.9, frictionless),
    steady after t ≈ 10, with a snapshot every 2 time units."""
    folder = tmp_path_factory.mktemp("dense") / "run"
    values = {"particles.n": 600, "box.height": 20.0, "box.nubar": 0.4, "contact.target_e": 0.9,
              "contact.tangential": False, "initial.theta": 0.3, "time.t_end": 40.0, "measure.window": 5.0,
              "measure.stress": True, "measure.snapshots": ", ".join(str(t) for t in range(12, 41, 2)),
              "time.seed": 3}
    run_scene(scene_mod.shipped("quick").with_values(values), folder, progress=False)
    return folder


@pytest.mark.full  # its own 600-disk run; the pair counting is checked on known configurations in test_pairs.py
def test_pairs_at_contact_agree_with_the_collisional_stress(dense):
    # three independent measurements of the same collisions: pairs counted at contact g(σ⁺), the normal speeds of
    # the approaching ones R₂ (snapshots), and the collisional P_yy measured inside LAMMPS at every step (g_eff);
    # in this mild gas molecular chaos holds, so g(σ⁺) is Eq. (24)'s, R₂ = 1 and g_eff = χR₂, χ the pre-collisional
    # contact value; with g(σ⁺) of all pairs, (1 + 1/ē)/2 ≈ 1.06 larger, the ratio is still 1 within this run's error
    from shearstudy.dem.band import Centreline
    from shearstudy.study import measurements as meas
    from shearstudy.study.local import pairs

    r = meas.load_run(dense)
    st = local.steady_run(dense, T0)
    L, H = float(r.scene.length), float(r.scene.box.height)
    snap = r.snapshots
    edges = np.arange(-H / 2, H / 2 + 1e-9, 2.0)
    sums = [pairs.snapshot_sums(snap["x"][k], snap["y"][k], snap["ux"][k], snap["uy"][k], L, H,
                                Centreline.flat(0.0, L, H), edges) for k in range(snap["t"].size) if snap["t"][k] > T0]
    assert len(sums) == 15
    cp = pairs.combine_sums(sums)
    g_eff, g_eff_err = pairs.stress_contact_value(cp, st)
    summary = pairs.region_summary(cp, st.e, 0.3, g_eff, g_eff_err)
    assert summary["n"] >= 6
    for name in ("g_over_eq24", "R2", "identity", "identity_all"):
        s = summary[name]
        assert s.mean_err < 0.25 and abs(s.mean - 1) < 3 * s.mean_err, (name, s)


@pytest.fixture(scope="module", params=[False, pytest.param(True, marks=pytest.mark.full)],
                ids=["frictionless", "frictional"])
def from_rest(request, tmp_path_factory):
    """A channel of 30σ set in motion from rest (u_x = 0 at t = 0) by its walls, t = 0–12: a state still
    changing, with the stress (both routes) and dissipation measured."""
    values = {"particles.n": 150, "box.height": 30.0, "box.nubar": 0.1, "contact.target_e": 0.8,
              "initial.theta": 0.3, "time.t_end": 12.0, "measure.window": 2.0, "measure.stress": True,
              "measure.stress_pairs": True, "measure.dissipation": True, "time.seed": 3}
    if not request.param:
        values["contact.tangential"] = False
    folder = tmp_path_factory.mktemp("rest") / "run"
    run_scene(scene_mod.shipped("quick").with_values(values), folder, progress=False)
    return request.param, folder


def test_the_storage_term_closes_the_momentum_balance_of_a_state_still_changing(from_rest):
    """Over t = 0–12 the x-averaged slab stresses are far from the walls' (the steady balance fails), and the
    momentum the state gains, S(y), accounts for the difference (docs/physics.md §8), for P_xy and P_yy alike."""
    _, folder = from_rest
    mb = local.momentum_balance(folder, 0.0, 12.0)
    for P, S, wall in ((mb.Pxy, mb.Sxy, mb.tau_wall), (mb.Pyy, mb.Syy, mb.p_wall)):
        deviation = math.sqrt(np.mean((P - wall) ** 2))
        residual = math.sqrt(np.mean((P + S - wall) ** 2))
        assert residual < deviation / 2, (residual, deviation)  # storage explains most of the deviation
    assert mb.pxy_steady_rms_over_err > 2.0 and mb.pxy_rms_over_err < 2.0 and mb.pyy_rms_over_err < 2.0
    assert mb.pxy_storage_rms == pytest.approx(math.sqrt(np.mean(mb.Sxy**2)))
    # the walls differ by the channel's momentum gain: within errors once it is counted
    assert abs(mb.walls_z) < 2.0 and abs(mb.p_walls_z) < 2.0


def test_the_energy_balance_slab_by_slab_with_its_storage_term(from_rest, frictionless, frictional):
    """J_y(y), the channel-frame energy flux (kinetic with spin + the contacts' collisional part), against the
    walls' power, the measured losses and the energy the state stores: within errors in the state from rest, with
    the storage term taking up most of what the steady balance leaves, and in the steady small runs."""
    fr, folder = from_rest
    eb = local.energy_balance_local(folder, 0.0, 12.0)
    assert eb.route == "contacts" and eb.rms_over_err < 2.0
    without = math.sqrt(np.mean((eb.J - eb.J_int - eb.Se) ** 2))
    assert math.sqrt(np.mean((eb.J - eb.J_int) ** 2)) < (0.5 if fr else 0.8) * without
    assert eb.storage_rms > 0.3 * without  # the storage term is a real part of the balance here
    for runs in (frictionless, frictional):  # steady: the per-atom route (these runs did not measure contacts)
        steady = local.energy_balance_local(runs)
        assert steady.route == "per-atom" and steady.rms_over_err < 2.0



@needs_plugin
def test_the_loss_summed_inside_lammps_closes_the_energy_balance(tmp_path, frictional):
    """measure.compiled: every contact's loss evaluated every stress_every steps inside LAMMPS and averaged between
    samples (shearstudy.dem.measurements.dissipation).  The same seed follows the same trajectory as the frictional
    steady run, whose loss is read at the sample instants; with the loss summed inside LAMMPS the energy balance
    still closes slab by slab, and the balance's error is no larger."""
    s = scene_mod.shipped("quick")
    assert stress_every(s) < s.measure.sample_every  # the compiled loss is a mean over several evaluations
    compiled = local.energy_balance_local([_run(tmp_path / "compiled", 3, True, **{"measure.compiled": True})])
    instants = local.energy_balance_local(frictional)
    assert compiled.route == instants.route == "per-atom"
    assert compiled.rms_over_err < 2.0, compiled.rms_over_err
    assert np.median(compiled.J_int_err) <= 1.02 * np.median(instants.J_int_err)
    np.testing.assert_allclose(compiled.J, instants.J, rtol=1e-9)  # the same trajectory and the same flux
