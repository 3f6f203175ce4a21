"""The local constitutive test (:mod:`shearstudy.study.local`): every slab against every closure, element by
element and region by region."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping

import numpy as np

from shearstudy.checks import number
from shearstudy.errors import InputError
from shearstudy.study.local.slabs import (DEFAULT_CLOSURES, DENSE_FACTOR, ELEMENTS, N_BATCHES, N_SIGMA, REGIONS,
                                         WALL_LAYER, RegionStat, classify_slabs, contact_scale, propagate,
                                         region_stat, slab_gradient)
from shearstudy.study.local.steady import _steady_list
from shearstudy.theory import kinetic


# -- 2. local constitutive test ----------------------------------------------------------------------------
def _coefficients(model: kinetic.Closure, nu, e: float) -> kinetic.Coefficients:
    """The closure's coefficients at ν, NaN where ν is outside (0, ν_c) (g is meaningless there, §3)."""
    nu = np.asarray(nu, float)
    ok = (nu > 0.0) & (nu < kinetic.NU_C)
    c = model.coefficients(np.where(ok, nu, 0.3), e)
    masked = {k: np.where(ok, getattr(c, k), np.nan)
              for k in ("g", "nu2g", "dnu2g", "p", "dp", "xi", "eta", "kappa", "lam", "loss_base")}
    return replace(c, nu=nu, **masked)


def _element_functions(model: kinetic.Closure, e: float, ebar: float) -> dict:
    """Per element: (measured(**inputs), closure(**inputs)), the quantities of the module docstring; ``e`` the
    closure's restitution, ``ebar`` the contact law's normal one (the contact value's impulse)."""

    def co(nu):
        return _coefficients(model, nu, e)

    def loss_closure(nu, theta, dux, **_):
        c = co(nu)
        with np.errstate(invalid="ignore", divide="ignore"):
            # Eq. (23) at ∂_y u_y = 0 (steady, u_y = 0) over ν²gθ^{3/2}: (1−e²)/√(2π) × chi_factor (× ekt reduction)
            return model.chi(c, theta, 0.0, dux) / (c.nu2g * theta**1.5)

    with np.errstate(invalid="ignore", divide="ignore"):
        return {
            # Eq. (21) with ∂_y u_y = 0: P_yy = p(ν) θ, compared as P_yy/(νθ) against p(ν)/ν
            "pressure": (lambda Pyy, nu, theta, **_: Pyy / (nu * theta),
                         lambda nu, **_: co(nu).p / nu),
            # Eq. (21): P_xy = −(η/2) θ^½ ∂_y u_x
            "viscosity": (lambda Pxy, dux, theta, **_: -Pxy / (dux * np.sqrt(theta)),
                          lambda nu, **_: 0.5 * co(nu).eta),
            # Eq. (22): q_y = −κ θ^½ ∂_yθ − λ θ^{3/2} ∂_yν, solved for κ with the closure's λ
            "conductivity": (lambda qy, nu, theta, dtheta, dnu, **_:
                             -(qy + co(nu).lam * theta**1.5 * dnu) / (np.sqrt(theta) * dtheta),
                             lambda nu, **_: co(nu).kappa),
            # Eq. (23): Γ = χ measured over ν²g θ^{3/2}
            "loss": (lambda chi, nu, theta, **_: chi / (co(nu).nu2g * theta**1.5), loss_closure),
            # the collisional part of Eq. (21)'s P_yy = pθ, ½(1+e)ν²gθ, solved for g with the contact law's
            # normal ē (docs/physics.md §8): the contact value of the pair distribution the DEM's own collisions
            # imply, against the closure's g(ν) of Eq. (24)
            "contact": (lambda Pyy_c, nu, theta, **_: Pyy_c / contact_scale(nu, theta, ebar),
                        lambda nu, **_: co(nu).g),
        }


_INPUTS = {"pressure": ("Pyy", "nu", "theta"), "viscosity": ("Pxy", "dux", "theta", "nu"),
           "conductivity": ("qy", "nu", "theta", "dtheta", "dnu"), "loss": ("chi", "nu", "theta", "dux"),
           "contact": ("Pyy_c", "nu", "theta")}


