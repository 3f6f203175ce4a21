"""Binary collisions in LAMMPS: the restitution the contact law really produces.

Two disks (``pair="pp"``), or one disk against a wall disk (``pair="pw"``),
meet at relative speed ``speed`` and incidence angle γ (between the relative
velocity and the line of centres, paper Sec. II A).  Many collisions — one
per (angle, phase) — run side by side in one LAMMPS instance, far enough
apart never to meet, with the pair lines of the shear decks
(:func:`shearstudy.dem.deck.pair_lines`) and their integrators (``nve/sphere
disc`` with friction, ``nve`` without; wall disks of the mobile mass moved by
``fix move``).

Measured per collision (the paper's definitions, Eqs. 2, 7):

* ē = −g_n'/g_n, β = −c_t'/c_t, with c the contact-point relative velocity of
  Eq. (2); the "before" values use the line of centres at the instant the
  disks touch, the "after" values the line at the instant they part (both
  found from the straight free flights, so a central force keeps c_t
  exactly: β = −1 without friction);
* the spin: ``spin_ratio`` = I_disc Δω / (∫ torque dt) with I_disc = mσ²/8
  (1 if LAMMPS integrates the disc inertia, 1.25 for its sphere default) and
  ``A_measured`` = Δc_t/Δg_t (Walton's A = 1 + mσ²/(4I) = 3 for two disks);
* the contact duration from the number of steps with overlap;
* the energy bookkeeping: kinetic (translational + disc rotational) loss
  against the work of the normal dashpot and of the tangential force.

The theory these are held against (closed-form ē and t_c, the exact velocity-
Verlet map, β₀ of Appendix (A2)–(A4) with A restored, Walton's β(γ)) is in
:mod:`shearstudy.contact`.  Units: everything here is in LAMMPS units (σ = m =
U₀ = 1); times divided by ``scene.time_unit`` give the paper's 2σ/U.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from shearstudy import paper
from shearstudy.contact import PAIRS, beta_walton, check_pair, cot_gamma_c, renormalised_e
from shearstudy.dem.deck import MOBILE, WALL, lammps_contact, pair_lines
from shearstudy.dem.engine import new_lammps
from shearstudy.errors import InputError
from shearstudy.scene import Scene


# ---------------------------------------------------------------------------
# LAMMPS runs
# ---------------------------------------------------------------------------
#: collisions in one LAMMPS instance (angles × phases), and time steps per contact: more is a typo, not a plan
MAX_COLLISIONS = 10_000
MAX_STEPS_PER_CONTACT = 10_000


def max_speed(scene: Scene) -> float:
    """The largest relative speed (LAMMPS units) whose head-on overlap, at most speed/√(2k_n) for the linear
    spring, stays within ``monitor.max_overlap``: faster disks pass through each other."""
    return scene.monitor.max_overlap * math.sqrt(2 * scene.contact.kn)


def min_dt(scene: Scene) -> float:
    """The smallest time step (LAMMPS units): :data:`MAX_STEPS_PER_CONTACT` steps per particle-particle contact."""
    return scene.contact_time / MAX_STEPS_PER_CONTACT


@dataclass(frozen=True)
class Collision:
    """One measured collision (velocities in LAMMPS units, angles in degrees)."""

    gamma_deg: float
    phase: float
    e: float  # −g_n'/g_n
    beta: float  # −c_t'/c_t (nan head-on)
    spin_ratio: float  # I_disc Δω_a / ∫τ_a dt (nan if no torque)
    A_measured: float  # Δc_t / Δg_t (nan if no tangential change)
    omega_a: float  # spin of the mobile disk after the collision
    omega_b: float
    n_contact: int  # steps with overlap
    t_contact: float  # n_contact · δt, LAMMPS time units
    ke_loss: float  # translational + disc rotational kinetic energy lost
    work_dashpot: float  # Σ m_eff γ_n v_n g_n δt (v_n: the half-step rate LAMMPS damps with)
    work_tangential: float  # −Σ F_t·c_t δt: tangential dashpot, friction and the spring energy left at parting
    work_elastic: float  # Σ K_n δ g_n δt over the contact: zero up to the integration error


def _layout(gammas_deg, phases, speed: float, sep: float, dt: float, pair: str, n0: int, spacing: float):
    """Initial positions and velocities of every collision; contact at t* = (n0 − phase)δt."""
    rows = []
    k = 0
    side = max(1, math.ceil(math.sqrt(len(gammas_deg) * len(phases))))
    for gam in gammas_deg:
        for ph in phases:
            X = np.array([(k % side) * spacing, (k // side) * spacing])
            g = math.radians(gam)
            n_c = np.array([math.cos(g), math.sin(g)])  # from partner b to mobile a at contact
            gvec = np.array([-speed, 0.0])  # relative velocity v_a − v_b
            r0 = sep * n_c - gvec * (n0 - ph) * dt  # a − b at t = 0
            if pair == "pp":
                xa, xb, va, vb = X + r0 / 2, X - r0 / 2, gvec / 2, -gvec / 2
            else:
                xa, xb, va, vb = X + r0, X, gvec, np.zeros(2)
            rows.append(dict(gamma=gam, phase=ph, xa=xa, xb=xb, va=va, vb=vb))
            k += 1
    return rows, side


def collision_setup(scene: Scene, layout: list[dict], side: int, spacing: float, pair: str, dt: float) -> str:
    """LAMMPS commands for the collisions of ``layout``: the shear decks' contact law and integrators."""
    p, law = scene.particles, lammps_contact(scene)
    lo, hi = -spacing, side * spacing
    rows = ["units lj", "dimension 2", "atom_style sphere", "atom_modify map array sort 0 0.0",
            "boundary f f p", "comm_modify vel yes",
            f"region box block {lo:.10g} {hi:.10g} {lo:.10g} {hi:.10g} -0.5 0.5 units box",
            "create_box 2 box"]
    for c in layout:
        rows.append(f"create_atoms {MOBILE} single {c['xa'][0]:.17g} {c['xa'][1]:.17g} 0 units box")
        rows.append(f"create_atoms {MOBILE if pair == 'pp' else WALL} single "
                    f"{c['xb'][0]:.17g} {c['xb'][1]:.17g} 0 units box")
    wd = p.diameter if pair == "pp" else scene.walls.diameter
    rows += [f"set type {MOBILE} diameter {p.diameter:.10g}", f"set type {MOBILE} mass {p.mass:.10g}",
             f"set type {WALL} diameter {wd:.10g}", f"set type {WALL} mass {p.mass:.10g}",
             f"group mobile type {MOBILE}", f"group wall type {WALL}",
             *pair_lines(law),
             "neighbor 0.2 bin", "neigh_modify delay 0 every 1 check yes",
             f"timestep {dt:.17g}"]
    for i, c in enumerate(layout):
        for j, v in ((2 * i + 1, c["va"]), (2 * i + 2, c["vb"])):
            rows.append(f"set atom {j} vx {v[0]:.17g} vy {v[1]:.17g}")
    if scene.contact.tangential:
        rows.append("fix integrate mobile nve/sphere disc")
    else:
        rows.append("fix integrate mobile nve")
    if pair == "pw":
        rows.append("fix wallmove wall move linear 0 0 0   # as the shear decks: moved, not integrated")
    rows.append("fix 2d all enforce2d")
    return "\n".join(rows)


