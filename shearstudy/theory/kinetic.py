"""Kinetic theory of a 2D granular gas (Saitoh & Hayakawa 2007, Sec. III) with selectable closures.

Pure numpy/scipy, vectorised over the area fraction ν.  Everything is in the
paper's dimensionless units (Eqs. 19–20): lengths σ, time 2σ/U, velocity U/2,
temperature θ = 8T/U², stresses ρ_pU²/4, heat flux ρ_pU³/8, energy loss rate
ρ_pU³/(8σ), with ρ_p = 4m/(πσ²).

Where the printed paper is wrong, the code follows ``docs/physics.md`` and cites
its erratum number (E#) or section (§) next to the equation; the closures other
than the paper's are derived in ``docs/closures.md``.

Closures (:data:`CLOSURES`, :func:`get_closure`): ``paper`` (Table I with E4,
Eq. 23 as printed), ``enskog`` (2D Enskog / Jenkins–Richman for smooth disks:
E3, E5, E6 corrected), ``garzo-dufty`` (Garzó & Dufty 1999 at d = 2, first Sonine),
``ekt`` (``enskog`` with Jenkins' correlation length in the loss) and
``measured-cooling`` (``paper`` with the loss scaled by the measured
homogeneous-cooling ratio of :mod:`shearstudy.calibration`).
:func:`coefficients` evaluates every coefficient of a closure in one pass.

The coefficient functions do *not* range-check ν: they are the inner loop of the
steady solver and of the FiPy model.  Entry points call :func:`check_nu` /
:func:`check_e` (or :func:`coefficients` with ``check=True``).  Outside (0, ν_c)
g(ν) is meaningless (it diverges at ν_c and turns negative above it, docs/physics.md §3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import expit

from shearstudy.errors import InputError
from shearstudy.theory.closure_names import CLOSURES, EKT_C  # noqa: F401  (names and defaults, numpy-free)
from shearstudy.theory.closure_names import PARAMS as _PARAMS

# Eq. (24): radial distribution function constants
NU_C = 0.82  # random close packing of the fitted g_f (g diverges here)
NU_0 = 0.7006  # centre of the logistic switch from g_c to g_f
M_0 = 0.0111  # width of the logistic switch

SQRT_2PI = np.sqrt(2.0 * np.pi)
SQRT_PI_2 = np.sqrt(0.5 * np.pi)
ETA0 = SQRT_2PI / 8.0  # η and κ of dilute elastic disks in the paper's scaling (docs/physics.md §3)


# -- parameter guards ---------------------------------------------------------
def check_e(e) -> float:
    """Return ``e`` as a float; raise :class:`InputError` unless 0 < e ≤ 1 (restitution coefficient)."""
    try:
        value = float(e)
    except (TypeError, ValueError):
        raise InputError(f"restitution coefficient e = {e!r} is not a number; allowed: 0 < e <= 1") from None
    if not 0.0 < value <= 1.0:
        raise InputError(f"restitution coefficient e = {value!r} is outside the allowed range 0 < e <= 1")
    return value


def check_nu(nu) -> np.ndarray:
    """Return ``nu`` as a float array; raise :class:`InputError` unless every 0 < ν < ν_c = 0.82."""
    arr = np.asarray(nu, dtype=float)
    bad = ~((arr > 0.0) & (arr < NU_C))
    if np.any(bad):
        worst = float(arr[bad].ravel()[0])
        raise InputError(f"area fraction nu = {worst!r} is outside the allowed range 0 < nu < nu_c = {NU_C}")
    return arr


# -- radial distribution function, Eq. (24) ----------------------------------
def _switch(nu):
    """Logistic weight 1/(1 + exp[−(ν − ν₀)/m₀]) of Eq. (24), overflow-free."""
    return expit((nu - NU_0) / M_0)


def _nu2_gc(nu):
    """ν² g_c(ν) with Henderson's g_c = (1 − 7ν/16)/(1 − ν)² (Eq. 24)."""
    return nu * nu * (1.0 - 7.0 * nu / 16.0) / (1.0 - nu) ** 2


def _dnu2_gc(nu):
    """d(ν² g_c)/dν, analytic."""
    return (2.0 * nu - 21.0 * nu * nu / 16.0) / (1.0 - nu) ** 2 + 2.0 * nu * nu * (1.0 - 7.0 * nu / 16.0) / (1.0 - nu) ** 3