@dataclass(frozen=True)
class ElementComparison:
    """One constitutive element against one closure, per slab (arrays over every slab of every seed).

    ``measured`` ± ``measured_err`` the DEM quantity and ``closure_value`` the closure's (module docstring;
    numbers in the paper's normalisation, whose units follow from Eqs. 19–20: pressure P_yy/(νθ) vs p/ν
    [2ρ_p], viscosity −P_xy/(θ^½∂_yu_x) vs η/2 [√2 ρ_pσ], conductivity κ_eff vs κ [2√2 ρ_pσ], loss
    Γ/(ν²gθ^{3/2}) vs (1−e²)/√(2π)·chi_factor [2√2 ρ_p/σ]); ``ratio`` = measured/closure [1] ±
    ``ratio_err`` (ν's error included through the closure); ``used`` the slabs that enter the statistics
    (finite, 0 < ν < ν_c, the gradient resolved where one is needed); ``regions`` the :class:`RegionStat` per
    region of :data:`REGIONS` plus ``"all"``.
    """

    element: str
    closure: str
    measured: np.ndarray
    measured_err: np.ndarray
    closure_value: np.ndarray
    ratio: np.ndarray
    ratio_err: np.ndarray
    used: np.ndarray
    regions: dict


@dataclass(frozen=True)
class ConstitutiveTest:
    """Every slab of every steady seed against the closures (module docstring, item 2).

    Per slab (arrays over all slabs of all seeds, seed after seed): ``seed``, ``y`` [σ], ``region`` (str of
    :data:`REGIONS`), ``nu``, ``theta``, ``Pxy``, ``Pyy``, ``qy``, ``chi`` with errors, and the gradients
    ``dux`` [U/(2σ)], ``dtheta`` [U²/(8σ)], ``dnu`` [1/σ] with errors (:func:`slab_gradient`).  ``e`` the
    restitution the closures use; ``wall_layer`` [σ] (0 in the band frame, which has none), ``nu_dense`` [1]
    (per seed, the threshold used),
    ``n_sigma`` the classification and resolution settings; ``closures`` the closure keys
    (:meth:`~shearstudy.theory.kinetic.Closure.describe`: the name, with its parameters for ``ekt`` and
    ``measured-cooling``);
    ``comparisons[closure][element]`` an :class:`ElementComparison`.
    """

    label: str
    seeds: tuple
    e: float
    wall_layer: float
    nu_dense: tuple
    n_sigma: float
    closures: tuple
    seed: np.ndarray
    y: np.ndarray
    region: np.ndarray
    nu: np.ndarray
    nu_err: np.ndarray
    theta: np.ndarray
    theta_err: np.ndarray
    Pxy: np.ndarray
    Pxy_err: np.ndarray
    Pyy: np.ndarray
    Pyy_err: np.ndarray
    qy: np.ndarray
    qy_err: np.ndarray
    chi: np.ndarray
    chi_err: np.ndarray
    Pyy_c: np.ndarray
    Pyy_c_err: np.ndarray
    dux: np.ndarray
    dux_err: np.ndarray
    dtheta: np.ndarray
    dtheta_err: np.ndarray
    dnu: np.ndarray
    dnu_err: np.ndarray
    comparisons: dict = field(repr=False)
    models: dict = field(repr=False, default_factory=dict)
    frame: str = "x-averaged"  # the steady runs' (SteadyRun.frame)
    ebar: float = math.nan  # the contact law's normal restitution ē (SteadyRun.ebar)

    def stat(self, closure: str, element: str, region: str = "all") -> RegionStat:
        """The :class:`RegionStat` of ``element`` against ``closure`` in ``region`` (or ``"all"``)."""
        if closure not in self.comparisons:
            raise InputError(f"closure = {closure!r} was not compared; allowed: {', '.join(self.closures)}")
        if element not in ELEMENTS:
            raise InputError(f"element = {element!r} is not known; allowed: {', '.join(ELEMENTS)}")
        if region not in (*REGIONS, "all"):
            raise InputError(f"region = {region!r} is not known; allowed: {', '.join((*REGIONS, 'all'))}")
        return self.comparisons[closure][element].regions[region]

    def table(self) -> str:
        """A Markdown table: per element and region the mean ratio measured/closure ± error (n slabs) per closure,
        with "✗" where it differs from 1 by more than :data:`PULL_LIMIT` errors."""
        head = "| element | region | " + " | ".join(self.closures) + " |"
        rows = [head, "|" + "---|" * (2 + len(self.closures))]
        for el in ELEMENTS:
            for reg in (*REGIONS, "all"):
                cells = []
                for c in self.closures:
                    s = self.stat(c, el, reg)
                    if s.n == 0:
                        cells.append("no slabs")
                    else:
                        mark = " ✗" if s.verdict == "fails" else ""
                        cells.append(f"{s.mean:.3g} ± {s.mean_err:.2g} (n = {s.n}){mark}")
                rows.append(f"| {el} | {reg} | " + " | ".join(cells) + " |")
        return "\n".join(rows)


