"""Figures of the local continuum tests (:mod:`shearstudy.study.local`).

Every ``plot_*(result, ..., ax=None)`` draws into the Axes it is given — a sequence of Axes, one per panel, for
the figures of several panels — or, with ``ax=None``, into a new Figure (constrained layout).  Single-panel
functions return their Axes, multi-panel ones the Figure.  Importing this module selects no matplotlib backend.

Axes name their quantity and unit in the paper's units (Eqs. 19–20): y [σ], ν [1], stresses [ρ_pU²/4], heat flux
[ρ_pU³/8], φ, Φ and ratios [1]; the coefficients of Eqs. (21)–(23) in the units those imply: P_yy/(νθ) [2ρ_p],
η/2 [√2 ρ_pσ], κ [2√2 ρ_pσ], χ/(ν²gθ^{3/2}) [2√2 ρ_p/σ] (:mod:`shearstudy.study.local`).  Every DEM mean carries
its error bar; derived curves (the heat flux integrated from a wall) their error band; wall stresses are bands
(mean ± error).  Titles are at most two lines; legends sit outside the panels (below the figure, or right of a
lone Axes).
"""

from __future__ import annotations

import math
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np

from shearstudy.study import local
from shearstudy.theory import kinetic

#: axis labels (mathtext), paper units
LABEL = {
    "y": r"$y$ [$\sigma$]",
    "ytilde": r"distance from the band centreline $\tilde y$ [$\sigma$]",
    "nu": r"$\nu$ [1]",
    "Pxy": r"$P_{xy}$ [$\rho_p U^2/4$]",
    "Pyy": r"$P_{yy}$ [$\rho_p U^2/4$]",
    "qy": r"$q_y$ [$\rho_p U^3/8$]",
    "pressure": r"$P_{yy}/(\nu\theta)$ [$2\rho_p$]",
    "viscosity": r"$-P_{xy}/(\theta^{1/2}\partial_y u_x)$ [$\sqrt{2}\rho_p\sigma$]",
    "conductivity": r"$\kappa_{\rm eff}$ [$2\sqrt{2}\rho_p\sigma$]",
    "loss": r"$\Gamma/(\nu^2 g\,\theta^{3/2})$ [$2\sqrt{2}\rho_p/\sigma$]",
    "contact": r"$g_{\rm eff} = P^c_{yy}/[\frac{1}{2}(1+\bar e)\nu^2\theta]$ [1]",
    "ratio": "measured / closure [1]",
    "phi": r"$\phi$ [1]",
    "Phi": r"$\Phi$ [1]",
    "wall": "case, seed, wall",
}
#: what the closure side of each element is, for the legends
CLOSURE_SIDE = {"pressure": r"$p(\nu)/\nu$", "viscosity": r"$\eta/2$", "conductivity": r"$\kappa$",
                "loss": r"$(1-e^2)\,f_\chi/\sqrt{2\pi}$", "contact": r"$g(\nu)$ of Eq. (24)"}
REGION_STYLE = {"dense": dict(color="C3", marker="o"), "dilute": dict(color="C0", marker="s"),
                "wall": dict(color="0.45", marker="^")}
CLOSURE_COLORS = ("k", "C2", "C4", "C1", "C5", "C6")
_ERR = dict(linestyle="none", markersize=4, capsize=2, elinewidth=0.8)


def _panels(ax, n: int, ncols: int, size: tuple[float, float]):
    """(figure, list of n Axes): new ones in a constrained-layout grid, or the ``n`` Axes given."""
    if ax is None:
        nrows = math.ceil(n / ncols)
        fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, layout="constrained")
        axes = list(axes.ravel())
        for a in axes[n:]:
            fig.delaxes(a)
        return fig, axes[:n]
    axes = [ax] if n == 1 and not isinstance(ax, (Sequence, np.ndarray)) else list(np.ravel(ax))
    if len(axes) != n:
        raise ValueError(f"ax must be {n} Axes for this figure (got {len(axes)})")
    return axes[0].figure, axes


