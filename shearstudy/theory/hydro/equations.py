"""The 1D hydrodynamic equations of Sec. IV as FiPy terms (Saitoh & Hayakawa 2007).

Fields of (y, t) on a uniform ``Grid1D`` over y ∈ [−Δ/2, Δ/2] (units σ):
ν, u_x, u_y, θ and the algebraic pressure Π = p(ν)θ (the inviscid part of
P_yy, kept as a fifth coupled field so that the acoustic coupling ν ↔ u_y is
implicit and the steady state has p(ν)θ = const cell by cell, as in Eq. 49).

Full model (docs/physics.md §1, the conservative form of Eqs. 25–27 with 21–23):

* mass        ∂_t ν + ∂_y(ν u_y) = 0                                         (25)
* x-momentum  ∂_t(ν u_x) + ∂_y(ν u_x u_y + P_xy) = 0,  P_xy = −(η/2)θ^½ ∂_y u_x      (26), (21)
* y-momentum  ∂_t(ν u_y) + ∂_y(ν u_y² + P_yy) = 0,  P_yy = pθ − (ξ + η/2)θ^½ ∂_y u_y (26), (21)
* temperature ∂_t(νθ/2) + ∂_y(ν u_y θ/2) = −P_xy ∂_y u_x − P_yy ∂_y u_y − ∂_y q_y − χ   (27), (22), (23)
  q_y = −κθ^½ ∂_yθ − λθ^{3/2} ∂_yν, χ of Eq. (23) expanded (docs/physics.md §1).

The temperature equation is the energy equation minus u·(momentum); it is
written with the mass flux F = ν u_y so that ∂_t(νθ) + ∂_y(Fθ) = ν D_tθ.

Reduced model (Eqs. 39–42 corrected, docs/physics.md §2, E12–E13): the same equations
without ξ, without u·∇u in the momentum equations (ν ∂_t u = −∂_y P), without
the λ term and without the ∂_y u_y part of χ.  Its θ equation multiplied by
ν/2 is the full one with those terms dropped, so in steady state (u_y = 0) the
two differ only through λ (docs/physics.md §2).

Discretisation (finite volumes, cell centres, uniform h):

* fluxes at interior faces from arithmetic means of ν, θ and central
  differences; convection terms are central (second order), with zero
  coefficient on the wall faces, so no mass crosses a wall (u_y = 0 there)
  and Σ ν h is conserved to solver tolerance;
* viscous heating is built face by face from the same face stresses as the
  momentum fluxes (half of each face's dual cell to each neighbour, the wall
  half-cell to the boundary cell), so that in steady state the discrete wall
  work equals bulk loss plus wall loss exactly (docs/physics.md §4);
* the Johnson–Jackson conditions enter as Robin sources in the boundary cells
  (:mod:`.walls`), recomputed by :meth:`HydroSystem.update` at every sweep;
* nonlinear coefficients are lagged between sweeps (Picard), except the mass
  flux ν u_y and the pressure p(ν)θ, which are Newton-linearised so that large
  implicit steps stay stable; :meth:`HydroSystem.residual` evaluates the same
  equations with the coefficients at the state itself, for Newton's method
  (:mod:`.solve`), whose zero is the sweeps' fixed point.

Units: the paper's (Eq. 19–20): lengths σ, time 2σ/U, velocity U/2,
temperature U²/8, stresses ρ_pU²/4.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("FIPY_SOLVERS", "scipy")

import numpy as np  # noqa: E402
from fipy import (CellVariable, CentralDifferenceConvectionTerm, DiffusionTerm, FaceVariable,  # noqa: E402
                  Grid1D, ImplicitSourceTerm, TransientTerm)
from fipy.tools import numerix  # noqa: E402

from shearstudy.theory import kinetic
from shearstudy.checks import number  # noqa: E402
from shearstudy.errors import InputError  # noqa: E402
from shearstudy.profiles import MAX_SLABS  # noqa: E402
import shearstudy.theory.hydro.fluxes as fluxes  # noqa: E402  (the module itself, not the package face)
from shearstudy.theory.hydro.walls import energy_wall, extrapolate_face, shear_wall  # noqa: E402

FIELDS = ("nu", "ux", "uy", "theta")


@dataclass(frozen=True)
class Model:
    """Which terms of the full set are kept (docs/physics.md §2)."""

    name: str
    bulk_viscosity: bool  # ξ in P_yy and in the u_y viscous heating
    momentum_advection: bool  # u·∇u in (26)
    with_lambda: bool  # λ θ^{3/2} ∂_y ν in q_y (22)
    chi_compression: bool  # −(3/8)(1−e²)ν²gθ ∂_y u_y in χ (23)

    @classmethod
    def get(cls, name: str) -> "Model":
        models = {"full": FULL, "reduced": REDUCED}
        if name not in models:
            raise InputError(f"model must be one of {sorted(models)}, got {name!r}")
        return models[name]


FULL = Model("full", bulk_viscosity=True, momentum_advection=True, with_lambda=True, chi_compression=True)
REDUCED = Model("reduced", bulk_viscosity=False, momentum_advection=False, with_lambda=False, chi_compression=False)


class CouplingTerm(ImplicitSourceTerm):
    """S·ψ kept implicit whatever the sign of S.

    FiPy's :class:`ImplicitSourceTerm` moves a source of the "destabilising"
    sign to the right-hand side (explicit).  For a cross-coupling (Π ← θ, ν;
    u_y ← Π at the walls) that would lag the coupling between sweeps, which is
    exactly what the Newton linearisation must avoid.
    """

    def _getWeight(self, var, transientGeomCoeff=None, diffusionGeomCoeff=None):
        shape = numerix.shape(self._getGeomCoeff(var))
        return {"diagonal": numerix.ones(shape), "old value": numerix.zeros(var.shape, "d"),
                "b vector": numerix.zeros(var.shape, "d"), "new value": numerix.zeros(var.shape, "d")}


WALL_PASSES = 60  # fixed-point passes of the scalar wall conditions (converged to 1e-14)
IDX = {"nu": 0, "ux": 1, "uy": 2, "theta": 3, "Pi": 4}
NV = 5


class HydroSystem:
    """The coupled FiPy system for one channel.

    The five fields are the components of one vector ``CellVariable``
    (``var``; order ν, u_x, u_y, θ, Π) and the equations are one vector
    equation of five FiPy terms with matrix coefficients (row = equation,
    column = field): building five terms per sweep instead of 5 × 24 blocks
    of the ``&``-coupled form is what keeps a sweep at a few milliseconds.

    Parameters
    ----------
    height : channel width Δ (units σ).
    h : target grid spacing (units σ); the mesh has N = round(Δ/h) ≥ 4 cells
        and spacing exactly Δ/N (attribute ``h``).
    e : restitution coefficient (checked by :func:`kinetic.check_e`).
    model : "full" or "reduced" (or a :class:`Model`).
    closure, closure_params : the constitutive relations (:func:`kinetic.get_closure`, docs/closures.md),
        default the paper's Table I and Eq. (23).
    phi, Phi : wall roughness φ and hardness Φ, Eqs. (29)–(32) (paper 0.20, 0.24).
    wall_speed : top wall speed (units U/2); the bottom wall moves at −wall_speed.
    """

    def __init__(self, height: float, h: float, e: float, model="full", phi: float = 0.2,
                 Phi: float = 0.24, wall_speed: float = 1.0, closure="paper", closure_params=None):
        self.e = kinetic.check_e(e)
        self.model = model if isinstance(model, Model) else Model.get(model)
        self.closure = kinetic.get_closure(closure, closure_params)
        self.height = number(height, "channel height Delta", 0.0, lo_open=True, units="sigma")
        h = number(h, "grid spacing h", self.height / MAX_SLABS, units=f"sigma; at most {MAX_SLABS} cells across Delta = {self.height:g}")
        phi, Phi = number(phi, "wall roughness phi", 0.0), number(Phi, "wall hardness Phi", 0.0)
        self.N = max(4, int(round(self.height / h)))
        self.h = self.height / self.N
        self.phi, self.Phi, self.wall_speed = float(phi), float(Phi), float(wall_speed)
        self.mesh = Grid1D(nx=self.N, dx=self.h) + ((-0.5 * self.height,),)
        self.y = np.asarray(self.mesh.cellCenters[0])
        self.y_edges = np.asarray(self.mesh.faceCenters[0])
        m, N = self.mesh, self.N
        init = np.zeros((NV, N))
        init[IDX["nu"]], init[IDX["theta"]] = 0.1, 1.0
        self.var = CellVariable(mesh=m, name="nu,ux,uy,theta,Pi", elementshape=(NV,), value=init, hasOld=True)
        # matrix coefficients, refreshed by update() (row = equation, column = field)
        self.C = CellVariable(mesh=m, elementshape=(NV, NV), value=0.0)  # transient
        self.V = FaceVariable(mesh=m, elementshape=(1, NV, NV), value=0.0)  # convection (face "velocities")
        self.D = FaceVariable(mesh=m, elementshape=(NV, NV), value=0.0)  # diffusion
        self.S = CellVariable(mesh=m, elementshape=(NV, NV), value=0.0)  # implicit sources
        self.b = CellVariable(mesh=m, elementshape=(NV,), value=0.0)  # explicit sources
        #: extra explicit sources (one array per equation, in the docs/physics.md §1 form) — manufactured solutions
        self.forcing = {k: np.zeros(N) for k in FIELDS}
        #: extra momentum / heat flux into the gas at the (bottom, top) walls, added to Eqs. (29), (31) (manufactured solutions)
        self.wall_forcing = {"ux": [0.0, 0.0], "theta": [0.0, 0.0]}
        self.wall = {}  # last ShearWall / EnergyWall per wall, and face values
        self._theta_wall = None
        self.chi_cells = np.zeros(N)
        self.last_residual = float("nan")
        self._jacobian = None  # steady Jacobian of the last Newton step (reused by the next, solve.py)
        # time discretisation (set by the stepper): ∂_t Q ≈ [a0 (Q − Q°) − hist]/dt;
        # a0 = 1, hist = 0 is backward Euler, else variable-step BDF2
        self.a0 = 1.0
        self.hist = np.zeros((NV, N))
        # Eqs. (25)–(27) (docs/physics.md §1) / (39)–(42) (docs/physics.md §2) as one vector equation:
        #   ∂_t(C ψ) + ∂_y(V ψ) = ∂_y(D ∂_y ψ) + S ψ + b
        self.equation = (TransientTerm(coeff=self.C, var=self.var)
                         + CentralDifferenceConvectionTerm(coeff=self.V, var=self.var)
                         == DiffusionTerm(coeff=(self.D,), var=self.var)
                         + CouplingTerm(coeff=self.S, var=self.var) + self.b)

    # -- fields -----------------------------------------------------------------
    def field(self, name: str) -> np.ndarray:
        """Current values of one field (ν, u_x, u_y, θ or Π) on the cell centres (a copy)."""
        return np.array(self.var.value[IDX[name]])

    def old(self, name: str) -> np.ndarray:
        return np.array(self.var.old.value[IDX[name]])

    def set_state(self, nu, ux, uy, theta):
        """Set the fields (arrays on the cell centres :attr:`y`, or scalars); resets the wall values and Π."""
        val = np.zeros((NV, self.N))
        for name, v in (("nu", nu), ("ux", ux), ("uy", uy), ("theta", theta)):
            val[IDX[name]] = np.broadcast_to(np.asarray(v, float), (self.N,))
        val[IDX["Pi"]] = kinetic.p(val[0], self.e) * val[3]
        self.var.setValue(val)
        self.var.updateOld()
        self._theta_wall = None

    def state(self) -> dict:
        """Copy of the fields as numpy arrays (ν, u_x, u_y, θ, Π) and the wall temperatures."""
        v = np.array(self.var.value)
        out = {name: v[i] for name, i in IDX.items()}
        out["theta_wall"] = None if self._theta_wall is None else tuple(self._theta_wall)
        return out

    def restore(self, s: dict):
        self.var.setValue(np.array([s[name] for name in IDX]))
        self._theta_wall = None if s["theta_wall"] is None else list(s["theta_wall"])

    def update_old(self):
        self.var.updateOld()

    def conserved_change(self, new: dict, old: dict) -> np.ndarray:
        """Q(new) − Q(old) of the transient term of each row (ν; νu or ν Δu in the reduced model; νθ)."""
        out = np.zeros((NV, self.N))
        out[0] = new["nu"] - old["nu"]
        for i, k in ((1, "ux"), (2, "uy")):
            if self.model.momentum_advection:
                out[i] = new["nu"] * new[k] - old["nu"] * old[k]
            else:
                out[i] = new["nu"] * (new[k] - old[k])
        out[3] = new["nu"] * new["theta"] - old["nu"] * old["theta"]
        return out

    # -- coefficients, recomputed at every sweep ------------------------------
    def faces(self, val=None) -> dict:
        """Face values of ν, θ, u_y at the state ``val`` (default: current): interior means, wall ν extrapolated,
        wall θ = the boundary-cell θ (the starting guess that :meth:`assemble` iterates to the Robin condition)."""
        val = np.asarray(self.var.value if val is None else val, float)
        nu, th, uy = val[IDX["nu"]], val[IDX["theta"]], val[IDX["uy"]]
        nf = np.empty(self.N + 1)
        tf = np.empty(self.N + 1)
        nf[1:-1] = 0.5 * (nu[1:] + nu[:-1])
        tf[1:-1] = 0.5 * (th[1:] + th[:-1])
        # wall ν by second-order extrapolation, kept inside (0, ν_c) (docs/physics.md §3)
        for f, P, Q in ((0, 0, 1), (-1, -1, -2)):
            nf[f] = extrapolate_face(nu[Q], nu[P], 0.5 * nu[P], nu[P] + 0.5 * (kinetic.NU_C - nu[P]))
        tf[0], tf[-1] = th[0], th[-1]
        uyf = np.zeros(self.N + 1)  # u_y = 0 on the walls (Eq. 38)
        uyf[1:-1] = 0.5 * (uy[1:] + uy[:-1])
        return {"nu": nf, "theta": tf, "uy": uyf}

    def update(self):
        """Recompute every lagged coefficient and the Johnson–Jackson Robin sources from the current fields."""
        a = self.assemble()
        self.C.setValue(a["C"])
        self.V.setValue(a["V"])
        self.D.setValue(a["D"])
        self.S.setValue(a["S"])
        self.b.setValue(a["b"])
        self.wall = a["wall"]
        self.chi_cells = a["chi"]
        self._theta_wall = a["theta_wall"]
        self._Dy = a["Dy"]

    def assemble(self, val=None, transient=True) -> dict:
        """Coefficients of ∂_t(Cψ) + ∂_y(Vψ) = ∂_y(D∂_yψ) + Sψ + b at the state ``val`` (NV × N; default: current).

        Pure numpy and a function of ``val`` alone (plus the old level and the
        BDF2 history when ``transient``): :meth:`update` hands the arrays to
        FiPy, :meth:`residual` assembles the same finite-volume equations in
        numpy for Newton's method.
        """
        e, h, mdl, N = self.e, self.h, self.model, self.N
        iN, iX, iY, iT, iP = (IDX[k] for k in ("nu", "ux", "uy", "theta", "Pi"))
        val = np.asarray(self.var.value if val is None else val, float)
        nu, ux, uy, th, Pi = val
        fv = self.faces(val)
        nf, tf, uyf = fv["nu"], fv["theta"], fv["uy"]
        inner = np.ones(N + 1)
        inner[[0, -1]] = 0.0
        C = np.zeros((NV, NV, N))
        V = np.zeros((1, NV, NV, N + 1))
        D = np.zeros((NV, NV, N + 1))
        S = np.zeros((NV, NV, N))
        b = np.zeros((NV, N))
        for k in FIELDS:
            b[IDX[k]] += self.forcing[k]
        b[iT] *= 2.0  # the θ row is the temperature equation ×2

        # transient ∂_t(Cψ): with ν at the new level, ν(u − u°) + u°(ν − ν°) = νu − ν°u° exactly
        if transient:
            C[iN, iN] = 1.0
            for i, name in ((iX, "ux"), (iY, "uy"), (iT, "theta")):
                C[i, i] = nu
                if mdl.momentum_advection or i == iT:  # reduced model: ν ∂_t u (docs/physics.md §2)
                    C[i, iN] = self.old(name)

        # Eq. (25): mass flux F = ν̄ ū_y, Newton-linearised ν̄* ū + ū* ν̄ − ν̄* ū*; the convection term is on
        # the left, so the −ν̄* ū* part enters the right-hand side b as +∂_y F* (before the fix it had the
        # wrong sign, i.e. a mass flux 3νu_y in transients; the manufactured solution found it)
        F = nf * uyf * inner
        V[0, iN, iN] = uyf * inner
        V[0, iN, iY] = nf * inner
        b[iN] += np.diff(F) / h
        # advection of u (full model only) and θ with the mass flux (docs/physics.md §1)
        for i in ((iX, iY, iT) if mdl.momentum_advection else (iT,)):
            V[0, i, i] = F
        # pressure flux Π̄ in the u_y equation (Eq. 26, P_yy = Π − viscous)
        V[0, iY, iP] = inner

        # face transport coefficients of Eqs. (21)-(22), shared with the 2D hydro (fluxes.py); the closure's
        # coefficients are evaluated once per face (Eq. 24 included), cf.  Reduced model: normal = shear,
        # (η/2)θ^½ (Eq. 41 corrected, docs/physics.md §2), no λ (E12)
        cf = self.closure.coefficients(nf, e)
        tr = fluxes.transport(nf, tf, e, cf, mdl)
        Dx, Dy, K, Lam = tr.shear, tr.normal, tr.conduction, tr.dufour
        D[iX, iX] = Dx * inner  # wall faces: Robin sources instead
        D[iY, iY] = Dy * inner  # wall faces: u_y = 0, source below
        D[iT, iT] = 2.0 * K * inner

        # gradients at faces: interior central, wall faces one-sided to the face value
        dux, duy, dnu = np.zeros(N + 1), np.zeros(N + 1), np.zeros(N + 1)
        dux[1:-1] = np.diff(ux) / h
        duy[1:-1] = np.diff(uy) / h
        dnu[1:-1] = np.diff(nu) / h
        duy[0], duy[-1] = uy[0] / (0.5 * h), -uy[-1] / (0.5 * h)
        dnu[0], dnu[-1] = (nu[0] - nf[0]) / (0.5 * h), (nf[-1] - nu[-1]) / (0.5 * h)

        # Johnson–Jackson walls (29)–(32): Robin sources in the boundary cells (walls.py)
        th_wall, wall = [], {}
        wall_model = replace(mdl, bulk_viscosity=False)  # the passes need shear, conduction, λ; normal once after
        for f, P, n_out in ((0, 0, -1.0), (-1, -1, 1.0)):
            U_w = n_out * self.wall_speed
            cw = self.closure.coefficients(nf[f], e)  # at the wall face (ν fixed, θ iterated below)
            # the wall θ is implicit in the conditions through θ^½ (κ, λ at the face): iterate the scalar
            # condition to convergence, so that the wall values are a function of the cell values alone
            for _ in range(WALL_PASSES):
                tw = fluxes.transport(nf[f], tf[f], e, cw, wall_model)
                Dx[f], K[f] = tw.shear, tw.conduction
                if mdl.with_lambda:
                    Lam[f] = tw.dufour
                w = 0 if n_out < 0 else 1
                sw = shear_wall(nf[f], tf[f], ux[P], U_w, Dx[f], h, e, self.phi, self.wall_forcing["ux"][w])
                L_w = Lam[f] * n_out * dnu[f]  # λθ^{3/2} ∂_nν along the outward normal
                ew = energy_wall(nf[f], tf[f], th[P], U_w - sw.u_face, K[f], L_w, h, e, self.phi, self.Phi,
                                       self.wall_forcing["theta"][w])
                t_new = max(ew.theta_face, 1e-12)
                done = abs(t_new - tf[f]) <= 1e-14 * t_new
                tf[f] = t_new
                if done:
                    break
            Dy[f] = fluxes.transport(nf[f], tf[f], e, cw, mdl).normal if mdl.bulk_viscosity else Dx[f]
            S[iX, iX, P] -= sw.c_eff / h
            b[iX, P] += (sw.c_eff * U_w + sw.f_exp) / h
            dux[f] = n_out * (sw.u_face - ux[P]) / (0.5 * h)
            S[iT, iT, P] -= 2.0 * ew.q_imp / h
            b[iT, P] += 2.0 * ew.q_exp / h
            th_wall.append(max(ew.theta_face, 1e-12))
            wall["bottom" if n_out < 0 else "top"] = {"shear": sw, "energy": ew, "nu": nf[f], "theta": tf[f]}
            # wall pressure Π_P + ½(Π_P − Π_{P∓1}) on the boundary cell: implicit part and lagged correction
            S[iY, iP, P] -= n_out / h
            b[iY, P] -= n_out * 0.5 * (Pi[P] - Pi[P - int(n_out)]) / h

        # u_y = 0 on the walls: viscous normal stress D_w (0 − u_P)/(h/2) through the wall face
        S[iY, iY, 0] -= 2.0 * Dy[0] / h**2
        S[iY, iY, -1] -= 2.0 * Dy[-1] / h**2

        # viscous heating −P_xy ∂_y u_x − (P_yy − pθ) ∂_y u_y face by face: each face's dual cell is
        # h/2 on either side (wall faces: the half cell), Eq. (27)
        Wf = fluxes.heating(tr, duy, dux, 0.0, 0.0)  # n = y, t = x, ∂_x = 0
        b[iT] += 2.0 * 0.5 * (Wf[:-1] + Wf[1:])
        # λ part of −∂_y q_y at interior faces (Eq. 22); the wall faces are in the Robin source
        b[iT] -= 2.0 * np.diff(-Lam * dnu * inner) / h
        # compression work −pθ ∂_y u_y and loss χ (Eq. 23, or the closure's), implicit in θ; the shear
        # rate at the cell (mean of its faces) matters to the ``ekt`` loss only
        divu = np.diff(uyf) / h
        cc = self.closure.coefficients(nu, e)
        pc = cc.p
        chi = self.closure.chi(cc, th, divu if mdl.chi_compression else 0.0, 0.5 * (dux[:-1] + dux[1:]))
        S[iT, iT] += -2.0 * pc * divu - 2.0 * chi / th

        # Π = p(ν)θ (Table I, Eq. 21), Newton: 0 = −Π + p*θ + θ*p'*(ν − ν*), p' = α' (docs/physics.md §4)
        dp = cc.dp
        S[iP, iP] = -1.0
        S[iP, iT] = pc
        S[iP, iN] = th * dp
        b[iP] = -th * dp * nu

        if transient:
            b += self.hist
            C *= self.a0
        return {"C": C, "V": V, "D": D, "S": S, "b": b, "wall": wall, "chi": chi, "theta_wall": th_wall, "Dy": Dy}

    def residual(self, val=None, dt=None) -> np.ndarray:
        """Finite-volume residual (NV × N, per cell, units of the rows × h) of the equations at ``val``.

        The same assembly as FiPy's (central convection and diffusion fluxes at
        the faces, sources × cell volume) from the :meth:`assemble` coefficients
        *evaluated at val*, so its zero is the fixed point of the sweeps.
        ``dt`` None: the steady equations (no transient, no BDF2 history);
        else the implicit step of size dt from the old level.
        """
        val = np.asarray(self.var.value if val is None else val, float)
        a = self.assemble(val, transient=dt is not None)
        h = self.h
        mid = 0.5 * (val[:, 1:] + val[:, :-1])  # central face values, interior faces
        grad = np.diff(val, axis=1) / h
        flux = np.zeros((NV, self.N + 1))
        flux[:, 1:-1] = (np.einsum("ijf,jf->if", a["V"][0][:, :, 1:-1], mid)
                         - np.einsum("ijf,jf->if", a["D"][:, :, 1:-1], grad))
        r = np.diff(flux, axis=1) - h * (np.einsum("ijc,jc->ic", a["S"], val) + a["b"])
        if dt is not None:
            old = np.asarray(self.var.old.value, float)
            r += h * np.einsum("ijc,jc->ic", a["C"], val - old) / dt
        return r

    # -- diagnostics ----------------------------------------------------------
    def mass(self) -> float:
        """∫ν dy over the channel (units σ): Σ ν h."""
        return float(np.sum(self.field("nu")) * self.h)

    def at_centre(self, name: str) -> float:
        """Field at y = 0 (middle cell, or mean of the two middle cells)."""
        v = self.field(name)
        n = self.N
        return float(v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2]))

    def wall_stresses(self) -> dict:
        """Stresses on the top wall implied by the solution (units ρ_pU²/4).

        p = P_yy at the wall face (Π extrapolated, plus the viscous part with
        u_y = 0 on the wall), τ = P_xy at the wall = −(x-momentum flux into the
        gas) (negative for shear with u_w = +1 on top), and u_x on both wall faces.
        """
        self.update()
        Pi, uy = self.field("Pi"), self.field("uy")
        P_top = 1.5 * Pi[-1] - 0.5 * Pi[-2] + self._Dy[-1] * uy[-1] / (0.5 * self.h)
        top, bot = self.wall["top"], self.wall["bottom"]
        return {"p": float(P_top), "tau": float(-top["shear"].flux_in),
                "ux_wall": [float(bot["shear"].u_face), float(top["shear"].u_face)]}


STENCIL = 5  # cells c−2 … c+2 enter the residual of cell c (wall extrapolation, λ term, wall pressure)


def steady_jacobian(sys: HydroSystem, val, r0=None, rel: float = 1e-7):
    """d(steady residual)/dψ at ``val`` by coloured finite differences (sparse CSC, unknowns ordered field-major).

    The residual of a cell depends on cells at most ``STENCIL // 2`` away, so
    NV × STENCIL residual evaluations give every column.
    """
    from scipy import sparse

    val = np.asarray(val, float)
    N = sys.N
    r0 = sys.residual(val) if r0 is None else r0
    rows, cols, data = [], [], []
    half = STENCIL // 2
    cells = np.arange(N)
    scale = np.maximum(np.abs(val), 1e-3)
    scale[IDX["ux"]] = np.maximum(np.abs(val[IDX["ux"]]), 1e-2)
    scale[IDX["uy"]] = 1e-2
    for j in range(NV):
        for c0 in range(STENCIL):
            pert = cells[c0::STENCIL]
            if pert.size == 0:
                continue
            d = rel * scale[j, pert]
            v = val.copy()
            v[j, pert] += d
            dr = (sys.residual(v) - r0)
            for k, c in enumerate(pert):
                lo, hi = max(0, c - half), min(N, c + half + 1)
                blk = dr[:, lo:hi] / d[k]
                ii, cc = np.nonzero(blk)
                rows.append(ii * N + lo + cc)
                cols.append(np.full(ii.size, j * N + c))
                data.append(blk[ii, cc])
    return sparse.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(NV * N, NV * N))


def transient_jacobian(sys: HydroSystem, val, dt: float):
    """d/dψ of h·a0·[Q(ψ) − Q(ψ°)]/dt, the transient part of :meth:`HydroSystem.residual` (sparse, diagonal blocks)."""
    from scipy import sparse

    val = np.asarray(val, float)
    N, f = sys.N, sys.h * sys.a0 / dt
    old = np.asarray(sys.var.old.value, float)
    nu = val[IDX["nu"]]
    rows, cols, data = [], [], []

    def put(i, j, v):
        rows.append(i * N + np.arange(N))
        cols.append(j * N + np.arange(N))
        data.append(np.broadcast_to(f * v, (N,)))

    put(0, 0, 1.0)
    for i, k in ((1, "ux"), (2, "uy"), (3, "theta")):
        put(i, i, nu)
        if sys.model.momentum_advection or k == "theta":
            put(i, 0, val[i])
        else:  # ν (u − u°)
            put(i, 0, val[i] - old[i])
    return sparse.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(NV * N, NV * N))