def _sample(lmp, n_atoms: int) -> dict:
    """Per-atom x, v, omega_z, f, torque_z of the local atoms, ordered by ID."""
    nl = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:nl]).astype(int)
    order = np.argsort(ids)
    get = lambda name: np.array(lmp.numpy.extract_atom(name)[:nl])[order]  # noqa: E731
    x, v, f, om, tq = get("x"), get("v"), get("f"), get("omega"), get("torque")
    return dict(x=x[:, :2], v=v[:, :2], f=f[:, :2], om=om[:, 2], tq=tq[:, 2])


def collide(scene: Scene, gammas_deg=(0.0,), pair: str = "pp", speed: float = 1.0, n_phase: int = 1,
            dt: float | None = None) -> list[Collision]:
    """Run one collision per (angle, phase) in one LAMMPS instance and measure each.

    ``n_phase`` collisions per angle have their first overlapping step at
    phases (j + ½)/n_phase of a time step; ``dt`` overrides the scene's δt
    (LAMMPS units).  ``speed`` is the relative speed |v_a − v_b| (LAMMPS units).
    """
    check_pair(pair)
    gammas = [float(g) for g in np.atleast_1d(gammas_deg)]
    if any(not 0 <= g < 90 for g in gammas):
        raise InputError(f"incidence angles must lie in [0, 90) degrees, got {gammas}")
    if not 0 < speed <= max_speed(scene):
        raise InputError(f"speed = {speed!r} is outside the allowed range (0, {max_speed(scene):.6g}] (LAMMPS units; "
                         "the head-on overlap speed/sqrt(2 k_n) must stay within monitor.max_overlap)")
    if not (isinstance(n_phase, int) and 1 <= n_phase and n_phase * len(gammas) <= MAX_COLLISIONS):
        raise InputError(f"n_phase = {n_phase!r}: must be a whole number >= 1 with n_phase x angles <= {MAX_COLLISIONS}")
    dt = scene.dt_lammps if dt is None else float(dt)
    if not min_dt(scene) <= dt < math.inf:
        raise InputError(f"dt = {dt!r} is outside the allowed range [{min_dt(scene):.6g}, inf) (LAMMPS units; at most "
                         f"{MAX_STEPS_PER_CONTACT} steps per contact)")
    pm = scene.contact_law.masses(pair)
    law = lammps_contact(scene)
    sep = pm.r_a + pm.r_b
    phases = [(j + 0.5) / n_phase for j in range(n_phase)]
    n0 = 3
    tc = scene.contact_law.contact_time(pair)
    n_run = n0 + int(1.3 * tc / dt) + 4
    spacing = sep + 2.0 + 2 * speed * n_run * dt
    layout, side = _layout(gammas, phases, speed, sep, dt, pair, n0, spacing)
    n_atoms = 2 * len(layout)
    lmp = new_lammps()
    try:
        lmp.commands_string(collision_setup(scene, layout, side, spacing, pair, dt))
        lmp.command("run 0 post no")
        frames = [_sample(lmp, n_atoms)]
        for _ in range(n_run):
            lmp.command("run 1 pre no post no")
            frames.append(_sample(lmp, n_atoms))
    finally:
        lmp.close()
    st = {k: np.stack([fr[k] for fr in frames]) for k in frames[0]}  # (steps+1, atoms, ...)
    return [_measure(st, 2 * i, 2 * i + 1, c, scene, pm, law, dt, pair) for i, c in enumerate(layout)]


