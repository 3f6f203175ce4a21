"""``shearstudy steady``: the steady state of Sec. V for given stresses, with Johnson–Jackson walls, or fitted to DEM.

Three modes (paper units: y in σ, u in U/2, θ in U²/8, stresses in ρ_pU²/4):

* ``--tau T --p P``: the quadrature (53)–(54) with the given stresses;
* ``--phi F --Phi G``: the boundary-value problem with Johnson–Jackson walls, p and τ solved for;
* ``--fit RUN_DIR``: fit ε, p, τ to a measured profile (a run folder or a profile file; ν̄ and Δ from the data,
  e from the run folder unless ``--e`` is given).

Every mode takes ``--closure`` (docs/closures.md).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from shearstudy.commands.theory import add_closure_options, closure_from_args

STATE_KEYS = ("nu0", "nu_wall", "theta0", "theta_wall", "ux_wall", "p", "tau", "eps", "centre", "method", "closure")


def register(subparsers) -> None:
    from shearstudy.cli import area_fraction, number, positive_float

    parser = subparsers.add_parser(
        "steady", help="steady plane-shear profile (Sec. V): given stresses, JJ walls, or a fit",
        description="The steady plane-shear state of Sec. V (paper units): from given stresses (--tau, --p), with "
                    "Johnson-Jackson walls that fix the stresses (--phi, --Phi), or fitted to a measured profile "
                    "(--fit RUN_DIR).")
    parser.add_argument("--e", type=number(0, 1, lo_open=True, symbol="e"), metavar="E",
                        help="restitution coefficient, 0 < e <= 1 (required except with --fit, where the run "
                             "folder's theory restitution is the default)")
    parser.add_argument("--nubar", type=area_fraction, metavar="NUBAR", help="mean area fraction, 0 < nubar < 0.82")
    parser.add_argument("--height", type=positive_float, metavar="DELTA", help="channel width Delta (units sigma), > 0")
    parser.add_argument("--tau", type=number(), metavar="TAU",
                        help="shear stress P_xy (units rho_p U^2/4; negative for u_w = +1 on top)")
    parser.add_argument("--p", type=positive_float, metavar="P", help="normal stress P_yy > 0 (units rho_p U^2/4)")
    parser.add_argument("--phi", type=positive_float, metavar="ROUGHNESS",
                        help="Johnson-Jackson wall roughness phi > 0 (solve for p and tau; paper: 0.20)")
    parser.add_argument("--Phi", type=number(0), metavar="HARDNESS",
                        help="Johnson-Jackson wall hardness Phi >= 0 (paper: 0.24)")
    parser.add_argument("--fit", metavar="RUN_DIR",
                        help="fit eps, p, tau to the profiles of this DEM run folder (or a profile .npz)")
    parser.add_argument("--window", type=number(whole=True), default=-1, metavar="K",
                        help="profile window to fit, an index (default -1: the last)")
    parser.add_argument("--measured-tau", type=number(), metavar="TAU_WALL",
                        help="measured wall shear stress for --fit (its sign is checked against the fitted tau; "
                             "default: from the run folder's wall forces over the fitted window)")
    parser.add_argument("--centre", choices=("auto", "max", "min"), default="auto",
                        help="density maximum (cluster) or minimum (wall-dense) at y = 0 (default: auto)")
    parser.add_argument("--no-lambda", action="store_true", help="drop lambda (the reduced model's steady state)")
    parser.add_argument("--cooling", type=positive_float, default=1.0, metavar="FACTOR",
                        help="extra prefactor of the loss rate chi, > 0 (default 1: the closure's own)")
    add_closure_options(parser)
    parser.add_argument("--save", metavar="FILE", help="also write the profile as slab averages (shearstudy .npz)")
    parser.add_argument("--bin", type=positive_float, default=1.0, metavar="H",
                        help="slab width for --save (units sigma, default 1)")
    parser.add_argument("--json", action="store_true", help="print JSON (missing numbers are null, with a reason)")
    parser.set_defaults(func=run)


def _mode(args) -> str:
    from shearstudy.errors import InputError

    modes = [name for name, given in (("stresses", args.tau is not None or args.p is not None),
                                      ("jj", args.phi is not None or args.Phi is not None),
                                      ("fit", args.fit is not None)) if given]
    if len(modes) != 1:
        raise InputError("give exactly one of: --tau and --p; --phi and --Phi; --fit RUN_DIR")
    mode = modes[0]
    pairs = {"stresses": ("tau", "p"), "jj": ("phi", "Phi"), "fit": ()}[mode]
    missing = [f"--{k}" for k in pairs if getattr(args, k) is None]
    if mode != "fit":
        missing += [f"--{k}" for k in ("e", "nubar", "height") if getattr(args, k) is None]
    if missing:
        raise InputError(f"missing {', '.join(missing)}")
    if mode != "fit" and args.measured_tau is not None:
        raise InputError("--measured-tau applies to --fit only")
    return mode


def _fit_source(args):
    """(profiles, e, measured τ or None, where e came from) for ``--fit``."""
    from shearstudy.errors import InputError
    from shearstudy.profiles import Profiles
    from shearstudy.runfolder import RunFolder

    path = Path(args.fit)
    if not path.exists():
        raise InputError(f"--fit {path}: no such run folder or profile file")
    folder = RunFolder(path) if path.is_dir() else None
    if folder is not None and folder.profiles_file.exists():
        prof = folder.profiles()
    elif folder is not None:
        raise InputError(f"--fit {path}: the folder has no profiles.npz (not a DEM run folder, or no window closed yet)")
    else:
        prof = Profiles.load(path)
    e, e_from = args.e, "--e"
    if e is None:
        if folder is None:
            e = prof.meta.get("e_theory")
            e_from = "the profile file's e_theory"
        else:
            e = folder.theory().get("e")
            e_from = "the run folder (closed-form ebar, Eq. 12 with friction)"
        if e is None:
            raise InputError(f"--fit {path}: no restitution recorded there; give it with --e")
    tau = args.measured_tau
    if tau is None and folder is not None:
        tau = _measured_tau(folder, prof, args.window)
    return prof, e, tau, e_from


def _measured_tau(folder, prof, window):
    """Mean wall shear stress over the fitted window from the run's wall forces (sign only matters), or None.

    τ_top = π fx_top/(L U²) and τ_bot = −π fx_bot/(L U²) (shearstudy.study.measurements), so the sign of
    τ is that of fx_top − fx_bot.
    """
    import numpy as np

    try:
        ts = folder.timeseries()
    except Exception:  # no time series: nothing measured to compare with
        return None
    if not {"t", "fx_top", "fx_bot"} <= set(ts):
        return None
    i = int(window) % prof.n_windows
    k = (ts["t"] >= prof.t_start[i]) & (ts["t"] <= prof.t_end[i])
    if not k.any():
        return None
    diff = float(np.nanmean(ts["fx_top"][k] - ts["fx_bot"][k]))
    return diff if math.isfinite(diff) and diff != 0.0 else None


def run(args) -> int:
    from shearstudy.theory import steady

    mode = _mode(args)
    closure = closure_from_args(args)
    lam = not args.no_lambda
    fit = None
    e_from = None
    if mode == "stresses":
        state = steady.solve_steady(args.e, args.tau, args.p, args.nubar, args.height, lam, args.centre, args.cooling,
                                    closure)
    elif mode == "jj":
        state = steady.solve_jj(args.e, args.phi, args.Phi, args.nubar, args.height, lam, args.cooling, closure)
    else:
        prof, e, tau, e_from = _fit_source(args)
        with _progress("steady --fit", 45) as tick:
            fit = steady.fit_steady(prof, e, args.window, lam, args.cooling, closure, tau_sign=tau, progress=tick)
        state = fit.state
    if args.save:
        state.to_profiles(args.bin).save(args.save)
    if args.json:
        out = {k: getattr(state, k) for k in STATE_KEYS}
        out.update(energy=state.energy_budget())
        if fit is not None:
            out.update(fit=fit.summary(), e_from=e_from)
        out.update({k: getattr(state, k).tolist() for k in ("y", "nu", "theta", "ux")})
        print(json.dumps(_no_nan(out, fit is not None)))
        return 0
    _print_table(state, fit, e_from)
    return 0


class _progress:
    """A tqdm bar on stderr that shows itself only after a few seconds (``tick`` advances it)."""

    def __init__(self, what: str, total: int | None):
        self.what, self.total = what, total

    def __enter__(self):
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, desc=self.what, unit="profile", file=sys.stderr, delay=3.0, leave=False)
        return lambda: self.bar.update(1)

    def __exit__(self, *exc):
        self.bar.close()
        return False


_MISSING = {"q_wall": "a fitted state solves no steady equations with its fitted p and tau, so it has no heat flux",
            "dissipation": "a fitted state solves no steady equations with its fitted p and tau, so it has no loss"}


def _no_nan(obj, is_fit: bool):
    """JSON-safe copy: NaN/inf become null, and ``missing`` says why (never NaN in the output)."""
    missing = {}

    def clean(x, path):
        if isinstance(x, dict):
            return {k: clean(v, f"{path}.{k}" if path else k) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v, path) for v in x]
        if isinstance(x, float) and not math.isfinite(x):
            leaf = path.split(".")[-1]
            missing[path] = _MISSING.get(leaf) or ("not determined by the fit (the data do not constrain it)"
                                                   if is_fit else "not determined")
            return None
        return x

    out = clean(obj, "")
    if missing:
        out["missing"] = missing
    return out


def _num(x, fmt: str) -> str:
    return format(x, fmt) if isinstance(x, (int, float)) and math.isfinite(x) else "n/a"


def _print_table(state, fit, e_from) -> None:
    print(f"steady state ({state.method}), e = {state.e:g}, nubar = {state.nubar:g}, Delta = {state.height:g}, "
          f"centre: {state.centre}, closure: {state.closure}")
    if fit is not None:
        if e_from and e_from != "--e":
            print(f"  e = {fit.e:g} from {e_from}")
        chi2 = ", ".join(f"{k} {_num(v, '.3g')}" for k, v in fit.chi2.items())
        print(f"  fit (window {fit.window}):  eps = {fit.eps:.5g} +- {_num(fit.eps_err, '.2g')}   "
              f"p = {fit.p:.5g} +- {_num(fit.p_err, '.2g')}   tau = {fit.tau:.5g} +- {_num(fit.tau_err, '.2g')}   "
              f"reduced chi2 {chi2}")
        if fit.sign_ok is False:
            print("  FAILED: the fitted tau has the sign opposite to the measured wall shear stress "
                  f"(measured sign {fit.tau_sign:+d}); this fit does not describe the run")
        elif fit.sign_ok:
            print("  the fitted tau has the sign of the measured wall shear stress")
        elif fit.sign_ok is None:
            print("  (no measured wall shear stress to check the sign of the fitted tau against)")
        for name, err in (("eps", fit.eps_err), ("p", fit.p_err), ("tau", fit.tau_err)):
            if not math.isfinite(err):
                print(f"  note: the {name} error is not determined (the data do not constrain {name})")
    rows = [("p", state.p), ("tau", state.tau), ("eps = (tau/p)^2", state.eps),
            ("nu(0)", state.nu0), ("nu(wall)", state.nu_wall), ("theta(0)", state.theta0),
            ("theta(wall)", state.theta_wall), ("u_x(wall)", state.ux_wall)]
    for name, value in rows:
        print(f"  {name:<18}{_num(value, '14.6g')}")
    budget = state.energy_budget()
    if all(math.isfinite(v) for v in budget.values()):
        print("  energy over half the channel: heating {heating:.4g} + from wall {wall_heat_in:.4g} "
              "= dissipation {dissipation:.4g} (residual {residual:.1e})".format(**budget))
    else:
        print("  energy balance: not available (a fitted state solves no steady equations with its fitted p and tau, "
              "so it has no heat flux or loss)")
    if math.isfinite(state.q_wall) and state.phi is None and budget["wall_heat_in"] > budget["heating"]:
        print("  note: the walls must supply more heat than the shear work; check against the JJ energy balance")
