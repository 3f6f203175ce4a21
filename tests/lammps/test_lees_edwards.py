"""Real LAMMPS runs of Lees–Edwards boxes (``box.kind = "lees-edwards"``) through the package's worker: the
energy balance about the imposed shear, uniformity, and the dilute limit against Chapman–Enskog."""

import math

import numpy as np
import pytest

from shearstudy import scene as scene_mod, stats
from shearstudy.dem.run import run_scene
from shearstudy.lees_edwards import shear_rate_lammps
from shearstudy.runfolder import HOMOGENEOUS_SERIES, RunFolder
from shearstudy.study import homogeneous
from shearstudy.theory import kinetic


START = 16.0  # 2σ/U: after the start (the growth's elastic energy is released within ~10 time units)


def _scene(name, n, height, nu, rate, t_end, theta0, window, sample_every, block, contact=None, dt=8e-4,
           snapshots=""):
    raw = {"name": name, "particles": {"n": n},
           "box": {"kind": "lees-edwards", "height": height, "nubar": nu, "shear_rate": rate},
           "contact": {"tangential": False, **(contact or {})},
           "time": {"dt": dt, "t_end": t_end, "steady_block": block},
           "initial": {"theta": theta0},
           "measure": {"window": window, "sample_every": sample_every, "dissipation": True, "snapshots": snapshots}}
    return scene_mod.from_dict(raw)


@pytest.fixture(scope="module")
def small_box(tmp_path_factory):
    """150 frictionless disks at ν = 0.5 (placed small and grown) sheared at ∂_y u_x = 0.245 for 80 time units
    (100 000 steps): the worker's chunks, fix deform, the contact losses across the sheared boundary, and snapshots
    every 0.2 time units after the start for the pairs at contact.  (At ν = 0.3 a box this small is still clustering
    after 80 time units: its θ(y) departs from flat by 30 %.)"""
    snaps = ", ".join(f"{t:g}" for t in np.arange(START, 80.0 + 1e-9, 0.2))
    s = _scene("le-small", 150, 16.0, 0.5, 0.245, 80.0, 0.25, window=4.0, sample_every=125, block=8.0,
               snapshots=snaps)
    folder = tmp_path_factory.mktemp("le") / "run"
    summary = run_scene(s, folder, progress=False)
    assert summary["status"] == "finished", summary
    return s, RunFolder(folder)


def test_the_tilt_grows_at_the_imposed_rate_through_the_chunks(small_box):
    """fix deform sees one run across the worker's chunks: the final tilt is γ̇ L_y t modulo the flips by L_x
    (a chunked 'pre no' run without start/stop would put it back at every chunk)."""
    s, folder = small_box
    log = folder.file("log.lammps").read_text().splitlines()
    rows = [ln.split() for ln in log if ln.split() and ln.split()[0] == str(s.n_steps)]
    xy = float(rows[-1][2])
    expected = shear_rate_lammps(s) * s.box.height * s.n_steps * s.dt_lammps
    L = s.length
    assert abs(((xy - expected) + L / 2) % L - L / 2) < 1e-6, (xy, expected)


def test_shear_work_equals_the_measured_loss_plus_the_energy_stored(small_box):
    """dE/dt = −γ̇ A P_xy − Γ A − dE_el/dt exactly (docs/physics.md §10): the shear power less the contact losses
    (two independent measurements: the stress from LAMMPS's virial and velocities, the losses from every contact's
    dashpot) equals the slope of the energy about the shear, and after the start they balance."""
    s, folder = small_box
    h = folder.timeseries(HOMOGENEOUS_SERIES)
    d = folder.dissipation_series()
    late = h["t"] >= START
    net = (h["P_shear"] - d["D_pp"])[late]
    m, err = stats.batch_means(net, 10)
    slope, slope_err = stats.trend(h["t"][late], (h["E_pec"] + d["E_el"])[late], 10)
    assert abs(m - slope) <= 3 * math.hypot(err, slope_err), (m, err, slope, slope_err)
    work, work_err = stats.batch_means(h["P_shear"][late], 10)
    loss, loss_err = stats.batch_means(d["D_pp"][late], 10)
    assert abs(work - loss) <= 3 * math.hypot(work_err, loss_err) + 0.02 * loss, (work, work_err, loss, loss_err)
    theta, theta_err = stats.batch_means(h["theta"][late], 10)
    assert 0.05 < theta < 2.0 and theta_err < 0.1 * theta  # no runaway heating or freezing