def _nu2_gf(nu, e):
    """ν² g_f(ν) with g_f = [(1+e) ν (√(ν_c/ν) − 1)]⁻¹ (Eq. 24), i.e. (1+e)νg_f = 1/(√(ν_c/ν) − 1)."""
    q = np.sqrt(NU_C / nu)
    return nu / ((1.0 + e) * (q - 1.0))


def _dnu2_gf(nu, e):
    """d(ν² g_f)/dν = (3q/2 − 1)/[(1+e)(q − 1)²], q = √(ν_c/ν)."""
    q = np.sqrt(NU_C / nu)
    return (1.5 * q - 1.0) / ((1.0 + e) * (q - 1.0) ** 2)


def nu2g(nu, e):
    """ν² g(ν), Eq. (24), the combination that appears in every collisional term."""
    nu = np.asarray(nu, dtype=float)
    s = _switch(nu)
    return _nu2_gc(nu) + (_nu2_gf(nu, e) - _nu2_gc(nu)) * s


def nu2g_and_derivative(nu, e):
    """(ν²g, d(ν²g)/dν) in one pass, analytic (Eq. 24 differentiated; ~10⁵ near ν = 0.81, docs/physics.md §3).

    With S the logistic, ν²g = ν²g_c (1 − S) + ν²g_f S and S' = S(1 − S)/m₀.
    """
    nu = np.asarray(nu, dtype=float)
    s = _switch(nu)
    c, f = _nu2_gc(nu), _nu2_gf(nu, e)
    return c + (f - c) * s, _dnu2_gc(nu) * (1.0 - s) + _dnu2_gf(nu, e) * s + (f - c) * s * (1.0 - s) / M_0


def g(nu, e):
    """Radial distribution function at contact g(ν), Eq. (24) (dimensionless).

    g = g_c + (g_f − g_c)/(1 + exp[−(ν − ν₀)/m₀]) with ν_c = 0.82, ν₀ = 0.7006,
    m₀ = 0.0111; the logistic is :func:`scipy.special.expit` (docs/physics.md §3).
    """
    nu = np.asarray(nu, dtype=float)
    return nu2g(nu, e) / (nu * nu)


def g_henderson(nu):
    """Henderson's g_c(ν) = (1 − 7ν/16)/(1 − ν)² alone, the branch of Eq. (24) below the switch at ν₀
    (dimensionless).  Eq. (24) leaves it for the dense fit g_f, which diverges at ν_c = 0.82; the local
    constitutive test draws g_c beside Eq. (24) so that a measured contact value can tell the two apart
    (docs/physics.md §8)."""
    nu = np.asarray(nu, dtype=float)
    return _nu2_gc(nu) / (nu * nu)


def dnu2g(nu, e):
    """d(ν² g)/dν, analytic (see :func:`nu2g_and_derivative`)."""
    return nu2g_and_derivative(nu, e)[1]


# -- Table I (Jenkins & Richman), the ``paper`` closure ------------------------
# Each coefficient has a private form taking ν²g (and d(ν²g)/dν) already computed, so that
# Eq. (24) is evaluated once per node; :func:`coefficients` is the public one-pass evaluator.
def _p(nu, n2g, e):
    return 0.5 * (nu + (1.0 + e) * n2g)


def _xi(n2g, e):
    return (1.0 + e) * n2g / SQRT_2PI


def _eta(nu, n2g, e):
    a = 7.0 - 3.0 * e
    return SQRT_PI_2 * (nu * nu / n2g / a + (1.0 + e) * (3.0 * e + 1.0) * nu / (4.0 * a)
                        + ((1.0 + e) * (3.0 * e - 1.0) / (8.0 * a) + 1.0 / np.pi) * (1.0 + e) * n2g)


def _kappa(nu, n2g, e):
    b = 19.0 - 15.0 * e
    return SQRT_2PI * (nu * nu / n2g / ((1.0 + e) * b) + 3.0 * (2.0 * e * e + e + 1.0) * nu / (8.0 * b)
                       + (9.0 * (1.0 + e) * (2.0 * e - 1.0) / (32.0 * b) + 0.5 / np.pi) * (1.0 + e) * n2g)


def _lam(nu, n2g, dn2g, e):
    pre = -SQRT_PI_2 * 3.0 * e * (1.0 - e) / (16.0 * (19.0 - 15.0 * e))
    return pre * (4.0 * nu * nu / n2g + 3.0 * (1.0 + e) * nu) * dn2g / nu