def _legend_outside(fig, axes, ncol: int = 4):
    """One legend of every labelled artist of ``axes``, outside the panels."""
    seen = {}
    for a in axes:
        for h, lab in zip(*a.get_legend_handles_labels()):
            if lab and not lab.startswith("_"):
                seen.setdefault(lab, h)
    if not seen:
        return None
    if fig.get_layout_engine() is not None and len(axes) > 1:
        return fig.legend(list(seen.values()), list(seen), loc="outside lower center", ncols=ncol, fontsize=7.5,
                          frameon=False)
    return axes[-1].legend(list(seen.values()), list(seen), loc="upper left", bbox_to_anchor=(1.02, 1.0),
                           borderaxespad=0.0, fontsize=7.5, frameon=False)


def _band(a, value: float, err: float, color: str, label: str):
    if not np.isfinite(value):
        return
    e = err if np.isfinite(err) else 0.0
    a.axhspan(value - e, value + e, color=color, alpha=0.2, lw=0, label=label)
    a.axhline(value, color=color, lw=0.8)


# -- 1. momentum balance ------------------------------------------------------------------------------------
def plot_momentum_balance(mb: "local.MomentumBalance", ax=None):
    """P_xy(y) and P_yy(y) (slab means ± error) with the stresses on both walls as bands, and, where the storage
    term S was measured, F + S (F the stress with the mean flow's momentum flux and the momentum the state still moved,
    :func:`~shearstudy.study.local.steady.momentum_storage`), which balances the walls in any state; two panels."""
    fig, (a1, a2) = _panels(ax, 2, 2, (8.0, 3.8))
    for a, name, top, top_e, bot, bot_e, rms, steady_rms in (
            (a1, "Pxy", mb.tau_top, mb.tau_top_err, mb.tau_bot, mb.tau_bot_err, mb.pxy_rms_over_err,
             mb.pxy_steady_rms_over_err),
            (a2, "Pyy", mb.p_top, mb.p_top_err, mb.p_bot, mb.p_bot_err, mb.pyy_rms_over_err,
             mb.pyy_steady_rms_over_err)):
        _band(a, top, top_e, "C1", "top wall (wall forces)")
        _band(a, bot, bot_e, "C2", "bottom wall (wall forces)")
        P, P_err = getattr(mb, name), getattr(mb, name + "_err")
        a.errorbar(mb.y, P, yerr=P_err, color="C0", marker="o", label="slab, kinetic + collisional", **_ERR)
        S, F = getattr(mb, "S" + name[1:]), getattr(mb, "F" + name[1:])
        # in the band frame the storage is measured on the curves inside the channel in every window only
        storage = S is not None and F is not None and bool(np.any(np.isfinite(F + S)))
        if storage:
            err = np.hypot(getattr(mb, "F" + name[1:] + "_err"), getattr(mb, "S" + name[1:] + "_err"))
            ok = np.isfinite(F + S)
            a.errorbar(mb.y[ok], (F + S)[ok], yerr=err[ok], color="C3", marker="s",
                       label="slab + mean-flow flux + storage (all momentum moved)", **_ERR)
        band = mb.frame == "band"
        a.set_xlabel(LABEL["ytilde" if band else "y"])
        a.set_ylabel(LABEL[name])
        sym = r"$P_{xy}$" if name == "Pxy" else r"$P_{yy}$"
        pulls = (f"pull vs walls: {rms:.2f} with storage, {steady_rms:.2f} without" if storage
                 else f"pull vs walls {rms:.2f} (storage not measured)")
        a.set_title(f"{sym} across the {'band (per unit x-length)' if band else 'channel'}\n{pulls}", fontsize=9)
    if ax is None:
        fig.suptitle(f"Momentum balance, {mb.label} ({mb.frame} frame): seeds {', '.join(map(str, mb.seeds))}, "
                     f"t = {mb.t0:g}–{mb.t1:g}", fontsize=10)
    _legend_outside(fig, [a1, a2], ncol=3)
    return fig


