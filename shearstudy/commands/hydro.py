"""``shearstudy hydro``: the FiPy hydrodynamics of Sec. IV from a DEM run folder or a uniform state."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # scipy LU (design.md pain points)

from shearstudy.commands.theory import add_closure_options, closure_from_args  # noqa: E402


def _h(args) -> float:
    """The grid spacing: --h, or the model's default (``hydro.solve.Settings.h``)."""
    from shearstudy.theory.hydro.solve import Settings

    return Settings().h if args.h is None else args.h


def register(subparsers):
    from shearstudy.cli import area_fraction, number, positive_float

    p = subparsers.add_parser("hydro", help="FiPy 1D hydrodynamics (full or reduced model, Johnson-Jackson walls)",
                              description="Integrate Eqs. (25)-(27) or the corrected reduced set (39)-(42) with "
                              "Johnson-Jackson walls from a DEM profile (polynomial fit, Fig. 5) or a uniform state; "
                              "paper units (time 2 sigma/U).")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--from", dest="run_dir", metavar="RUN_DIR",
                     help="start from the Fig. 5 fit of this DEM run folder (profiles.npz, summary.json)")
    src.add_argument("--uniform", type=area_fraction, metavar="NUBAR",
                     help="start from a uniform state of area fraction 0 < NUBAR < 0.82 (needs --e)")
    p.add_argument("--e", type=number(0, 1, lo_open=True, symbol="e"), metavar="E",
                   help="restitution coefficient, 0 < e <= 1 (required with --uniform; default with --from: the "
                        "profile meta's e_theory)")
    p.add_argument("--model", choices=["full", "reduced"], default="full",
                   help="full: Eqs. (25)-(27) with (21)-(23); reduced: the corrected Eqs. (39)-(42), without xi, "
                        "u.grad(u) and lambda (default full)")
    add_closure_options(p)
    p.add_argument("--t0", type=number(0), default=20.0, metavar="T0",
                   help="initial time (the DEM window to fit with --from; default 20)")
    p.add_argument("--times", type=number(0, many=True), default=[60.0, 380.0], metavar="T[,T...]",
                   help="output times >= T0, comma separated (default 60,380)")
    p.add_argument("--steady", action="store_true", help="continue to a steady state after the last output time")
    p.add_argument("--phi", type=number(0), default=0.2, metavar="ROUGHNESS",
                   help="Johnson-Jackson wall roughness phi >= 0 (default 0.20)")
    p.add_argument("--Phi", type=number(0), default=0.24, metavar="HARDNESS",
                   help="Johnson-Jackson wall hardness Phi >= 0 (default 0.24)")
    p.add_argument("--h", type=positive_float, default=None, metavar="H",
                   help="grid spacing in sigma, > 0 (default 0.5; 1 is the paper's mesh, h/Delta = 1/180)")
    p.add_argument("--height", type=positive_float, default=180.0, metavar="DELTA",
                   help="channel width for --uniform, units sigma (default 180)")
    p.add_argument("--theta0", type=positive_float, default=1.0, metavar="THETA0",
                   help="temperature of the uniform state, > 0 (default 1)")
    p.add_argument("--lte-tol", type=positive_float, default=None, metavar="TOL",
                   help="local error tolerance of one time step, > 0 (default 1e-4)")
    p.add_argument("--nonlinear", choices=["newton", "picard"], default="newton",
                   help="nonlinear solver of each implicit step: Newton on the discrete residual (default) "
                        "or FiPy's Picard sweeps")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (profiles.npz, summary.json)")
    p.add_argument("--json", action="store_true", help="print the summary (per-output numbers) as JSON")
    p.set_defaults(func=run)


class _Progress:
    """Progress on stderr (tqdm), shown only once the run has taken a few seconds: model time to the last
    output time, then the pseudo-time of the steady solver."""

    def __init__(self, t0: float, t_end: float, steady: bool):
        from tqdm import tqdm

        self.t0, self.t_end, self.steady = t0, t_end, steady
        total = max(t_end - t0, 0.0)
        self.bar = tqdm(total=total if total > 0 else None, desc="hydro", unit="t", file=sys.stderr, delay=3.0,
                        leave=False, bar_format="{l_bar}{bar}| t = {n:.4g}/{total:.4g} [{elapsed}<{remaining}{postfix}]"
                        if total > 0 else "{desc}: {postfix} [{elapsed}]")
        self.done = 0.0

    def __call__(self, t: float, dt: float):
        if t <= self.t_end:
            step = min(t, self.t_end) - self.t0 - self.done
            if step > 0:
                self.bar.update(step)
                self.done += step
        else:
            self.bar.set_description("hydro (steady)")
            self.bar.set_postfix_str(f"pseudo-time {t:.3g}, dt {dt:.3g}", refresh=True)

    def close(self):
        self.bar.close()