def _closure_models(closures, closure_params) -> dict:
    if isinstance(closures, (str, kinetic.Closure)):
        closures = (closures,)
    if not closures:
        raise InputError(f"closures must name at least one closure; allowed: {', '.join(kinetic.CLOSURES)}")
    params = dict(closure_params or {})
    out = {}
    for c in closures:
        model = c if isinstance(c, kinetic.Closure) else kinetic.get_closure(c, params.get(c))
        out[model.describe()] = model
    return out


def constitutive_test(runs, t0: float | None = None, t1: float | None = None, *,
                      closures=DEFAULT_CLOSURES, closure_params: Mapping[str, dict] | None = None,
                      wall_layer: float = WALL_LAYER, nu_dense: float | None = None, n_sigma: float = N_SIGMA,
                      n_batches: int = N_BATCHES) -> ConstitutiveTest:
    """Every slab of every seed of ``runs`` (one case, one e) against each closure, element by element.

    ``runs``: :class:`SteadyRun` (s) or run folders (``t0``, ``t1`` as :func:`steady_run`).  ``closures``:
    names of :data:`shearstudy.theory.kinetic.CLOSURES` or :class:`~shearstudy.theory.kinetic.Closure` objects;
    ``closure_params`` maps a name to its parameters (``{"measured-cooling": {"mu": 0.0}}``).  ``wall_layer``
    [σ] in [0, Δ/2] (x-averaged runs only: band-frame slabs have no wall layer), ``nu_dense`` in (0, 1] (None: :data:`DENSE_FACTOR` × each seed's channel-mean ν̄),
    ``n_sigma`` > 0: module docstring.  Returns a :class:`ConstitutiveTest`.
    """
    steady = _steady_list(runs, t0, t1, n_batches)
    e = steady[0].e
    if len({r.frame for r in steady}) > 1:
        raise InputError("runs must share one frame (x-averaged or band) for one constitutive test")
    if any(abs(r.e - e) > 1e-9 for r in steady):
        raise InputError("runs must share one restitution e (one case at a time); got "
                         + ", ".join(f"{r.e:g}" for r in steady))
    ebar = steady[0].ebar
    n_sigma = number(n_sigma, "n_sigma", 0.0, math.inf, lo_open=True)
    half = min(r.height for r in steady) / 2
    wall_layer = number(wall_layer, "wall_layer", 0.0, half)
    if nu_dense is not None:
        nu_dense = number(nu_dense, "nu_dense", 0.0, 1.0, lo_open=True)
    models = _closure_models(closures, closure_params)
    # the wall layer is a distance from the wall crests, which an x-averaged slab keeps along the whole wall; a
    # band-frame slab follows the undulating band and keeps no distance from a wall (its slab range ends at
    # the dilute gas farthest from the band, which only the undulation's crest brings near a wall):
    # docs/physics.md §8, no wall layer in this frame
    layer = wall_layer if steady[0].frame == "x-averaged" else 0.0
    cols: dict[str, list] = {}
    thresholds = []
    for r in steady:
        # the dense threshold: DENSE_FACTOR × the channel mean (the band frame covers part of the channel only:
        # there the scene's ν̄)
        mean_nu = r.channel_nu if r.frame == "x-averaged" else r.nubar
        thr = DENSE_FACTOR * mean_nu if nu_dense is None else nu_dense
        thresholds.append(float(thr))
        dux, dux_err = slab_gradient(r.ux, r.ux_err, r.y)
        dth, dth_err = slab_gradient(r.theta, r.theta_err, r.y)
        dnu, dnu_err = slab_gradient(r.nu, r.nu_err, r.y)
        per = {"seed": np.full(r.y.size, r.seeds[0] if len(r.seeds) == 1 else -1), "y": r.y,
               "region": classify_slabs(r.y, r.nu, r.height, layer, thr,
                                        centre=0.5 * (r.y_edges[0] + r.y_edges[-1])),
               "dux": dux, "dux_err": dux_err, "dtheta": dth, "dtheta_err": dth_err, "dnu": dnu, "dnu_err": dnu_err}
        for name in ("nu", "theta", "Pxy", "Pyy", "qy", "chi", "Pyy_c"):
            per[name], per[name + "_err"] = getattr(r, name), getattr(r, name + "_err")
        for k, v in per.items():
            cols.setdefault(k, []).append(np.asarray(v))
    data = {k: np.concatenate(v) for k, v in cols.items()}
    region = data.pop("region")
    seed, y = data.pop("seed"), data.pop("y")
    valid_nu = (data["nu"] > 0) & (data["nu"] < kinetic.NU_C)
    resolved = {"viscosity": np.abs(data["dux"]) > n_sigma * data["dux_err"],
                "conductivity": np.abs(data["dtheta"]) > n_sigma * data["dtheta_err"],
                # the wall layer's P^c_yy carries the wall disks' contacts, which ν (mobile disks) does not count
                "contact": region != "wall"}
    comparisons = {}
    for key, model in models.items():
        fns = _element_functions(model, e, ebar)
        comparisons[key] = {}
        for el in ELEMENTS:
            meas_fn, th_fn = fns[el]
            names = _INPUTS[el]
            values = {n: data[n] for n in names}
            errors = {n: data[n + "_err"] for n in names}
            with np.errstate(invalid="ignore", divide="ignore"):
                measured, measured_err = propagate(meas_fn, values, errors)
                closure_value = np.asarray(th_fn(**values), float)

                def ratio_fn(_m=meas_fn, _t=th_fn, **kw):
                    return _m(**kw) / _t(**kw)

                ratio, ratio_err = propagate(ratio_fn, values, errors)
            used = valid_nu & np.isfinite(ratio) & np.isfinite(ratio_err) & resolved.get(el, True)
            regs = {reg: region_stat(ratio[used & (region == reg)], ratio_err[used & (region == reg)])
                    for reg in REGIONS}
            regs["all"] = region_stat(ratio[used], ratio_err[used])
            comparisons[key][el] = ElementComparison(el, key, measured, measured_err, closure_value, ratio,
                                                     ratio_err, used, regs)


    return ConstitutiveTest(label=steady[0].label, seeds=tuple(s for r in steady for s in r.seeds), e=e,
                            wall_layer=layer, nu_dense=tuple(thresholds), n_sigma=n_sigma,
                            closures=tuple(models), seed=seed, y=y, region=region, comparisons=comparisons,
                            models=models, frame=steady[0].frame, ebar=ebar, **data)