def _dalpha(dn2g, e):
    return 0.5 + 0.5 * (1.0 + e) * dn2g


def _table_paper(nu, n2g, dn2g, e):
    """Table I as printed, with κ's prefactor √(2π) (docs/physics.md §3, E4): (ξ, η, κ, λ)."""
    return _xi(n2g, e), _eta(nu, n2g, e), _kappa(nu, n2g, e), _lam(nu, n2g, dn2g, e)


# -- 2D Enskog for smooth inelastic disks, the ``enskog`` closure ----------------
# Derivation in docs/closures.md §2.  In units of the dilute elastic values (η₀* = κ₀* = √(2π)/8 in the
# paper's scaling) the 2D Enskog coefficients without the cooling-rate corrections (Jenkins & Richman,
# Phys. Fluids 28, 3485 (1985), smooth-disk limit; the d = 2 first-Sonine Enskog solution) are
#   η/η₀* = 8[1 − ¼(1+e)(1−3e)νg][1 + ½(1+e)νg]/[(1+e)(7−3e)g] + (4/π)(1+e)ν²g,
#   κ/κ₀* = 8[1 + ⅜(1+e)²(2e−1)νg][1 + ¾(1+e)νg]/[(1+e)(19−15e)g] + (2/π)(1+e)ν²g,
# while Table I has 4/[(7−3e)g] for the first term of η (E6: a factor 2/(1+e) short) and (4/π) for the
# collisional term of κ (E5: twice the Enskog value).  p, ξ and λ are the Enskog ones in Table I already.
def _eta_enskog(nu, n2g, e):
    g = n2g / (nu * nu)
    G = nu * g  # ν g(ν)
    kinetic = 8.0 * (1.0 - 0.25 * (1.0 + e) * (1.0 - 3.0 * e) * G) * (1.0 + 0.5 * (1.0 + e) * G)
    kinetic = kinetic / ((1.0 + e) * (7.0 - 3.0 * e) * g)
    return ETA0 * (kinetic + 4.0 / np.pi * (1.0 + e) * n2g)


def _kappa_enskog(nu, n2g, e):
    g = n2g / (nu * nu)
    G = nu * g
    kinetic = 8.0 * (1.0 + 0.375 * (1.0 + e) ** 2 * (2.0 * e - 1.0) * G) * (1.0 + 0.75 * (1.0 + e) * G)
    kinetic = kinetic / ((1.0 + e) * (19.0 - 15.0 * e) * g)
    return ETA0 * (kinetic + 2.0 / np.pi * (1.0 + e) * n2g)


def _table_enskog(nu, n2g, dn2g, e):
    return _xi(n2g, e), _eta_enskog(nu, n2g, e), _kappa_enskog(nu, n2g, e), _lam(nu, n2g, dn2g, e)


# -- Garzó & Dufty (1999) in d = 2, first Sonine approximation, the ``garzo-dufty`` closure -------
def sonine_a2(e) -> float:
    """Fourth cumulant a₂ of the 2D homogeneous cooling state, first Sonine approximation (dimensionless).

    a₂ = 16(1−e)(1−2e²)/[9 + 24d − (41 − 8d)e + 30e²(1−e)] at d = 2 (van Noije & Ernst, Granular Matter
    1, 57 (1998); Garzó & Dufty, PRE 59, 5895 (1999), where c = 2a₂ for d = 3): 16(1−e)(1−2e²)/(57 − 25e +
    30e²(1−e)).  Zero at e = 1 and at e = 1/√2; about −0.03 at e = 0.85.
    """
    return 16.0 * (1.0 - e) * (1.0 - 2.0 * e * e) / (57.0 - 25.0 * e + 30.0 * e * e * (1.0 - e))