def _touch_normal(r0: np.ndarray, g: np.ndarray, sep: float, sign: float) -> np.ndarray:
    """Unit line of centres where the straight flight r0 + g t has |r| = sep (sign −1: earlier root)."""
    a, b, c = g @ g, 2 * r0 @ g, r0 @ r0 - sep * sep
    t = (-b + sign * math.sqrt(max(b * b - 4 * a * c, 0.0))) / (2 * a)
    r = r0 + g * t
    return r / np.linalg.norm(r)


def _measure(st, ia, ib, c, scene, pm, law, dt, pair) -> Collision:
    m, inertia = scene.particles.mass, scene.particles.mass * scene.particles.diameter**2 / 8
    x, v, f, om, tq = st["x"], st["v"], st["f"], st["om"], st["tq"]
    r = x[:, ia] - x[:, ib]
    dist = np.linalg.norm(r, axis=1)
    sep = pm.r_a + pm.r_b
    overlap = dist < sep
    n_contact = int(overlap.sum())
    if n_contact == 0 or overlap[-1]:
        raise InputError("a collision did not start or did not end within the run (check speed and angle)")
    g0, g1 = v[0, ia] - v[0, ib], v[-1, ia] - v[-1, ib]
    n_in = _touch_normal(r[0], g0, sep, -1.0)
    n_out = _touch_normal(r[-1], g1, sep, +1.0)  # flight back in time from the end: the later root of −g

    def ct(g, n, oma, omb):
        t = np.array([-n[1], n[0]])
        return g @ t - (pm.r_a * oma + pm.r_b * omb)

    ob0 = om[0, ib] if pair == "pp" else 0.0
    ob1 = om[-1, ib] if pair == "pp" else 0.0
    gn0, gn1 = g0 @ n_in, g1 @ n_out
    ct0, ct1 = ct(g0, n_in, om[0, ia], ob0), ct(g1, n_out, om[-1, ia], ob1)
    e = -gn1 / gn0
    beta = -ct1 / ct0 if abs(ct0) > 1e-12 * abs(gn0) else float("nan")
    t_in, t_out = np.array([-n_in[1], n_in[0]]), np.array([-n_out[1], n_out[0]])
    dgt = g1 @ t_out - g0 @ t_in
    dct = ct1 - ct0
    A_meas = dct / dgt if abs(dgt) > 1e-9 * abs(gn0) else float("nan")
    torque_imp = dt * tq[:, ia].sum()
    d_om = om[-1, ia] - om[0, ia]
    spin_ratio = inertia * d_om / torque_imp if abs(torque_imp) > 1e-12 else float("nan")

    def ke(k):
        out = 0.5 * m * (v[k, ia] @ v[k, ia]) + 0.5 * inertia * om[k, ia] ** 2
        if pair == "pp":
            out += 0.5 * m * (v[k, ib] @ v[k, ib]) + 0.5 * inertia * om[k, ib] ** 2
        return out

    # Velocity Verlet changes the kinetic energy over step k by exactly F_k·v_k δt with the
    # full-step v_k (the mean of the two half-step velocities around the force evaluation),
    # so ke_loss = work_dashpot + work_tangential − work_elastic to round-off; the dashpot
    # force uses the half-step velocity v_k − F_k δt/(2m) LAMMPS computed it from.
    wd = wt = we = 0.0
    for k in np.flatnonzero(overlap):
        n = r[k] / dist[k]
        t = np.array([-n[1], n[0]])
        fa = f[k, ia]
        g = v[k, ia] - v[k, ib]
        gh = g - 0.5 * dt * fa * (1 / m + (1 / m if pair == "pp" else 0.0))
        we += law.Kn * (sep - dist[k]) * (g @ n) * dt
        wd += pm.m_eff * law.gamma_n * (gh @ n) * (g @ n) * dt
        spin_power = tq[k, ia] * om[k, ia] + (tq[k, ib] * om[k, ib] if pair == "pp" else 0.0)
        wt -= ((fa @ t) * (g @ t) + spin_power) * dt
    return Collision(gamma_deg=c["gamma"], phase=c["phase"], e=float(e), beta=float(beta),
                     spin_ratio=float(spin_ratio), A_measured=float(A_meas), omega_a=float(om[-1, ia]),
                     omega_b=float(ob1), n_contact=n_contact, t_contact=n_contact * dt,
                     ke_loss=float(ke(0) - ke(-1)), work_dashpot=float(wd), work_tangential=float(wt),
                     work_elastic=float(we))