# -- 2. constitutive test -------------------------------------------------------------------------------------
def plot_constitutive(test: "local.ConstitutiveTest", ax=None, closures: Sequence[str] | None = None):
    """The elements against ν: every used slab (error bars in both ν and the quantity, marker by region) and
    each closure's curve; one panel per element of :data:`~shearstudy.study.local.ELEMENTS` (pressure,
    viscosity, conductivity, loss, contact value; the last also with Henderson's g_c alone, the branch of
    Eq. (24) below its switch to the dense fit).

    The measured κ_eff depends on the closure through λ: the first closure's λ is used here.  The ``ekt`` loss is
    drawn at zero shear rate (its ratios use each slab's shear rate)."""
    closures = tuple(test.closures if closures is None else closures)
    for c in closures:
        if c not in test.comparisons:
            raise ValueError(f"closure {c!r} was not compared; allowed: {', '.join(test.closures)}")
    fig, axes = _panels(ax, len(local.ELEMENTS), 2, (8.5, 10.0))
    nu_used = test.nu[np.isfinite(test.nu)]
    lo, hi = (0.01, 0.8)
    if nu_used.size:
        lo, hi = max(0.01, float(nu_used.min()) - 0.03), min(0.8, float(nu_used.max()) + 0.03)
    grid = np.linspace(lo, hi, 200)
    curves = local.closure_curves(test, grid)
    first = closures[0]
    titles = {"pressure": "pressure: Eq. (21) at rest", "viscosity": "viscosity: Eq. (21)",
              "conductivity": f"conductivity: Eq. (22), λ of {first}", "loss": "loss: Eq. (23)",
              "contact": "contact value: collisional part of Eq. (21)"}
    for a, el in zip(axes, local.ELEMENTS):
        comp = test.comparisons[first][el]
        for reg in local.REGIONS:
            m = comp.used & (test.region == reg)
            if m.any():
                st = REGION_STYLE[reg]
                a.errorbar(test.nu[m], comp.measured[m], xerr=test.nu_err[m], yerr=comp.measured_err[m],
                           color=st["color"], marker=st["marker"], label=f"DEM slab, {reg}", **_ERR)
        for i, c in enumerate(closures):
            a.plot(grid, curves[c][el], color=CLOSURE_COLORS[i % len(CLOSURE_COLORS)], lw=1.2,
                   ls=("-", "--", "-.", ":")[i % 4], label=f"closure {c}")
        if el == "contact":
            a.plot(grid, kinetic.g_henderson(grid), color="C1", lw=1.8, ls=(0, (1, 1)),
                   label=r"Henderson $g_c$ alone (Eq. 24 below $\nu_0$)")
            a.set_yscale("log")
        if not comp.used.any():
            a.text(0.5, 0.5, "no slab resolved", transform=a.transAxes, ha="center", va="center", fontsize=9)
        a.set_xlabel(LABEL["nu"])
        a.set_ylabel(LABEL[el])
        a.set_title(f"{titles[el]}\nDEM vs {CLOSURE_SIDE[el]}", fontsize=9)
    if ax is None:
        fig.suptitle(f"Local constitutive test, {test.label} ({test.frame} frame, closures' e = {test.e:.3g}, "
                     f"contact law's ē = {test.ebar:.3g})", fontsize=10)
    _legend_outside(fig, axes, ncol=4)
    return fig


