"""What a Lees–Edwards run says about the constitutive functions (docs/physics.md §10): its steady state, means with
correlated errors, its uniformity, and the ratios to each closure at the measured ν and θ.

Everything is in the paper's units (stress ρ_pU²/4, temperature U²/8, loss rate ρ_pU³/(8σ), γ̇ = ∂_y u_x in
U/(2σ)).  From the run folder of a ``box.kind = "lees-edwards"`` scene (``homogeneous.csv``, ``dissipation.csv``,
``profiles.npz``, ``pairs-rdf.npz``):

* **steady** by the package's criterion (:mod:`shearstudy.dem.steadiness`) with the shear power −γ̇ A P_xy in the
  place of the wall power and the energy about the imposed shear (plus the elastic energy of the contacts) in the
  place of E: every block balances energy, no order parameter of the profiles trends, consecutive blocks'
  profiles agree.  Everything below is averaged from the onset ``t_steady`` to the end.
* **means and errors**: every derived number f (η, the ratios, ...) is computed from the means of its inputs, and
  its error from the scatter of f over :data:`N_BATCHES` contiguous batches of the steady samples (batch means,
  valid for batches longer than the correlation time; :func:`shearstudy.stats.batch_means` for single series).
* **pressure** p = (P_xx + P_yy)/2 (kinetic + collisional); Z = 2p/(νθ), the compressibility factor, is
  1 + (1+e)νg for every closure (Table I's pθ = ½[ν + (1+e)ν²g]θ).
* **viscosity** η = −2 P_xy/(θ^½ γ̇) (the paper's η, twice the usual μ, docs/closures.md §1).
* **loss** Γ per area from the measured contact losses (``measure.dissipation``), against −P_xy γ̇, the shear work
  per area: equal in the steady state (the conservation check, ``work_over_loss``).
* **g(σ⁺)** from g(r): the log-linear extrapolation to r = σ of the first three bins at r ≥ σ (as
  docs/physics.md §8 does in the channel); and g_eff = P^c_yy/[½(1+ē)ν²θ], the contact value the collisional
  stress implies (with the normal restitution ē of the contact law).
* **pairs at contact** (with ``measure.snapshots``): g(σ⁺), R₂ and R₃ counted in the steady snapshots on the
  sheared images (:func:`contact_pairs`), the pre-collisional contact value χ, and the identity g_eff = χR₂
  (:func:`pair_summary`).
* **uniformity**: ν(y), u_x(y) − γ̇ y (less each window's drift, its ν-weighted mean) and θ(y) over the steady
  windows against flat (ν̄, 0, their ν-weighted mean), reduced χ² with errors from the scatter of batches of consecutive windows (each at least
  :data:`UNIFORM_BATCH_TIME` long, the variance pooled over the slabs); uniform when each is ≤ :data:`UNIFORM_CHI2`.  Also the largest departure from flat relative to ν̄, θ̄ and γ̇L_y/2 (``max_relative``).
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy import stats
from shearstudy.contact import theory_restitution
from shearstudy.dem import steadiness as steady_mod
from shearstudy.dem.measurements.windows import load as load_windows
from shearstudy.dem.order import order_parameters
from shearstudy.errors import InputError
from shearstudy.runfolder import HOMOGENEOUS_SERIES, PAIR_DISTRIBUTION
from shearstudy.theory import kinetic
from shearstudy.theory.closure_names import friction_params

N_BATCHES = 10
#: the box's mean temperature per window, an order parameter of the steadiness criterion (judged)
THETA_NAME = "theta_mean"
#: the shortest batch of windows for the uniformity errors (2σ/U): several relaxation times of the slowest
#: transverse mode of a box of L_y ~ 15σ at ν = 0.5 (~5 time units)
UNIFORM_BATCH_TIME = 20.0
#: the largest reduced χ² of a profile against flat that still counts as uniform (the criterion's chi2_max)
UNIFORM_CHI2 = steady_mod.DEFAULTS["chi2_max"]
CLOSURES = ("paper", "enskog", "garzo-dufty", "ekt", "measured-cooling")


def _batched(fn, series: dict, n_batches: int = N_BATCHES) -> tuple[float, float]:
    """fn(means) over all samples and its error from the scatter of fn over contiguous batches."""
    n = min(len(v) for v in series.values())
    full = fn({k: float(np.mean(v[:n])) for k, v in series.items()})
    b = n // n_batches
    vals = [fn({k: float(np.mean(v[i * b:(i + 1) * b])) for k, v in series.items()}) for i in range(n_batches)]
    return float(full), float(np.std(vals, ddof=1) / math.sqrt(n_batches))


def steadiness_of(folder, scene):
    """The package's criterion on the run, with the shear power and the energy about the imposed shear, (a) and
    (b) as in the channel, with the box's mean temperature (ν-weighted over the slabs, per window) among the
    order parameters, and without (c): the profiles of consecutive blocks are not compared, since the averaged
    profiles are tested against flat instead (:func:`_uniformity`), which a homogeneous state must be and which
    also fails where consecutive blocks differ.  (In the box the windows of a block are correlated by the slow
    transverse modes, so (c)'s errors were too small: it failed blocks of a state whose energy, temperature and
    density peak were steady.)  The first block is never part of the steady state (``t_min``): it holds the start,
    where a dense box releases the elastic energy its growth left in the contacts (θ three times its steady
    value for ~20 time units at ν ≥ 0.55), which the block tests did not always see inside one block.

    The x-momentum content ½[M_below − M_above] about the box's centre is reported, not judged: in a periodic
    sheared box it is the amplitude of the slowest transverse mode of u_x − γ̇y, which fluctuates with a
    correlation time ~ ρL_y²/η (hundreds of time units in a dilute box) that no block can resolve, so its
    wander looked like a drift (as the band's position does in the channel, docs/physics.md §9).  Whether the
    averaged flow is the imposed one is judged by the uniformity of u_x − γ̇y instead (:func:`_uniformity`)."""
    h = folder.timeseries(HOMOGENEOUS_SERIES)
    prof = folder.profiles()
    E = np.asarray(h["E_pec"], float).copy()
    dis = folder.dissipation_series()
    if dis is not None and dis["t"].size == h["t"].size:
        E = E + dis["E_el"]
    op = order_parameters(prof, nubar=scene.box.nubar)
    order = {**{k: np.asarray(op[k], float) for k in steady_mod.ORDER_NAMES}, **steady_mod.momentum_order(prof)}
    # a parameter constant over every window (no dense band: cluster width 0) carries no trend and no error
    order = {k: v for k, v in order.items() if np.nanstd(v) > 0}
    nu_w = np.nan_to_num(prof.nu)
    order[THETA_NAME] = np.sum(nu_w * np.nan_to_num(prof.theta), axis=1) / np.sum(nu_w, axis=1)
    n = min(int(np.searchsorted(h["t"], prof.t_end[-1] + 1e-9)), h["t"].size)
    tracker = steady_mod.SteadinessTracker(
        windows_per_block=max(2, round(scene.time.steady_block / scene.measure.window)),
        t_min=scene.time.steady_block,  # the first block holds the start (module docstring)
        reported=steady_mod.POSITION_NAMES + (steady_mod.MOMENTUM_NAME,))
    return tracker.update(h["t"][:n], E[:n], h["P_shear"][:n], prof.t_end, order, None, prof.t_start)


def contact_value(r_edges, g) -> float:
    """g(σ⁺): log-linear extrapolation to r = σ (= 1) of the first three bins with r ≥ σ."""
    centres = 0.5 * (r_edges[1:] + r_edges[:-1])
    k = np.flatnonzero(r_edges[:-1] >= 1.0 - 1e-9)[:3]
    gk = g[k]
    if k.size < 3 or np.any(gk <= 0):
        return float("nan")
    a, b = np.polyfit(centres[k] - 1.0, np.log(gk), 1)
    return float(np.exp(b))


def _uniformity(prof, keep, rate: float) -> dict:
    """Reduced χ² of ν(y), u_x(y) − γ̇y, θ(y) against flat over the windows ``keep`` (module docstring)."""
    y = prof.y
    out = {}
    nu = prof.nu[keep]
    dev = prof.ux[keep] - rate * y[None, :]
    w = np.nan_to_num(nu)
    dev = dev - (np.nansum(w * dev, axis=1) / np.sum(w, axis=1))[:, None]  # each window's own drift
    fields = {"nu": nu, "ux_minus_shear": dev, "theta": prof.theta[keep]}
    for name, a in fields.items():
        m = np.nanmean(a, axis=0)
        # errors from batches of consecutive windows at least UNIFORM_BATCH_TIME long (windows are correlated over
        # the slow modes of the box), the batch variance pooled over the slabs: under the hypothesis tested, a
        # homogeneous state, every slab fluctuates alike, and the pooled estimate has (batches − 1) × slabs
        # degrees of freedom instead of the heavy-tailed few of one slab's
        duration = float(prof.t_end[keep][-1] - prof.t_start[keep][0])
        nb = int(max(2, min(N_BATCHES, len(a), duration // UNIFORM_BATCH_TIME)))
        batches = np.array([np.nanmean(b, axis=0) for b in np.array_split(a, nb)])
        var = np.nanmean(np.nanvar(batches, axis=0, ddof=1))
        err = np.where(np.isfinite(m), math.sqrt(var / nb), np.nan)
        if name == "nu":
            ref = float(np.nanmean(m))
        elif name == "theta":
            w = np.nanmean(nu, axis=0)
            ref = float(np.nansum(w * m) / np.nansum(w))
        else:
            ref = 0.0
        ok = np.isfinite(err) & (err > 0)
        pulls = (m[ok] - ref) / err[ok]
        scale = abs(ref) if name != "ux_minus_shear" else rate * (y[-1] - y[0] + (y[1] - y[0])) / 2
        out[name] = {"chi2_dof": float(np.mean(pulls ** 2)) if ok.any() else float("nan"),
                     "max_pull": float(np.max(np.abs(pulls))) if ok.any() else float("nan"),
                     # the largest departure from flat relative to the mean (ν, θ) or to γ̇L_y/2 (u_x)
                     "max_relative": float(np.nanmax(np.abs(m - ref)) / scale),
                     "profile": m.tolist(), "error": err.tolist(), "reference": ref}
    out["y"] = y.tolist()
    out["uniform"] = bool(all(out[k]["chi2_dof"] <= UNIFORM_CHI2 for k in fields))
    return out


def analyse(folder, closures=CLOSURES) -> dict:
    """The steady homogeneous state of a Lees–Edwards run folder and its ratios to ``closures`` (module docstring)."""
    scene = folder.scene()
    if scene.box.kind != "lees-edwards":
        raise InputError(f"{folder.path}: box.kind = {scene.box.kind!r}; this analysis needs 'lees-edwards'")
    if not scene.measure.dissipation:
        raise InputError(f"{folder.path}: measure.dissipation = false; the loss rate needs it")
    verdict = steadiness_of(folder, scene)
    out = {"scene": scene.name, "N": scene.particles.n, "L_x": scene.length, "L_y": scene.box.height,
           "nu": scene.box.nubar, "shear_rate": scene.box.shear_rate, "dt": scene.time.dt, "t_end": scene.time.t_end,
           "tangential": scene.contact.tangential, "t_steady": verdict.t_steady,
           "steady_criterion": verdict.criterion, "energy_ratio": verdict.energy_ratio,
           "energy_ratio_err": verdict.energy_ratio_err}
    if verdict.t_steady is None:
        out["steady"] = False
        return out
    out["steady"] = True
    h = folder.timeseries(HOMOGENEOUS_SERIES)
    dis = folder.dissipation_series()
    keep = h["t"] > verdict.t_steady
    if dis is None or dis["t"].size != h["t"].size:
        raise InputError(f"{folder.path}: dissipation.csv does not have one row per sample of {HOMOGENEOUS_SERIES}")
    u = scene.units
    area = scene.length * scene.box.height
    loss = (dis["D_pp"] + np.nan_to_num(dis["Dt_pp"])) * u.power / area / u.loss_rate  # per area, ρ_pU³/(8σ)
    s = {k: np.asarray(h[k], float)[keep] for k in ("Pk_xx", "Pk_yy", "Pk_xy", "Pc_xx", "Pc_yy", "Pc_xy", "theta")}
    s["loss"] = loss[keep]
    rot = scene.contact.tangential
    if rot:
        s.update(omega=np.asarray(h["omega"], float)[keep], theta_rot=np.asarray(h["theta_rot"], float)[keep])
    theory = theory_restitution(scene.contact_law)
    e, ebar, nu, rate = theory["e"], theory["ebar"], scene.box.nubar, scene.box.shear_rate
    out.update(e=e, ebar=ebar, mu=theory["mu"], n_samples=int(keep.sum()))
    meas = {
        "P_xx": lambda m: m["Pk_xx"] + m["Pc_xx"], "P_yy": lambda m: m["Pk_yy"] + m["Pc_yy"],
        "P_xy": lambda m: m["Pk_xy"] + m["Pc_xy"], "Pc_yy": lambda m: m["Pc_yy"], "theta": lambda m: m["theta"],
        "p": lambda m: 0.5 * (m["Pk_xx"] + m["Pc_xx"] + m["Pk_yy"] + m["Pc_yy"]),
        "Z": lambda m: (m["Pk_xx"] + m["Pc_xx"] + m["Pk_yy"] + m["Pc_yy"]) / (nu * m["theta"]),
        "eta": lambda m: -2.0 * (m["Pk_xy"] + m["Pc_xy"]) / (math.sqrt(m["theta"]) * rate),
        "loss": lambda m: m["loss"], "shear_work": lambda m: -(m["Pk_xy"] + m["Pc_xy"]) * rate,
        "work_over_loss": lambda m: -(m["Pk_xy"] + m["Pc_xy"]) * rate / m["loss"],
        "normal_stress_difference": lambda m: (m["Pk_xx"] + m["Pc_xx"] - m["Pk_yy"] - m["Pc_yy"]) /
                                              (0.5 * (m["Pk_xx"] + m["Pc_xx"] + m["Pk_yy"] + m["Pc_yy"])),
        "g_eff": lambda m: m["Pc_yy"] / (0.5 * (1 + ebar) * nu * nu * m["theta"]),
        # the same from the collisional pressure ½(P^c_xx + P^c_yy): the normal impulses' trace, which does not
        # depend on how the contacts are oriented (docs/physics.md §8, "pairs at contact"; P^c_yy alone does)
        "g_eff_trace": lambda m: 0.5 * (m["Pc_xx"] + m["Pc_yy"]) / (0.5 * (1 + ebar) * nu * nu * m["theta"]),
        "shear_over_thermal": lambda m: rate / math.sqrt(m["theta"]),
    }
    if rot:
        meas.update(spin_over_vorticity=lambda m: m["omega"] / (-0.5 * rate), theta_rot=lambda m: m["theta_rot"],
                    theta_rot_over_theta=lambda m: m["theta_rot"] / m["theta"])
    out["measured"] = {k: _batched(f, s) for k, f in meas.items()}
    # g(σ⁺) from the pair distribution of the steady windows, error from their scatter in batches
    rdf = load_windows(folder.file(PAIR_DISTRIBUTION))
    wkeep = np.asarray(rdf["t_start"]) >= verdict.t_steady - 1e-9
    gw = np.asarray(rdf["g"])[wkeep]
    gs = [contact_value(rdf["r_edges"], b.mean(axis=0)) for b in np.array_split(gw, min(N_BATCHES, len(gw)))]
    out["measured"]["g_contact"] = (contact_value(rdf["r_edges"], gw.mean(axis=0)),
                                    float(np.std(gs, ddof=1) / math.sqrt(len(gs))) if len(gs) > 1 else float("nan"))
    # the closures at the measured ν and θ
    ratios = {}
    for name in closures:
        model = kinetic.get_closure(name, friction_params(theory["mu"]).get(name))
        c = kinetic.coefficients(nu, e, closure=model)  # at the box's ν: the same for every batch

        def against(m, c=c):
            th = m["theta"]
            p_c = float(c.p) * th
            eta_c = float(c.eta)
            chi_c = float(c.model.chi(c, th, 0.0, dux=rate))
            return p_c, eta_c, chi_c
        ratios[name] = {
            "p": _batched(lambda m: 0.5 * (m["Pk_xx"] + m["Pc_xx"] + m["Pk_yy"] + m["Pc_yy"]) / against(m)[0], s),
            "eta": _batched(lambda m: -2.0 * (m["Pk_xy"] + m["Pc_xy"]) / (math.sqrt(m["theta"]) * rate) / against(m)[1], s),
            "loss": _batched(lambda m: m["loss"] / against(m)[2], s),
            "g": tuple(float(x) / float(c.g) for x in out["measured"]["g_contact"]),
        }
    out["ratios"] = ratios
    prof = folder.profiles()
    out["uniformity"] = _uniformity(prof, prof.t_start >= verdict.t_steady - 1e-9, rate)
    if folder.snapshots() is not None:
        out["pairs"] = pair_summary(contact_pairs(folder, verdict.t_steady), out["measured"], ebar)
        about = contact_pairs(folder, verdict.t_steady, mean_shear=False)
        out["pairs"].update({f"{k}_about_shear": (float(getattr(about, k)[0]), float(getattr(about, k + "_err")[0]))
                             for k in ("R2", "R3")})
    return out


def pair_summary(cp, measured: dict, ebar: float) -> dict | None:
    """The pair statistics of :func:`contact_pairs` as (value, error) pairs, and the identity of docs/physics.md
    §8 for disks whose collisions are those of hard disks of normal restitution ``ebar``: g_eff = χR₂, χ the
    pre-collisional contact value (``g_contact_in``, twice the approaching pairs' contact value).  ``identity`` =
    g_eff/(χR₂) with g_eff from P^c_yy, ``identity_trace`` with g_eff from ½(P^c_xx + P^c_yy) (independent of the
    contacts' orientation), ``identity_all`` = g_eff/(g(σ⁺)R₂) with the contact value of all pairs, which the
    post-collisional pairs raise: ``all_over_in`` = g(σ⁺)/χ, (1 + 1/ē)/2 under molecular chaos
    (``all_over_in_chaos``).  ``measured``: the stress's :func:`analyse` means; errors combine the stress's batch
    errors and the pairs' in quadrature.  ``g_contact_rdf_over_pairs``: LAMMPS's g(σ⁺) of every sample over the
    pairs' of the snapshots, a check of the counting.  (:func:`analyse` adds ``R2_about_shear``, ``R3_about_shear``:
    the same pairs' speeds about the imposed shear, the channel's convention.)"""
    if cp is None:
        return None
    g, ge, gi, gie, R2, R2e, R3, R3e = (float(getattr(cp, a)[0]) for a in (
        "g_contact", "g_contact_err", "g_contact_in", "g_contact_in_err", "R2", "R2_err", "R3", "R3_err"))
    out = {"n_snapshots": len(cp.times), "t_first": float(cp.times[0]), "t_last": float(cp.times[-1]),
           "n_pairs": float(cp.n_pairs[0]), "g_contact": (g, ge), "g_contact_in": (gi, gie),
           "R2": (R2, R2e), "R3": (R3, R3e), "g_in_R2": (gi * R2, gi * R2 * math.hypot(gie / gi, R2e / R2)),
           "all_over_in": (g / gi, g / gi * math.hypot(ge / g, gie / gi)), "all_over_in_chaos": 0.5 * (1 + 1 / ebar)}
    for name, key, g0, g0e in (("identity", "g_eff", gi, gie), ("identity_trace", "g_eff_trace", gi, gie),
                               ("identity_all", "g_eff", g, ge)):
        ge_val, ge_err = measured[key]
        ratio = ge_val / (g0 * R2)
        out[name] = (ratio, abs(ratio) * math.sqrt((ge_err / ge_val) ** 2 + (g0e / g0) ** 2 + (R2e / R2) ** 2))
    grdf, grdf_err = measured["g_contact"]
    out["g_contact_rdf_over_pairs"] = (grdf / g, abs(grdf / g) * math.hypot(grdf_err / grdf, ge / g))
    return out


def contact_pairs(folder, t_steady: float, n_batches: int = N_BATCHES, mean_shear: bool = True):
    """The pair statistics at contact (docs/physics.md §8, "pairs at contact") of the snapshots of a Lees–Edwards
    run folder taken at t ≥ ``t_steady`` [2σ/U]: one :class:`~shearstudy.study.local.pairs.ContactPairs` slab, the
    whole box, each snapshot counted on the sheared images at its own tilt
    (:func:`~shearstudy.study.local.pairs.box_snapshot_sums`).  Errors from the scatter of ``n_batches``
    contiguous batches of snapshots (each batch's counts and sums added), as the stress's errors are from batches
    of samples, and never less than the counting and pair-to-pair scatter; None without snapshots.
    ``mean_shear = False``: R₂, R₃ of the velocities about the imposed shear (the channel's convention,
    :func:`~shearstudy.study.local.pairs.box_snapshot_sums`)."""
    from shearstudy.study.local import pairs as pairs_mod

    snap = folder.snapshots()
    if snap is None:
        return None
    scene = folder.scene()
    if "tilt" not in snap:
        raise InputError(f"{folder.path}: snapshots.npz holds no box tilt (made before Lees-Edwards snapshots stored "
                         "it); its pairs across the y boundary cannot be placed")
    t = np.asarray(snap["t"], float)
    keep = np.flatnonzero(t >= t_steady - 1e-9)
    if keep.size == 0:
        return None
    L, H, d = float(scene.length), float(scene.box.height), float(scene.particles.diameter)
    rate = float(scene.box.shear_rate)  # ∂_y u_x in U/(2σ), the unit of the snapshots' velocities per σ
    sums = [pairs_mod.box_snapshot_sums(snap["x"][k], snap["y"][k], snap["ux"][k], snap["uy"][k], L, H,
                                        float(snap["tilt"][k]), rate, diameter=d, mean_shear=mean_shear)
            for k in keep]
    nb = max(1, min(n_batches, len(sums)))
    batches = [pairs_mod.add_sums(list(b)) for b in np.array_split(np.array(sums, dtype=object), nb)]
    return pairs_mod.combine_sums(batches, seeds=(int(scene.time.seed),), times=tuple(t[keep]), slab=H, diameter=d)
