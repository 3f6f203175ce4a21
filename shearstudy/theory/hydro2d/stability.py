"""Linear stability of an x-uniform steady state to perturbations ∝ exp(i k x + s t) (docs/physics.md §11).

The state is a discrete steady state of the 1D hydro (:class:`shearstudy.theory.hydro.HydroSystem`, any model,
closure and wall constants; :func:`steady_base` finds it), i.e. a zero of the 2D residual of
:class:`~.equations.Hydro2D` on any x grid.  Linearised, the 2D finite-volume equations are
M dψ/dt = −J ψ with the Jacobian J of the steady residual and M that of the transient term.  The base is the
same in every column, so J is block-circulant: column i depends on its neighbours i ± 1 only,
(Jψ)_i = J₋ ψ_{i−1} + J₀ ψ_i + J₊ ψ_{i+1}, and ψ_i = ψ̂ e^{i k x_i} turns it into the y-grid problem

    s M ψ̂ = −L(k) ψ̂,    L(k) = J₀ + J₊ e^{i k h_x} + J₋ e^{−i k h_x},

a generalized eigenproblem of size 5 N_y (ν, u_x, u_y, θ, Π on the y cells); Π's rows are algebraic and
are eliminated, which leaves a standard eigenproblem of size 4 N_y (:func:`spectrum`).  The blocks are read off a three-column box by central finite
differences of the residual (:meth:`~.equations.Hydro2D.jacobian`), so the linearised Johnson–Jackson walls,
the closure and every flux are exactly those of the 2D and 1D solvers; h_x sets only the x discretisation
(L(k) tends to the continuum operator as k h_x → 0, with errors O((k h_x)²)).

Growth rate Re s (per 2σ/U), phase speed c = −Im s / k (units U/2, in the channel frame: the walls move at
±u_w), k in 1/σ, wavelength 2π/k in σ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from shearstudy.checks import number
from shearstudy.errors import InputError
from shearstudy.theory.hydro.equations import IDX, NV, HydroSystem
from shearstudy.theory.hydro2d.equations import Hydro2D


def steady_base(line: HydroSystem, nubar: float, theta0: float = 1.0, settings=None) -> HydroSystem:
    """Put the 1D system ``line`` into its discrete steady state of channel mean ``nubar`` (from uniform shear)."""
    from shearstudy.theory.hydro import steady_solve, uniform_state
    from shearstudy.theory.hydro.solve import Settings

    line.set_state(**uniform_state(line.y, nubar, line.height, theta0=theta0, wall_speed=line.wall_speed))
    steady_solve(line, settings or Settings(h=line.h))
    return line


@dataclass
class Operator:
    """The blocks of the linearised equations about one x-uniform state (dense, 5 N_y square).

    ``J0``, ``Jp``, ``Jm``: d(residual of column i)/d(state of column i, i + 1, i − 1); ``M`` the transient
    term's linearisation; ``hx`` the x spacing (σ) they were built with; ``line`` the 1D system of the base.
    """

    J0: np.ndarray
    Jp: np.ndarray
    Jm: np.ndarray
    M: np.ndarray
    hx: float
    line: HydroSystem

    def L(self, k: float) -> np.ndarray:
        """L(k) = J₀ + J₊ e^{i k h_x} + J₋ e^{−i k h_x} (k in 1/σ)."""
        ph = np.exp(1j * k * self.hx)
        return self.J0 + self.Jp * ph + self.Jm / ph


def operator(line: HydroSystem, hx: float = 0.5) -> Operator:
    """The linearised operator about the current (steady) state of ``line``, x spacing ``hx`` (σ)."""
    hx = number(hx, "x spacing hx", 0.0, lo_open=True, units="sigma")
    box = Hydro2D.like(line, 3 * hx, hx)
    box.set_columns(line)
    J = box.jacobian(central=True).toarray()
    n, N = NV * box.N, box.N
    J = J.reshape(NV, 3, N, NV, 3, N)

    def block(c):  # d(residual of column c)/d(state of column 0)
        return J[:, c, :, :, 0, :].reshape(n, n)

    M = box.mass_matrix().toarray().reshape(NV, 3, N, NV, 3, N)[:, 0, :, :, 0, :].reshape(n, n)
    # column 1 responds to column 0 through J₋ (its left neighbour), column 2 ≡ −1 through J₊
    return Operator(J0=block(0), Jm=block(1), Jp=block(2), M=M, hx=box.hx, line=line)


@dataclass
class Mode:
    """One eigenpair: s (per 2σ/U) and the eigenvector split into the fields on the y cells."""

    s: complex
    k: float
    vector: dict

    @property
    def growth(self) -> float:
        return float(self.s.real)

    @property
    def phase_speed(self) -> float:
        """c = −Im s / k (units U/2; NaN at k = 0)."""
        return float(-self.s.imag / self.k) if self.k else float("nan")

    def parity(self) -> float:
        """Odd fraction of the ν perturbation about the centre, ‖ν̂_odd‖²/‖ν̂‖² (1: the band is displaced —
        sinuous; 0: it is thickened and thinned — varicose)."""
        v = self.vector["nu"]
        odd = 0.5 * (v - v[::-1])
        tot = float(np.sum(np.abs(v) ** 2))
        return float(np.sum(np.abs(odd) ** 2) / tot) if tot > 0 else float("nan")


def spectrum(op: Operator, k: float, vectors: bool = False) -> list[Mode]:
    """Every eigenvalue of s M ψ̂ = −L(k) ψ̂, largest growth rate first.

    Π's rows are algebraic (M has none there): Π̂ is eliminated (Schur complement), which leaves the standard
    eigenproblem s ψ̂_a = −M_aa⁻¹ (L_aa − L_ab L_bb⁻¹ L_ba) ψ̂_a on ν, u_x, u_y, θ (M_aa is invertible for ν > 0).
    """
    N = op.line.N
    L = op.L(k)
    b = np.arange(IDX["Pi"] * N, (IDX["Pi"] + 1) * N)
    a = np.setdiff1d(np.arange(NV * N), b)
    Lbb_ba = np.linalg.solve(L[np.ix_(b, b)], L[np.ix_(b, a)])
    red = L[np.ix_(a, a)] - L[np.ix_(a, b)] @ Lbb_ba
    A = -np.linalg.solve(op.M[np.ix_(a, a)], red)
    if vectors:
        w, V = linalg.eig(A)
    else:
        w, V = linalg.eigvals(A), None
    order = np.argsort(-w.real)
    modes = []
    for i in order:
        vec = {}
        if V is not None:
            va = V[:, i]
            full = np.zeros(NV * N, complex)
            full[a] = va
            full[b] = -Lbb_ba @ va
            full = full / full[a][np.argmax(np.abs(va))]
            vec = {name: full[j * N:(j + 1) * N] for name, j in IDX.items()}
        modes.append(Mode(s=complex(w[i]), k=float(k), vector=vec))
    return modes


def dispersion(op: Operator, ks) -> dict:
    """The leading mode at each k of ``ks`` (1/σ): growth rate, phase speed, parity (arrays)."""
    ks = np.asarray(ks, float)
    if ks.ndim != 1 or ks.size == 0 or np.any(ks < 0) or not np.all(np.isfinite(ks)):
        raise InputError("wavenumbers k must be a non-empty list of finite numbers >= 0 (units 1/sigma)")
    lead = [spectrum(op, k, vectors=True)[0] for k in ks]
    return {"k": ks, "growth": np.array([m.growth for m in lead]), "phase_speed": np.array([m.phase_speed for m in lead]),
            "parity": np.array([m.parity() for m in lead]), "modes": lead}


def most_unstable(op: Operator, k_lo: float, k_hi: float, n: int = 24) -> dict:
    """The k of the largest leading growth rate in [k_lo, k_hi] (1/σ): a scan of ``n`` points, then Brent's method
    around the best; returns k, wavelength 2π/k (σ), growth and phase speed."""
    from scipy.optimize import minimize_scalar

    ks = np.linspace(k_lo, k_hi, n)
    g = np.array([spectrum(op, k)[0].s.real for k in ks])
    i = int(np.argmax(g))
    lo, hi = ks[max(i - 1, 0)], ks[min(i + 1, n - 1)]
    if hi > lo:
        res = minimize_scalar(lambda k: -spectrum(op, k)[0].s.real, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-4 * (k_hi - k_lo)})
        k = float(res.x)
    else:
        k = float(ks[i])
    m = spectrum(op, k, vectors=True)[0]
    return {"k": k, "wavelength": 2 * np.pi / k if k > 0 else float("inf"), "growth": m.growth,
            "phase_speed": m.phase_speed, "parity": m.parity(), "at_edge": i in (0, n - 1)}