def test_the_sheared_box_stays_uniform(small_box):
    """ν(y), u_x(y) − γ̇y and θ(y) are flat within their window errors (reduced χ² against flat)."""
    s, folder = small_box
    prof = folder.profiles()
    u = homogeneous._uniformity(prof, prof.t_start >= START, s.box.shear_rate)
    for name in ("nu", "ux_minus_shear", "theta"):
        assert u[name]["chi2_dof"] <= homogeneous.UNIFORM_CHI2, (name, u[name]["chi2_dof"], u[name]["max_pull"])
        assert u[name]["max_relative"] < 0.1, (name, u[name]["max_relative"])


def test_pairs_at_contact_on_the_sheared_images_give_the_collisional_stress(small_box):
    """docs/physics.md §8's identity in the sheared box: χR₂ counted in the snapshots (χ the pre-collisional
    contact value, R₂ the approaching pairs' normal speeds, pairs across the y boundary on their sheared images)
    equals g_eff = P^c_yy/[½(1+ē)ν²θ] from LAMMPS's virial and the samples' θ, two independent measurements,
    within their errors; the pairs' g(σ⁺) of all pairs is LAMMPS's compute rdf's (its own images) within errors;
    and each snapshot's stored tilt is γ̇L_y t modulo the flips by L_x."""
    s, folder = small_box
    snap = folder.snapshots()
    wrap = (snap["tilt"] - s.box.shear_rate * s.box.height * snap["t"]) / s.length
    assert np.max(np.abs(wrap - np.round(wrap))) < 1e-6
    cp = homogeneous.contact_pairs(folder, START)
    assert len(cp.times) >= 100 and cp.n_pairs[0] > 1000
    h = folder.timeseries(HOMOGENEOUS_SERIES)
    late = h["t"] >= START
    ebar = homogeneous.theory_restitution(s.contact_law)["ebar"]
    g_eff, g_eff_err = homogeneous._batched(
        lambda m: m["Pc_yy"] / (0.5 * (1 + ebar) * s.box.nubar**2 * m["theta"]),
        {"Pc_yy": h["Pc_yy"][late], "theta": h["theta"][late]})
    g, R2 = float(cp.g_contact[0]), float(cp.R2[0])
    prod_err = g * R2 * math.hypot(cp.g_contact_err[0] / g, cp.R2_err[0] / R2)
    assert abs(g_eff - g * R2) <= 3 * math.hypot(g_eff_err, prod_err), (g_eff, g_eff_err, g, R2, prod_err)
    assert prod_err < 0.06 * g_eff  # the test has teeth
    rdf = folder.file("pairs-rdf.npz")
    from shearstudy.dem.measurements.windows import load as load_windows

    w = load_windows(rdf)
    g_rdf = homogeneous.contact_value(w["r_edges"], np.asarray(w["g"])[np.asarray(w["t_start"]) >= START].mean(axis=0))
    g = float(cp.g_contact[0])
    assert abs(g_rdf - g) <= 3 * cp.g_contact_err[0] + 0.01 * g, (g_rdf, g, cp.g_contact_err[0])


@pytest.mark.full
def test_dilute_nearly_elastic_shear_has_the_chapman_enskog_pressure_and_viscosity(tmp_path):
    """ν = 0.05, ē = 0.97: Z = 2p/(νθ) = 1 + (1+e)νg (Table I) and η = −2P_xy/(θ^½γ̇) equal to the 2D Enskog η,
    whose dilute elastic limit is Chapman–Enskog's √(2π)/8, within errors.  The reduced shear rate γ̇/θ^½ is ~0.05,
    so Burnett corrections are below the errors."""
    e = 0.97
    c = kinetic.coefficients(0.05, e, closure="enskog")
    R_u = math.sqrt(4 * (1 - e * e) * float(c.nu2g) / (kinetic.SQRT_2PI * float(c.eta)))
    rate = float(f"{R_u * 0.5:.4g}")  # θ ≈ 0.25 if Enskog is right; the box starts there
    s = _scene("le-dilute", 200, 63.0, 0.05, rate, 2000.0, 0.25, window=10.0, sample_every=250, block=100.0,
               contact={"target_e": e})
    run_scene(s, tmp_path / "run", progress=False)
    r = homogeneous.analyse(RunFolder(tmp_path / "run"))
    assert r["steady"], r
    m = r["measured"]
    Z_theory = 1 + (1 + e) * 0.05 * float(c.g)
    assert abs(m["Z"][0] - Z_theory) <= 3 * m["Z"][1] + 0.01 * Z_theory, (m["Z"], Z_theory)
    ratio = r["ratios"]["enskog"]["eta"]
    assert abs(ratio[0] - 1) <= 3 * ratio[1] + 0.03, ratio
    assert abs(m["work_over_loss"][0] - 1) <= 3 * m["work_over_loss"][1] + 0.02, m["work_over_loss"]
