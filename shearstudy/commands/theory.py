"""``shearstudy theory``: kinetic-theory coefficients of a closure (Table I, Eq. 24) and the renormalised restitution (Eq. 12).

Also home of the ``--closure`` options that ``steady`` and ``hydro`` share (:func:`add_closure_options`,
:func:`closure_from_args`).
"""

from __future__ import annotations

import json


def area_fractions(text: str) -> list[float]:
    """The argparse type of ``--nu``: comma-separated area fractions, each 0 < nu < nu_c."""
    from shearstudy.cli import number
    from shearstudy.theory.kinetic import NU_C

    return number(0, NU_C, lo_open=True, hi_open=True, symbol="nu", many=True)(text)


def add_closure_options(parser) -> None:
    """``--closure NAME`` and its parameters ``--mu`` (measured-cooling) and ``--ekt-c`` (ekt)."""
    from shearstudy.cli import number, positive_float
    from shearstudy.theory.closure_names import CLOSURES, EKT_C

    parser.add_argument("--closure", choices=CLOSURES, default="paper", metavar="CLOSURE",
                        help="constitutive relations: " + ", ".join(CLOSURES) + " (default paper: Table I "
                             "and Eq. 23 as printed; see docs/closures.md)")
    parser.add_argument("--mu", type=number(0, 1, symbol="mu"), metavar="MU",
                        help="friction whose measured homogeneous-cooling ratio --closure measured-cooling uses, "
                             "or whose homogeneous-shear fits --closure dem-calibrated uses "
                             "(0 or 0.2, from the package calibration)")
    parser.add_argument("--ekt-c", type=positive_float, metavar="C",
                        help=f"correlation-length coefficient c of --closure ekt, > 0 (default {EKT_C:g})")


def closure_from_args(args):
    """The :class:`~shearstudy.theory.kinetic.Closure` the options of :func:`add_closure_options` ask for."""
    from shearstudy.errors import InputError
    from shearstudy.theory.closure_names import PARAMS
    from shearstudy.theory.kinetic import get_closure

    params = {}
    if args.mu is not None:
        takes_mu = [name for name, keys in PARAMS.items() if "mu" in keys]
        if args.closure not in takes_mu:
            raise InputError(f"--mu applies to --closure {' and '.join(takes_mu)} only")
        params["mu"] = args.mu
    if args.ekt_c is not None:
        if args.closure != "ekt":
            raise InputError("--ekt-c applies to --closure ekt only")
        params["c"] = args.ekt_c
    if args.closure == "measured-cooling" and "mu" not in params:
        raise InputError("--closure measured-cooling needs --mu MU, the friction of the measured cooling (0 or 0.2)")
    if args.closure == "dem-calibrated" and "mu" not in params:
        raise InputError("--closure dem-calibrated needs --mu MU, the friction of the contact law measured in "
                         "homogeneous shear (0 or 0.2)")
    return get_closure(args.closure, params or None)


def register(subparsers) -> None:
    from shearstudy.cli import number

    restitution = number(0, 1, lo_open=True, symbol="e")
    desc = ("Kinetic-theory coefficients of a 2D granular gas in the paper's units (Table I, Eq. 24, or another "
            "closure) and the renormalised restitution of Eq. (12).")
    parser = subparsers.add_parser("theory", help="kinetic-theory coefficients (Table I or another closure) and Eq. (12)",
                                   description=desc)
    sub = parser.add_subparsers(dest="theory_command", metavar="WHAT", required=True)

    coeffs = sub.add_parser("coeffs", help="g, p, xi, eta, kappa, lambda at given area fractions (dimensionless)",
                            description="The coefficients g, p, xi, eta, kappa, lambda of a closure at the given "
                                        "area fractions (paper units), and its loss prefactor relative to Eq. (23).")
    coeffs.add_argument("--e", type=restitution, required=True, metavar="E", help="restitution coefficient, 0 < e <= 1")
    coeffs.add_argument("--nu", type=area_fractions, required=True, metavar="NU[,NU...]",
                        help="comma-separated area fractions, each 0 < nu < 0.82")
    add_closure_options(coeffs)
    coeffs.add_argument("--json", action="store_true",
                        help="print JSON (lists keyed nu, g, p, xi, eta, kappa, lambda; plus closure and chi_factor, "
                             "the loss prefactor relative to Eq. (23) as printed)")
    coeffs.set_defaults(func=run_coeffs)

    renorm = sub.add_parser("renorm", help="renormalised restitution e = ebar - mu + 2 mu^2 (1 + ebar), Eq. (12)",
                            description="The restitution the kinetic theory uses for frictional disks, Eq. (12): "
                                        "e = ebar - mu + 2 mu^2 (1 + ebar).")
    renorm.add_argument("--ebar", type=number(0, 1, lo_open=True, symbol="ebar"), required=True, metavar="EBAR",
                        help="normal restitution of the DEM contact law, 0 < ebar <= 1")
    renorm.add_argument("--mu", type=number(0, 1, symbol="mu"), required=True, metavar="MU",
                        help="Coulomb friction coefficient, 0 <= mu <= 1 (the scene's contact.mu range)")
    renorm.add_argument("--json", action="store_true", help="print JSON (keys ebar, mu, e)")
    renorm.set_defaults(func=run_renorm)


def run_coeffs(args) -> int:
    import numpy as np

    from shearstudy.theory.kinetic import coefficients

    closure = closure_from_args(args)
    table = coefficients(args.nu, args.e, closure).as_dict()
    names = ("nu", "g", "p", "xi", "eta", "kappa", "lambda")
    if args.json:
        out = {k: [float(v) for v in table[k]] for k in names}
        chi = np.asarray(table["chi_factor"], float)  # dem-calibrated: one per ν
        out.update(closure=table["closure"], chi_factor=float(chi) if chi.ndim == 0 else chi.tolist())
        if closure.params:
            out["closure_params"] = closure.params
        print(json.dumps(out))
        return 0
    head = "Jenkins-Richman coefficients (Table I, kappa prefactor sqrt(2 pi))" if closure.name == "paper" else \
        f"coefficients of closure {closure.describe()}"
    chi = np.asarray(table["chi_factor"], float)
    print(f"{head}, e = {args.e:g}; loss prefactor " + (f"{float(chi):.6g}" if chi.ndim == 0 else
                                                        "(per nu) " + " ".join(f"{x:.6g}" for x in chi))
          + " x Eq. (23)")
    print("".join(f"{k:>14}" for k in names))
    for row in zip(*(table[k] for k in names)):
        print("".join(f"{v:14.6g}" for v in row))
    return 0


def run_renorm(args) -> int:
    from shearstudy.contact import renormalised_e
    from shearstudy.errors import InputError

    e = renormalised_e(args.ebar, args.mu)
    if not 0 < e <= 1:
        raise InputError(f"--ebar {args.ebar:g} with --mu {args.mu:g} gives e = {e:g} by Eq. (12), outside the allowed "
                         "range 0 < e <= 1 of a restitution coefficient")
    if args.json:
        print(json.dumps({"ebar": args.ebar, "mu": args.mu, "e": e}))
    else:
        print(f"e = {e:.6g}  (ebar = {args.ebar:g}, mu = {args.mu:g}, Eq. 12)")
    return 0