def _gd_parts(nu, n2g, dn2g, e):
    """The reduced Garzó–Dufty coefficients at d = 2 (docs/closures.md §3): η*, γ*, κ*, μ*, ζ*, a₂.

    Starred quantities are in GD's units: η/η₀, κ/κ₀, nμ/(Tκ₀), ζ/ν₀ with ν₀ = nT/η₀; g plays χ.
    """
    a2 = sonine_a2(e)
    g = n2g / (nu * nu)
    G = nu * g
    dlng = nu * dn2g / n2g - 2.0  # ν ∂_ν ln g, from d(ν²g)/dν = ν g (2 + ν ∂_ν ln g)
    zeta = 0.5 * g * (1.0 - e * e) * (1.0 + 3.0 * a2 / 16.0)
    nu_eta = g * (7.0 - 3.0 * e) * (1.0 + e) * (1.0 - a2 / 32.0) / 8.0
    nu_kappa = 0.5 * (1.0 + e) * g * (0.5 + 15.0 / 8.0 * (1.0 - e) + (7.0 - 3.0 * e) * a2 / 256.0)
    eta_k = (1.0 - 0.25 * (1.0 + e) * (1.0 - 3.0 * e) * G) / (nu_eta - 0.5 * zeta)
    gamma = 8.0 / np.pi * (1.0 + e) * nu * nu * g * (1.0 - a2 / 16.0)
    eta = eta_k * (1.0 + 0.5 * (1.0 + e) * G) + 0.5 * gamma
    kappa_k = 0.5 * (1.0 + 2.0 * a2 + 0.375 * G * (1.0 + e) ** 2 * (2.0 * e - 1.0 + a2 * (1.0 + e)))
    kappa_k = kappa_k / (nu_kappa - 2.0 * zeta)
    kappa = kappa_k * (1.0 + 0.75 * (1.0 + e) * G) + 2.0 / np.pi * (1.0 + e) * nu * nu * g * (1.0 + 7.0 * a2 / 16.0)
    mu_k = ((1.0 + dlng) * zeta * kappa_k + 0.5 * a2
            + 0.375 * G * (1.0 + 0.5 * dlng) * (1.0 + e) * (e * (e - 1.0) + a2 / 6.0 * (14.0 - 3.0 * e + 3.0 * e * e)))
    mu_k = 2.0 * mu_k / (2.0 * nu_kappa - 3.0 * zeta)
    mu = mu_k * (1.0 + 0.75 * (1.0 + e) * G)
    return {"eta": eta, "gamma": gamma, "kappa": kappa, "mu": mu, "zeta": zeta, "a2": a2}


def _table_gd(nu, n2g, dn2g, e):
    """GD's coefficients in the paper's normalisation (docs/closures.md §3): (ξ, η, κ, λ).

    η = (√(2π)/8) η* (η multiplies D̂, so it is 2μ), ξ = (√(2π)/16) γ*, κ = (√(2π)/8) κ*,
    λ = (√(2π)/8) μ*/ν (GD write −μ∇n, the paper −λθ^{3/2}∇ν, and ∇n/n = ∇ν/ν).
    """
    c = _gd_parts(nu, n2g, dn2g, e)
    return 0.5 * ETA0 * c["gamma"], ETA0 * c["eta"], ETA0 * c["kappa"], ETA0 * c["mu"] / nu


# -- closures ------------------------------------------------------------------


