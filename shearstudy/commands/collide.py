"""``shearstudy collide [--scene SCENE.toml] [--angles 0:85:5] [--pair wall] --json``: contact-law calibration.

Binary collisions in LAMMPS with the scene's contact law and δt:
measured ē (particle–particle and particle–wall), Walton's β(γ), the spin
and the contact duration, with their theory values (``shearstudy.dem.collide``).
"""

from __future__ import annotations

import json
import math
from argparse import ArgumentTypeError


def parse_angles(text: str, phases: int = 1) -> list[float]:
    """'0:85:5' (start:stop:step, stop included) or '0,10,45' -> angles in degrees; with ``phases``
    collisions per angle, at most :data:`~shearstudy.dem.collide.MAX_COLLISIONS` collisions in all."""
    from shearstudy.dem.collide import MAX_COLLISIONS
    from shearstudy.errors import InputError

    try:
        if ":" in text:
            lo, hi, step = (float(v) for v in text.split(":"))
            if not (step > 0 and 0 <= lo < 90 and 0 <= hi < 90):  # NaN fails too
                raise ValueError
            count = int(math.floor((hi - lo) / step + 1e-9)) + 1
            angles = [lo + i * step for i in range(min(count, MAX_COLLISIONS + 1))]
        else:
            angles = [float(v) for v in text.split(",") if v.strip()]
            count = len(angles)
    except (ValueError, OverflowError):
        raise InputError(f"--angles {text!r}: give start:stop:step (e.g. 0:85:5) or a list 0,10,45, with "
                         "0 <= angle < 90") from None
    if not angles or not all(0 <= a < 90 for a in angles):
        raise InputError(f"--angles {text!r}: give incidence angles in degrees with 0 <= angle < 90")
    if count * phases > MAX_COLLISIONS:
        raise InputError(f"--angles {text!r} with --phases {phases}: {count:.4g} x {phases} collisions, at most "
                         f"{MAX_COLLISIONS} (fewer angles or phases)")
    return angles


def register(sub) -> None:
    from shearstudy.cli import positive_float, positive_int

    p = sub.add_parser("collide", help="binary collisions in LAMMPS: measured restitution e, beta(gamma), "
                                       "spin and contact time beside theory",
                       description="Contact-law calibration: binary disk-disk (or disk-wall-disk) collisions in "
                                   "LAMMPS with the scene's contact law and time step; prints the measured normal "
                                   "restitution, Walton's beta(gamma), the spin and the contact duration beside "
                                   "their theory values (Fig. 11).")
    p.add_argument("--scene", help="scene TOML whose contact law and dt are used (default: embedded quick)")
    p.add_argument("--angles", default="0:85:5", help="incidence angles in degrees, start:stop:step or a list")
    p.add_argument("--pair", choices=("disk", "wall"), default="disk",
                   help="beta(gamma) for two disks or a disk against a wall disk (e for both is always given)")
    p.add_argument("--speed", type=positive_float, default=1.0, help="relative speed in U (default 1)")
    p.add_argument("--phases", type=positive_int, default=8,
                   help="collisions per angle at spread step phases (default 8)")
    p.add_argument("--dt", type=positive_float, help="time step in 2sigma/U (default: the scene's)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy.cli import load_scene, number_in
    from shearstudy.errors import InputError
    from shearstudy.dem.collide import calibration, max_speed, min_dt

    angles = parse_angles(args.angles, args.phases)
    s = load_scene(args.scene)
    # the ranges that depend on the scene, in the options' units (U, 2σ/U)
    for opt, value, lo, hi in (("--speed", args.speed, 0.0, max_speed(s) / s.walls.U),
                               ("--dt", args.dt, min_dt(s) / s.time_unit, None)):
        if value is not None:
            try:
                number_in(value, lo, hi, lo_open=lo == 0.0, symbol=opt.lstrip("-"))
            except ArgumentTypeError as exc:
                raise InputError(f"{opt}: {exc} (for the contact law and monitor.max_overlap of scene {s.name!r})") from None
    dt = None if args.dt is None else args.dt * s.time_unit
    out = calibration(s, angles, pair="pp" if args.pair == "disk" else "pw",
                      speed=args.speed * s.walls.U, n_phase=args.phases, dt=dt)
    if args.json:
        print(json.dumps(out, indent=1, allow_nan=True))
        return 0
    print(f"scene {out['scene']}: dt = {out['dt']:g} (2sigma/U), {out['steps_per_contact']:.1f} steps per contact, "
          f"eta_n = {out['eta_n']:.6g} ({out['calibrate']})")
    print(f"  e_pp = {out['e_pp']:.5f} +- {out['e_pp_err']:.1g}   theory {out['e_pp_theory']:.5f}   "
          f"(paper {out['paper']['e']})")
    print(f"  e_pw = {out['e_pw']:.5f} +- {out['e_pw_err']:.1g}   theory {out['e_pw_theory']:.5f}")
    print(f"  t_contact = {out['t_contact']:.5g}   theory {out['t_contact_theory']:.5g} (2sigma/U)")
    print(f"  Eq. (12) e from measured e_pp: {out['e_renormalised']:.4f}")
    if "beta0_theory" in out:
        print(f"  spin ratio {out['spin_ratio']:.4f} (1: disc inertia), A = {out['A_measured']:.4f} "
              f"(theory {out['A_theory']:g})")
        print(f"  beta0 theory {out['beta0_theory']:.4f}, cot gamma_c theory {out['cot_gamma_c_theory']:.4f}")
        if "beta0_measured" in out:
            print(f"  beta0 measured {out['beta0_measured']:.4f} (at {out['beta0_measured_at_deg']:g} deg), "
                  f"sliding slope {out['sliding_slope']:.4f} (theory {out['sliding_slope_theory']:.4f}), "
                  f"cot gamma_c measured {out['cot_gamma_c_measured']:.4f}")
    print("  gamma   beta measured   Walton Eq. (7)")
    for r in out["beta"]:
        if r["measured"] is not None:
            print(f"  {r['gamma_deg']:5.1f}   {r['measured']:+.4f}        {r['theory']:+.4f}")
    return 0
