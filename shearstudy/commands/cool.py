"""``shearstudy cool [--scene SCENE.toml] --json``: homogeneous cooling against Haff's law with Eq. (23).

Runs the periodic cooling box of :mod:`shearstudy.dem.cooling` twice — frictionless
(μ = 0, e = measured ē) and with the scene's friction (e from Eq. (12) of the
measured ē) — and prints the measured cooling rate, the rate Eq. (23) predicts
exactly as printed, and their ratio, with standard errors over replicas.
The top-level keys are those of the scene's own friction; ``cases`` holds both.
"""

from __future__ import annotations

import json


def register(sub) -> None:
    from shearstudy.cli import area_fraction, c_int, positive_float, positive_int

    p = sub.add_parser("cool", help="homogeneous cooling in LAMMPS: measured Haff cooling rate vs Eq. (23)",
                       description="Homogeneous cooling in a periodic LAMMPS box with the scene's contact law, "
                                   "frictionless and with the scene's friction: the measured cooling rate against "
                                   "Eq. (23) as printed, with standard errors over replicas.")
    p.add_argument("--scene", help="scene TOML whose contact law and dt are used (default: embedded quick)")
    p.add_argument("--n", type=c_int, default=300, help="disks in the periodic box (default 300)")
    p.add_argument("--nu", type=area_fraction, default=0.15, help="area fraction, 0 < nu < 0.82 (default 0.15)")
    p.add_argument("--theta0", type=positive_float, default=16.0, help="initial temperature in U^2/8 (default 16)")
    p.add_argument("--replicas", type=positive_int, default=8, help="independent runs per case (default 8)")
    p.add_argument("--seed", type=c_int, default=1, help="first seed (replica i uses seed + i)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy.cli import load_scene
    from shearstudy.limits import INT_MAX
    from shearstudy.errors import InputError
    from shearstudy.study.cooling import cooling_check

    if args.seed + args.replicas - 1 > INT_MAX:  # LAMMPS takes seeds up to a C int
        raise InputError(f"--seed {args.seed} with --replicas {args.replicas}: seeds up to "
                         f"{args.seed + args.replicas - 1}, allowed range 1 <= seed <= {INT_MAX}")
    s = load_scene(args.scene)
    cases = []
    variants = [s.with_values({"contact.tangential": False})] if s.contact.tangential and s.contact.mu > 0 else []
    for sc in variants + [s]:
        out = cooling_check(sc, n=args.n, nu=args.nu, theta0=args.theta0, replicas=args.replicas, seed=args.seed)
        out.pop("runs")
        cases.append(out)
    result = dict(cases[-1])
    result["cases"] = cases
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    for c in cases:
        print(f"mu = {c['mu']:g}: e = {c['e']:.4f} (e_bar = {c['e_bar']:.4f}), N = {c['n']}, nu = {c['nu']:g}, "
              f"L = {c['box_length']:.3g}, {c['replicas']} replicas")
        print(f"  rate measured {c['rate_measured']:.4g} +- {c['rate_measured_err']:.2g}, Eq. (23) {c['rate_eq23']:.4g}, "
              f"ratio {c['ratio']:.3f} +- {c['ratio_err']:.3f}")
        print(f"  homogeneity: flow energy fraction {c['flow_fraction_start']:.3f} -> {c['flow_fraction_end']:.3f}, "
              f"cell-count variance/Poisson {c['count_variance_start']:.2f} -> {c['count_variance_end']:.2f}")
    return 0