def contact_against_henderson(test: ConstitutiveTest) -> dict:
    """The measured contact value over Henderson's g_c(ν) alone (:func:`~shearstudy.theory.kinetic.g_henderson`,
    the branch of Eq. (24) below its switch to the dense fit), per region of :data:`REGIONS` and ``"all"``:
    ``{region: RegionStat}`` on the slabs the ``contact`` element uses (ν's error included).  Eq. (24) and g_c
    are the same below ν ≈ 0.65, so the two ratios differ only in the dense band."""
    first = test.comparisons[test.closures[0]]["contact"]
    ebar = test.ebar

    def ratio(Pyy_c, nu, theta):
        return Pyy_c / contact_scale(nu, theta, ebar) / kinetic.g_henderson(nu)

    values = {"Pyy_c": test.Pyy_c, "nu": test.nu, "theta": test.theta}
    errors = {"Pyy_c": test.Pyy_c_err, "nu": test.nu_err, "theta": test.theta_err}
    with np.errstate(invalid="ignore", divide="ignore"):
        r, r_err = propagate(ratio, values, errors)
    used = first.used & np.isfinite(r) & np.isfinite(r_err)
    out = {reg: region_stat(r[used & (test.region == reg)], r_err[used & (test.region == reg)]) for reg in REGIONS}
    out["all"] = region_stat(r[used], r_err[used])
    return out


def closure_curves(test: ConstitutiveTest, nu=None) -> dict:
    """The closures' side of every element on a ν grid, for plotting: ``{closure: {element: array}}`` plus
    ``"nu"``.  The loss of ``ekt`` is drawn at zero shear rate (its reduction needs the local ∂_y u_x)."""
    grid = np.linspace(0.01, 0.8, 200) if nu is None else np.asarray(nu, float)
    out = {"nu": grid}
    for key in test.closures:
        model = test.models[key]
        fns = _element_functions(model, test.e, test.ebar)
        values = {"nu": grid, "theta": np.ones_like(grid), "dux": None}
        out[key] = {el: np.asarray(fns[el][1](**values), float) * np.ones_like(grid) for el in ELEMENTS}
    return out