@dataclass(frozen=True)
class Closure:
    """A named set of constitutive relations for p, ξ, η, κ, λ and the loss χ (docs/closures.md).

    Build one with :func:`get_closure`.  ``cooling_ratio`` is the measured homogeneous-cooling rate over
    Eq. (23) (``measured-cooling`` only, read from :mod:`shearstudy.calibration`), ``c`` the
    correlation-length coefficient of ``ekt``, ``mu`` the friction whose calibration was read.
    """

    name: str = "paper"
    c: float | None = None
    mu: float | None = None
    cooling_ratio: float | None = None
    fits: tuple | None = field(default=None, repr=False)  # dem-calibrated: ((name, RatioFit), ...)

    @property
    def params(self) -> dict:
        """The closure's parameters as given (JSON-ready)."""
        return {k: getattr(self, k) for k in _PARAMS[self.name]}

    def describe(self) -> str:
        extra = ", ".join(f"{k} = {v:g}" for k, v in self.params.items())
        return self.name + (f" ({extra})" if extra else "")

    def _table(self):
        return {"paper": _table_paper, "measured-cooling": _table_paper, "enskog": _table_enskog,
                "ekt": _table_enskog, "garzo-dufty": _table_gd, "dem-calibrated": _table_enskog}[self.name]

    def loss_factors(self, e) -> tuple[float, float]:
        """Prefactors of the two terms of Eq. (23) relative to the print: (θ^{3/2} term, ∂_y u_y term).

        paper 1, 1; enskog and ekt (at L = σ) 2, 2 (docs/physics.md §3, E3); garzo-dufty 2(1 + 3a₂/16), 2
        (docs/closures.md §3: ζ⁽⁰⁾ with the Sonine correction, ζ_U at Enskog level); measured-cooling
        the calibration ratio for both.
        """
        if self.name == "paper":
            return 1.0, 1.0
        if self.name == "measured-cooling":
            return self.cooling_ratio, self.cooling_ratio
        if self.name == "garzo-dufty":
            return 2.0 * (1.0 + 3.0 * sonine_a2(e) / 16.0), 2.0
        return 2.0, 2.0

    def coefficients(self, nu, e) -> "Coefficients":
        """:class:`Coefficients` at ν (no range check: see :func:`coefficients`)."""
        nu = np.asarray(nu, dtype=float)
        n2g, dn2g = nu2g_and_derivative(nu, e)
        xi_, eta_, kappa_, lam_ = self._table()(nu, n2g, dn2g, e)
        homog, compression = self.loss_factors(e)
        p_, dp_ = _p(nu, n2g, e), _dalpha(dn2g, e)
        if self.name == "dem-calibrated":  # docs/closures.md §7: enskog times the measured ratios
            r = dict(self.fits)
            rp = r["p"](nu)
            p_, dp_ = p_ * rp, dp_ * rp + p_ * r["p"].derivative(nu)
            eta_ = eta_ * r["eta"](nu)
            homog = compression = 2.0 * r["loss"](nu)
            # Eq. (22)'s κ and λ: enskog's times the ratios measured in sheared channels, where the calibration
            # holds them for this law (docs/closures.md §7); otherwise enskog's
            if "kappa" in r:
                kappa_ = kappa_ * r["kappa"](nu)
            if "lam" in r:
                lam_ = lam_ * r["lam"](nu)
        return Coefficients(nu=nu, e=float(e), closure=self.name, g=n2g / (nu * nu), nu2g=n2g, dnu2g=dn2g,
                            p=p_, dp=dp_, xi=xi_, eta=eta_, kappa=kappa_, lam=lam_,
                            loss_base=_xi(n2g, e), chi_factor=homog, chi_u_factor=compression, model=self)

    def reduction(self, c: "Coefficients", shear_ratio=None):
        """Factor multiplying the loss for the correlation length of ``ekt`` (1 for every other closure).

        ``ekt`` (docs/closures.md §4, after Jenkins, Phys. Fluids 18, 103307 (2006)): the Enskog loss is
        divided by L/σ = max(1, c R/R_u), R = |∂_y u_x|/θ^½ the local shear rate over the thermal speed
        (``shear_ratio``, paper units) and R_u = [4(1−e²)ν²g/(√(2π) η)]^½ the value at which viscous
        heating balances the Enskog loss in uniform shear.  ``shear_ratio`` None means R = 0 (L = σ).
        """
        if self.name != "ekt" or shear_ratio is None:
            return 1.0
        R_u = np.sqrt(4.0 * (1.0 - c.e * c.e) * c.nu2g / (SQRT_2PI * c.eta))
        ratio = np.abs(np.asarray(shear_ratio, dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            L = np.where(R_u > 0.0, self.c * ratio / np.where(R_u > 0.0, R_u, 1.0), 1.0)
        return 1.0 / np.maximum(1.0, L)

    def chi(self, c: "Coefficients", theta, duy=0.0, dux=None, cooling=1.0):
        """Loss rate χ at the state (θ, ∂_y u_y, ∂_y u_x) from precomputed coefficients (units ρ_pU³/(8σ)).

        χ = cooling · [f (1−e²)/√(2π) ν²g θ^{3/2} − f_U (3/8)(1−e²) ν²g θ ∂_y u_y] · r, Eq. (23) expanded
        (docs/physics.md §1) with (f, f_U) of :meth:`loss_factors` and r of :meth:`reduction`
        (R = |∂_y u_x|/θ^½; ``dux`` is needed by ``ekt`` only).
        """
        e = c.e
        if np.ndim(c.chi_factor) == 0 and c.chi_factor == c.chi_u_factor:
            k = cooling * c.chi_factor
            out = k * (1.0 - e * e) * c.nu2g * theta * (np.sqrt(theta) / SQRT_2PI - 0.375 * duy)
        else:
            out = cooling * (1.0 - e * e) * c.nu2g * theta * (c.chi_factor * np.sqrt(theta) / SQRT_2PI
                                                               - c.chi_u_factor * 0.375 * duy)
        if self.name == "ekt" and dux is not None:
            out = out * self.reduction(c, np.abs(dux) / np.sqrt(theta))
        return out


@dataclass(frozen=True)
class Coefficients:
    """Every constitutive coefficient at ν in one pass (paper units, :func:`coefficients`).

    Arrays shaped like ``nu``: ``g`` (Eq. 24), ``nu2g`` = ν²g, ``dnu2g`` = d(ν²g)/dν, ``p`` = α (Table I,
    P_yy = pθ at rest, ρ_pU²/4 per θ), ``dp`` = α′ = dp/dν (docs/physics.md §4, E15), ``xi``, ``eta``
    (multiplies D̂: twice the usual viscosity), ``kappa``, ``lam`` (Eqs. 21–22; stresses ρ_pU²/4, heat flux
    ρ_pU³/8 per θ^½ or θ^{3/2} and unit gradients), ``loss_base`` = (1+e)ν²g/√(2π) (so that the printed
    Eq. (23) at u_y = 0 is (1−e)·loss_base·θ^{3/2}).  Scalars: ``chi_factor`` and ``chi_u_factor``, the
    prefactors of the θ^{3/2} and ∂_y u_y terms of the loss relative to Eq. (23) as printed (1 for
    ``paper``, 2 for ``enskog``); ``closure`` its name, ``model`` the :class:`Closure`.
    """

    nu: np.ndarray
    e: float
    closure: str
    g: np.ndarray
    nu2g: np.ndarray
    dnu2g: np.ndarray
    p: np.ndarray
    dp: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    kappa: np.ndarray
    lam: np.ndarray
    loss_base: np.ndarray
    chi_factor: float
    chi_u_factor: float
    model: Closure = field(repr=False, compare=False, default=None)

    def as_dict(self) -> dict:
        """The arrays under the CLI's names (``lambda`` for λ) plus ``closure`` and ``chi_factor``."""
        return {"nu": self.nu, "g": self.g, "p": self.p, "xi": self.xi, "eta": self.eta, "kappa": self.kappa,
                "lambda": self.lam, "closure": self.closure, "chi_factor": self.chi_factor}


def _friction(closure: str, params: dict, of_what: str, allowed: str) -> float:
    """The friction μ a measured closure is read at (``closure_params["mu"]``), as a number, or a one-line
    InputError: ``of_what`` says whose friction it is, ``allowed`` what the measurements hold."""
    if "mu" not in params:
        raise InputError(f"closure '{closure}' needs closure_params={{'mu': MU}}, MU the friction {of_what} "
                         "(0 or the paper's 0.2)")
    try:
        return float(params["mu"])
    except (TypeError, ValueError):
        raise InputError(f"{closure} friction mu = {params['mu']!r} is not a number; allowed: {allowed}") from None


def get_closure(closure="paper", closure_params=None) -> Closure:
    """The :class:`Closure` named ``closure`` (one of :data:`CLOSURES`), or ``closure`` itself if it is one.

    ``closure_params``: ``{"mu": μ}`` for ``measured-cooling`` (required: the friction of the DEM whose
    homogeneous-cooling ratio to read, 0 or a value the calibration holds), ``{"c": c}`` for ``ekt``
    (default :data:`EKT_C`).  The cooling ratio is read from :func:`shearstudy.calibration.load` here.
    """
    if isinstance(closure, Closure):
        if closure_params:
            raise InputError("closure_params must not be given with a Closure object (it carries its own)")
        return closure
    if closure is None:
        closure = "paper"
    if not isinstance(closure, str) or closure not in CLOSURES:
        raise InputError(f"closure = {closure!r} is not known; allowed: {', '.join(CLOSURES)}")
    params = dict(closure_params or {})
    unknown = sorted(set(params) - set(_PARAMS[closure]))
    if unknown:
        allowed = ", ".join(_PARAMS[closure]) or "none"
        raise InputError(f"closure_params {unknown} do not apply to closure {closure!r}; allowed: {allowed}")
    if closure == "ekt":
        c = params.get("c", EKT_C)
        try:
            c = float(c)
        except (TypeError, ValueError):
            c = float("nan")
        if not (c > 0.0 and np.isfinite(c)):
            raise InputError(f"ekt correlation coefficient c = {params.get('c')!r} must be a positive number")
        return Closure("ekt", c=c)
    if closure == "measured-cooling":
        from shearstudy import calibration
        from shearstudy.errors import ShearstudyError

        mu = _friction(closure, params, "of the measured homogeneous cooling",
                       "a friction the calibration measured (0 or 0.2)")
        try:
            ratio = float(calibration.load().cooling_ratio(mu).value)
        except ShearstudyError as exc:
            raise InputError(f"measured-cooling friction mu = {mu:g} has no measured cooling ratio ({exc}); "
                             "allowed: a friction the calibration measured (0 or 0.2)") from None
        return Closure("measured-cooling", mu=mu, cooling_ratio=ratio)
    if closure == "dem-calibrated":
        from shearstudy import calibration
        from shearstudy.errors import ShearstudyError

        mu = _friction(closure, params, "of the contact law whose homogeneous shear was measured", "0 or 0.2")
        try:
            fits = calibration.closure_fits(mu)
        except ShearstudyError as exc:
            raise InputError(f"dem-calibrated friction mu = {params['mu']!r}: {exc}") from None
        return Closure("dem-calibrated", mu=mu, fits=tuple(sorted(fits.items())))
    return _SIMPLE[closure]


_SIMPLE = {name: Closure(name) for name in ("paper", "enskog", "garzo-dufty")}


def coefficients(nu, e, closure="paper", closure_params=None, check=True) -> Coefficients:
    """All coefficients at ν in one pass, as a frozen :class:`Coefficients` (paper units).

    ``check`` (default): ν must be in (0, ν_c) and 0 < e ≤ 1 (:class:`InputError` otherwise); the
    solvers pass ``check=False`` in their inner loops.  ``closure`` is a name of :data:`CLOSURES` or a
    :class:`Closure` (docs/closures.md).
    """
    model = get_closure(closure, closure_params)
    if check:
        e = check_e(e)
        nu = check_nu(nu)
    return model.coefficients(nu, e)


# -- single coefficients (public forms; no range check) ------------------------
def p(nu, e):
    """Pressure function p(ν) = ν[1 + (1+e)νg]/2 (Table I, every closure); P_yy = p(ν)θ at rest, units ρ_pU²/4."""
    nu = np.asarray(nu, dtype=float)
    return _p(nu, nu2g(nu, e), e)


def xi(nu, e, closure="paper", closure_params=None):
    """Bulk viscosity ξ(ν) (Table I: (1+e)ν²g/√(2π); see :func:`coefficients` for the closures)."""
    return get_closure(closure, closure_params).coefficients(nu, e).xi


def eta(nu, e, closure="paper", closure_params=None):
    """Shear viscosity η(ν); multiplies D̂ (Eq. 16), so it is twice the usual viscosity (docs/physics.md).

    Table I: η = √(π/2) [ g⁻¹/(7−3e) + (1+e)(3e+1)ν/(4(7−3e)) + ((1+e)(3e−1)/(8(7−3e)) + 1/π)(1+e)ν²g ].
    """
    return get_closure(closure, closure_params).coefficients(nu, e).eta


def kappa(nu, e, closure="paper", closure_params=None):
    """Heat conductivity κ(ν) (Table I with the prefactor √(2π), not √2·π: docs/physics.md §3, E4).

    κ = √(2π) [ g⁻¹/((1+e)(19−15e)) + 3(2e²+e+1)ν/(8(19−15e))
               + (9(1+e)(2e−1)/(32(19−15e)) + 1/(2π))(1+e)ν²g ].
    """
    return get_closure(closure, closure_params).coefficients(nu, e).kappa


def lam(nu, e, closure="paper", closure_params=None):
    """Density-gradient heat conductivity λ(ν) (Table I); zero at e = 1.

    λ = −√(π/2) 3e(1−e)/(16(19−15e)) [4g⁻¹ + 3(1+e)ν] ν⁻¹ d(ν²g)/dν.
    """
    return get_closure(closure, closure_params).coefficients(nu, e).lam


# -- steady-state helpers (Sec. V) ---------------------------------------------
def alpha(nu, e):
    """α(ν) = ν[1 + (1+e)νg]/2, so that θ = p/α in the steady state (Eq. 49).

    The paper prints α = 2/{ν[1+(1+e)νg]}, which is inverted (docs/physics.md §4, E14).
    It equals the Table I pressure function p(ν).
    """
    return p(nu, e)


def dalpha(nu, e):
    """α'(ν) = 1/2 + r d(ν²g)/dν with r = (1+e)/2 (Eq. 51, r undefined in the paper: docs/physics.md §4, E15)."""
    return _dalpha(dnu2g(nu, e), e)


# -- 1D fluxes, Eqs. (21)–(23) with ∂_x = 0 (docs/physics.md §1) -------------------
def _coeffs(nu, e, coeffs, closure=None, closure_params=None):
    return coeffs if coeffs is not None else get_closure(closure, closure_params).coefficients(nu, e)


def P_xy(nu, theta, dux, e, coeffs=None):
    """Shear stress P_xy = −(η/2) θ^½ ∂_y u_x (Eq. 21, docs/physics.md §1), units ρ_pU²/4.

    ``coeffs``: precomputed :class:`Coefficients` at ``nu`` (any closure); default the paper's.
    """
    return -0.5 * _coeffs(nu, e, coeffs).eta * np.sqrt(theta) * dux


def P_yy(nu, theta, duy, e, coeffs=None):
    """Normal stress P_yy = pθ − (ξ + η/2) θ^½ ∂_y u_y (Eq. 21, docs/physics.md §1), units ρ_pU²/4."""
    c = _coeffs(nu, e, coeffs)
    return c.p * theta - (c.xi + 0.5 * c.eta) * np.sqrt(theta) * duy


def q_y(nu, theta, dtheta, dnu, e, with_lambda=True, coeffs=None):
    """Heat flux q_y = −κ θ^½ ∂_yθ − λ θ^{3/2} ∂_yν (Eq. 22, docs/physics.md §1), units ρ_pU³/8.

    ``with_lambda=False`` drops the λ term (the reduced model, docs/physics.md §2, E12).
    """
    c = _coeffs(nu, e, coeffs)
    sq = np.sqrt(theta)
    flux = -c.kappa * sq * dtheta
    if with_lambda:
        flux = flux - c.lam * theta * sq * dnu
    return flux


def chi(nu, theta, duy, e, cooling=1.0, closure="paper", closure_params=None, dux=None, coeffs=None):
    """Collisional energy loss rate, Eq. (23) expanded (docs/physics.md §1), units ρ_pU³/(8σ).

    ``paper``: χ = cooling · [(1−e²)/√(2π) ν²g θ^{3/2} − (3/8)(1−e²) ν²g θ ∂_y u_y]; ``cooling`` = 1 is the
    paper's Eq. (18), half the 2D Enskog cooling rate (docs/physics.md §3, E3).  Other closures scale the
    two terms (:meth:`Closure.loss_factors`; ``ekt`` also needs the shear rate ``dux``, docs/closures.md §4);
    ``cooling`` multiplies whatever the closure gives.
    """
    c = _coeffs(nu, e, coeffs, closure, closure_params)
    return c.model.chi(c, theta, duy, dux, cooling)


# -- Johnson–Jackson walls, Eqs. (29)–(32) (docs/physics.md §5, E7–E11) ------------------
def jj_shear(nu, theta, slip, e, phi):
    """Wall shear traction, Eqs. (29)–(30): −n·P·t = (π/4) φ ν g θ^½ |u_sl| (units ρ_pU²/4).

    The π/4 of Eq. (29) (from m = πρ_pσ²/4) is kept; φ is the roughness
    (the paper fits φ = 0.20 with its discrete form, docs/physics.md §5).  At the top
    wall (u_w = +1) this equals −P_xy with slip = 1 − u_x.
    """
    return 0.25 * np.pi * phi * nu2g(nu, e) / nu * np.sqrt(theta) * np.abs(slip)


def jj_energy(nu, theta, slip, e, phi, Phi):
    """Heat flux into the gas through a wall, Eqs. (31)–(32): (π/4) ν g θ^½ [φ u_sl² − Φ θ] (units ρ_pU³/8).

    Slip heating (φ u_sl², from −u_sl·P·n) minus the inelastic wall loss
    Γ = (π/4) Φ ν g θ^{3/2}; both π/4 prefactors of (29)/(32) are kept.  At the
    top wall it equals −q_y (docs/physics.md §5, E7–E11); Φ is the hardness (paper: 0.24).
    """
    return 0.25 * np.pi * nu2g(nu, e) / nu * np.sqrt(theta) * (phi * slip * slip - Phi * theta)