def collisions_table(results: list[Collision]) -> list[dict]:
    return [asdict(r) for r in results]


# ---------------------------------------------------------------------------
# calibration summary (what `shearstudy collide` prints and analysis/calibration plots)
# ---------------------------------------------------------------------------
#: the paper's stated values (Sec. II A, Appendix), printed beside the measured ones
PAPER = {"e": paper.E_BAR, "beta0": paper.BETA0, "cot_gamma_c": paper.COT_GAMMA_C}

#: the sliding-line fit uses the angles with measured β below this (well above γ_c: no partial slip)
SLIDING_BELOW = 0.0


def _mean_sem(values) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else 0.0


def calibration(scene: Scene, gammas_deg=tuple(range(0, 90, 5)), pair: str = "pp", speed: float = 1.0,
                n_phase: int = 8, dt: float | None = None) -> dict:
    """Measured ē (pp and pw), β(γ), spin and contact time beside their theory values (JSON-ready).

    Times are in the paper's 2σ/U; ``dt`` (LAMMPS units) overrides the scene's δt.
    β₀ measured is β at the smallest positive angle; the sliding slope is fitted to
    β = −1 + s cot γ over the angles where β < SLIDING_BELOW (fully sliding), and
    cot γ_c measured = (1 + β₀)/s.
    """
    law = scene.contact_law
    dt = scene.dt_lammps if dt is None else float(dt)
    tu = scene.time_unit
    mu = scene.contact.mu if scene.contact.tangential else 0.0
    out: dict = {"scene": scene.name, "pair": pair, "speed": speed, "n_phase": n_phase, "dt": dt / tu,
                 "eta_n": scene.eta_n, "calibrate": scene.contact.calibrate if scene.contact.target_e else "literal"}
    head = {}
    for kind in PAIRS:
        res = collide(scene, [0.0], pair=kind, speed=speed, n_phase=n_phase, dt=dt)
        e, e_err = _mean_sem([r.e for r in res])
        tc, _ = _mean_sem([r.t_contact for r in res])
        head[kind] = res
        out[f"e_{kind}"], out[f"e_{kind}_err"] = e, e_err
        out[f"e_{kind}_theory"] = law.e_closed_form(kind)
        out[f"e_{kind}_verlet"] = law.e_verlet_mean(dt, kind)
        out[f"t_contact_{kind}"] = tc / tu
        out[f"t_contact_{kind}_theory"] = law.contact_time(kind) / tu
    out["t_contact"], out["t_contact_theory"] = out[f"t_contact_{pair}"], out[f"t_contact_{pair}_theory"]
    out["steps_per_contact"] = law.contact_time(pair) / dt
    ebar = out[f"e_{pair}"]
    out["e_renormalised"] = renormalised_e(out["e_pp"], mu)  # Eq. (12) from the measured ē
    pm = scene.contact_law.masses(pair)
    out["A_theory"] = pm.A
    oblique = [g for g in gammas_deg if g > 0]
    res = collide(scene, oblique, pair=pair, speed=speed, n_phase=n_phase, dt=dt) if oblique else []
    out["spin_ratio"] = _mean_sem([r.spin_ratio for r in res])[0] if res and mu > 0 else float("nan")
    out["A_measured"] = _mean_sem([r.A_measured for r in res])[0] if res and mu > 0 else float("nan")
    out["max_spin"] = max((abs(r.omega_a) for r in res), default=0.0)
    if mu > 0:
        b0 = law.beta0(pair)
        out["beta0_theory"] = b0
        out["cot_gamma_c_theory"] = cot_gamma_c(b0, out[f"e_{pair}_theory"], mu, pm.A)
    rows = []
    for g in gammas_deg:
        if g == 0:
            rows.append({"gamma_deg": 0.0, "measured": None, "measured_err": None, "theory": None})
            continue
        b, b_err = _mean_sem([r.beta for r in res if r.gamma_deg == g])
        theory = (float(beta_walton(g, out[f"e_{pair}_theory"], out["beta0_theory"], mu, pm.A))
                  if mu > 0 else -1.0)
        rows.append({"gamma_deg": float(g), "cot_gamma": 1 / math.tan(math.radians(g)),
                     "measured": b, "measured_err": b_err, "theory": theory})
    out["beta"] = rows
    if mu > 0 and len(oblique) >= 3:
        b0m = rows[[r["gamma_deg"] for r in rows].index(min(oblique))]["measured"]
        slide = [r for r in rows if r["measured"] is not None and r["measured"] < SLIDING_BELOW]
        if len(slide) >= 2:
            cot = np.array([r["cot_gamma"] for r in slide])
            y = np.array([r["measured"] for r in slide]) + 1.0
            s = float(cot @ y / (cot @ cot))  # least squares through β = −1 at cot γ = 0
            out["sliding_slope"], out["sliding_slope_theory"] = s, mu * (1 + ebar) * pm.A
            out["beta0_measured"], out["beta0_measured_at_deg"] = b0m, float(min(oblique))
            out["cot_gamma_c_measured"] = (1 + b0m) / s
    out["paper"] = PAPER
    return out