def plot_region_ratios(test: "local.ConstitutiveTest", ax=None, stat: str = "mean"):
    """Per element and region the mean (or ``stat="median"``) ratio measured/closure ± error, one marker per
    closure, with the line ratio = 1; one panel.  Regions without slabs are left empty."""
    if stat not in ("mean", "median"):
        raise ValueError(f"stat must be 'mean' or 'median' (got {stat!r})")
    fig, (a,) = _panels(ax, 1, 1, (9.0, 3.8))
    groups = [(el, reg) for el in local.ELEMENTS for reg in local.REGIONS]
    x = np.arange(len(groups), dtype=float)
    nc = len(test.closures)
    for i, c in enumerate(test.closures):
        off = (i - (nc - 1) / 2) * 0.8 / max(nc, 1)
        vals = [test.stat(c, el, reg) for el, reg in groups]
        v = np.array([getattr(s, stat) for s in vals])
        e = np.array([getattr(s, stat + "_err") for s in vals])
        a.errorbar(x + off, v, yerr=e, color=CLOSURE_COLORS[i % len(CLOSURE_COLORS)], marker="o",
                   label=f"closure {c}", **_ERR)
    a.axhline(1.0, color="0.3", lw=0.8, ls=":")
    a.set_xticks(x, [reg for _, reg in groups], fontsize=7)
    nr = len(local.REGIONS)
    for k, el in enumerate(local.ELEMENTS):
        if k:
            a.axvline(k * nr - 0.5, color="0.85", lw=0.8)
        a.annotate(el, xy=(k * nr + (nr - 1) / 2, 0.0), xycoords=("data", "axes fraction"), xytext=(0, -22),
                   textcoords="offset points", ha="center", va="top", fontsize=8, annotation_clip=False)
    a.set_xlabel("element and region", labelpad=16)
    a.set_ylabel(LABEL["ratio"])
    a.set_title(f"Which constitutive element fails where, {test.label}\n{stat} over slabs ± error", fontsize=9)
    _legend_outside(fig, [a])
    return a


# -- 3. wall laws -----------------------------------------------------------------------------------------------
def plot_wall_laws(wl: "local.WallLaws", ax=None):
    """φ (Eq. 29) and Φ (Eq. 32: direct loss; Eq. 31: from the heat flux; global balance) per case, seed and wall,
    with the weighted mean over all as a band; two panels."""
    fig, (a1, a2) = _panels(ax, 2, 2, (9.0, 4.0))
    pts = wl.points
    x = np.arange(len(pts), dtype=float)
    ticks = [f"{p.case}\n{p.seed} {p.wall}" for p in pts]
    v, e = wl.values("phi")
    c = wl.constancy[("phi", "all")]
    _band(a1, c.mean, c.mean_err, "C0", "weighted mean, all walls")
    a1.errorbar(x, v, yerr=e, color="C0", marker="o", label=r"$\phi$ from the wall shear stress", **_ERR)
    for k, (name, col, mk, lab) in enumerate((("Phi", "C3", "o", r"$\Phi$ from the wall-contact loss"),
                                              ("Phi_q", "C2", "s", r"$\Phi$ from $q_y$ (Eq. 31)"),
                                              ("Phi_balance", "C4", "^", r"$\Phi$ from the global balance"))):
        v, e = wl.values(name)
        a2.errorbar(x + (k - 1) * 0.15, v, yerr=e, color=col, marker=mk, label=lab, **_ERR)
    c = wl.constancy[("Phi", "all")]
    _band(a2, c.mean, c.mean_err, "C3", "weighted mean, wall-contact loss")
    for a, name, title in ((a1, "phi", "roughness, Eqs. (29)–(30)"), (a2, "Phi", "hardness, Eqs. (31)–(32)")):
        a.set_xticks(x, ticks, fontsize=7)
        a.set_xlabel(LABEL["wall"])
        a.set_ylabel(LABEL[name])
        a.set_title(f"Johnson–Jackson {title}\nslab next to the wall", fontsize=9)
    _legend_outside(fig, [a1, a2], ncol=3)
    return fig


# -- 4. heat flux ----------------------------------------------------------------------------------------------
def plot_heat_flux(hf: "local.HeatFluxCheck", ax=None):
    """Measured q_y(y) (slab means ± error) and q_y integrated from each wall through the energy balance (lines
    with error bands); one panel."""
    fig, (a,) = _panels(ax, 1, 1, (6.5, 4.0))
    for q, e, col, lab in ((hf.q_top, hf.q_top_err, "C1", "energy balance from the top wall"),
                           (hf.q_bot, hf.q_bot_err, "C2", "energy balance from the bottom wall")):
        a.fill_between(hf.y, q - e, q + e, color=col, alpha=0.2, lw=0)
        a.plot(hf.y, q, color=col, lw=1.2, label=lab)
    a.errorbar(hf.y, hf.qy, yerr=hf.qy_err, color="C0", marker="o", label="measured (kinetic + spin + collisional)",
               **_ERR)
    a.axhline(0.0, color="0.7", lw=0.6)
    a.set_xlabel(LABEL["y"])
    a.set_ylabel(LABEL["qy"])
    a.set_title(f"Heat flux, {hf.label}: measured vs integrated\nRMS pull top {hf.top_rms_over_err:.2f}, "
                f"bottom {hf.bot_rms_over_err:.2f}", fontsize=9)
    _legend_outside(fig, [a])
    return a