def run(args) -> int:
    from shearstudy.errors import InputError, RunAborted
    from shearstudy.profiles import Profiles
    from shearstudy.theory.hydro import HydroSystem, integrate
    from shearstudy.theory.hydro.initial import evaluate_fit, fit_profile, uniform_state
    from shearstudy.theory.hydro.solve import Settings

    wall0 = time.perf_counter()
    closure = closure_from_args(args)
    meta = {}
    if args.run_dir:
        run_dir = Path(args.run_dir)
        if not (run_dir / "profiles.npz").exists():
            raise InputError(f"{run_dir} has no profiles.npz (a DEM run folder is expected)")
        prof = Profiles.load(run_dir)
        e = args.e if args.e is not None else prof.meta.get("e_theory")
        if e is None:
            raise InputError("the profile meta has no e_theory: give the restitution coefficient with --e")
        nubar = None
        summ = run_dir / "summary.json"
        if summ.exists():
            nubar = json.loads(summ.read_text()).get("nubar")
        fit = fit_profile(prof, args.t0)
        height = fit["height"]
        system = HydroSystem(height, _h(args), e, args.model, phi=args.phi, Phi=args.Phi, closure=closure)
        fields, notes = evaluate_fit(fit, system.y + 0.5 * (system.y_edges[0] + system.y_edges[-1]) * 0, nubar)
        t0 = fit["t"]
        meta.update(initial={"source": str(run_dir), "fit": fit, "notes": notes, "nubar_summary": nubar})
    else:
        if args.e is None:
            raise InputError("--uniform needs --e (the restitution coefficient, 0 < e <= 1)")
        system = HydroSystem(args.height, _h(args), args.e, args.model, phi=args.phi, Phi=args.Phi, closure=closure)
        fields = uniform_state(system.y, args.uniform, system.height, theta0=args.theta0)
        t0 = args.t0
        meta.update(initial={"source": "uniform", "nubar": args.uniform, "theta0": args.theta0})
    system.set_state(**fields)
    settings = Settings(h=system.h, nonlinear=args.nonlinear)
    if args.lte_tol is not None:
        settings.lte_tol = args.lte_tol
    times = args.times
    if any(t < t0 for t in times):
        raise InputError(f"--times {','.join(f'{t:g}' for t in times)}: output times must be >= the initial time "
                         f"t0 = {t0:g}" + (" (--t0)" if not args.run_dir else " (of the fitted DEM window)"))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a folder for profiles.npz and summary.json")
    aborted = None
    progress = _Progress(t0, max(times, default=t0), args.steady)
    try:
        result = integrate(system, t0, times, steady=args.steady, settings=settings, progress=progress)
    except RunAborted as exc:
        if getattr(exc, "run", None) is None:
            raise
        result, aborted = exc.run, exc
    finally:
        progress.close()
    result.meta.update(meta)
    out.mkdir(parents=True, exist_ok=True)  # only now: a refused argument leaves no folder behind
    result.profiles().save(out / "profiles.npz")
    summary = {"outputs": result.outputs, "wall_s": time.perf_counter() - wall0, "solver": result.stats,
               "steady": result.steady, "model": system.model.name, "closure": system.closure.name,
               "closure_params": system.closure.params, "e": system.e, "phi": system.phi,
               "Phi": system.Phi, "h": system.h, "aborted": None if aborted is None else str(aborted)}
    if "initial" in meta and "fit" in meta["initial"]:
        summary["fit"] = meta["initial"]["fit"]["coeffs"]
    text = json.dumps(_json_safe(summary), indent=1, default=float)
    (out / "summary.json").write_text(text)
    if args.json:
        print(text)
    else:
        for o in result.outputs:
            print(f"t = {o['t']:10.4g}  nu(0) = {o['nu0']:.4f}  theta(0) = {o['theta0']:.4g}  "
                  f"p = {o['p']:.4g}  tau = {o['tau']:.4g}  mass = {o['mass']:.6g}  ({o['label']})")
        print(f"wrote {out / 'profiles.npz'} and {out / 'summary.json'}")
    if aborted is not None:
        print(f"shearstudy hydro: {aborted}", file=sys.stderr)
        return 3
    return 0


def _json_safe(obj):
    """NaN/inf (e.g. an unset step size) become null: the summary is strict JSON."""
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