# -- 5. pairs at contact ------------------------------------------------------------------------------------------
def plot_contact_pairs(cp: "local.ContactPairs", e: float, g_eff=None, g_eff_err=None, label: str = "", ax=None):
    """Two panels against ν, per band-frame slab of the snapshots: the contact value g(σ⁺) counted in pairs,
    the stress's g_eff and the pairs' prediction of it g(σ⁺)R₂, beside Eq. (24) (at the closures' ``e``) and
    Henderson's g_c; and the approaching pairs' R₂, R₃ (1 for molecular chaos)."""
    fig, (a, b) = _panels(ax, 2, 2, (10.5, 4.6))
    ok = np.isfinite(cp.nu) & np.isfinite(cp.g_contact)
    grid = np.linspace(0.05, 0.805, 300)
    a.plot(grid, kinetic.g(grid, e), color="k", lw=1.2, label="Eq. (24), every closure")
    a.plot(grid, kinetic.g_henderson(grid), color="C1", lw=1.8, ls=(0, (1, 1)), label=r"Henderson $g_c$ alone")
    a.errorbar(cp.nu[ok], cp.g_contact[ok], xerr=cp.nu_err[ok], yerr=cp.g_contact_err[ok], color="C0", marker="o",
               label=r"$g(\sigma^+)$, pairs in snapshots", **_ERR)
    prod = cp.g_contact * cp.R2
    with np.errstate(invalid="ignore", divide="ignore"):
        prod_err = np.abs(prod) * np.hypot(cp.g_contact_err / cp.g_contact, cp.R2_err / cp.R2)
    a.errorbar(cp.nu[ok], prod[ok], yerr=prod_err[ok], color="C2", marker="s",
               label=r"$g(\sigma^+)R_2$, pairs: the stress they imply", **_ERR)
    if g_eff is not None and np.isfinite(g_eff).any():
        m = ok & np.isfinite(g_eff)
        a.errorbar(cp.nu[m], np.asarray(g_eff)[m], yerr=np.asarray(g_eff_err)[m], color="C3", marker="^",
                   label=r"$g_{\rm eff}=P^c_{yy}/[\frac{1}{2}(1+\bar e)\nu^2\theta]$, stress", **_ERR)
    a.set_yscale("log")
    a.set_xlabel(LABEL["nu"])
    a.set_ylabel(r"contact value of the pair distribution [1]")
    a.set_title("pairs at contact and the collisional pressure", fontsize=9)
    for name, color, mark, text in (("R2", "C0", "o", r"$R_2=\langle g_n^2\rangle/2T$ (pressure)"),
                                    ("R3", "C4", "D", r"$R_3=\langle|g_n|^3\rangle/[2\sqrt{2/\pi}(2T)^{3/2}]$ (loss)")):
        v, err = getattr(cp, name), getattr(cp, name + "_err")
        m = np.isfinite(cp.nu) & np.isfinite(v)
        b.errorbar(cp.nu[m], v[m], xerr=cp.nu_err[m], yerr=err[m], color=color, marker=mark, label=text, **_ERR)
    b.axhline(1.0, color="0.3", lw=0.8, ls=":", label="molecular chaos")
    b.set_xlabel(LABEL["nu"])
    b.set_ylabel("measured / molecular chaos [1]")
    b.set_title(f"normal speeds of pairs about to collide (σ ≤ r < {1 + local.pairs.SHELL:g}σ)", fontsize=9)
    if ax is None:
        seeds = ", ".join(map(str, cp.seeds))
        fig.suptitle(f"Pairs at contact, {label} (band frame; seeds {seeds}; {len(cp.times)} steady snapshots; "
                     f"{cp.slab:g}σ slabs)", fontsize=10)
    _legend_outside(fig, [a, b], ncol=3)
    return fig
