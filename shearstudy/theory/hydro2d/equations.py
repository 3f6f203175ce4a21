"""The 2D (x, y) hydrodynamic equations of Sec. IV on a FiPy ``PeriodicGrid2DLeftRight`` (Saitoh & Hayakawa 2007).

Fields ν, u_x, u_y, θ and Π = p(ν)θ of (x, y), periodic in x over the box length L, between the
Johnson–Jackson walls at y = ±Δ/2.  The equations are those of :mod:`shearstudy.theory.hydro` with the
x-derivatives kept (docs/physics.md §11): Eqs. (25)–(27) in conservative form with the 2D stress and heat
flux of Eqs. (21)–(22),

* mass        ∂_t ν + ∇·(ν u) = 0
* momentum    ∂_t(ν u) + ∇·(ν u u + P) = 0                 (reduced model: ν ∂_t u + ∇·P = 0)
* temperature ∂_t(νθ) + ∇·(ν u θ) = 2[−P : ∇u − ∇·q − χ]   (P : ∇u = pθ∇·u + the viscous part)

Discretisation: the 1D hydro's finite volumes in every column (cell centres, uniform h across, the same
wall treatment of :mod:`shearstudy.theory.hydro.walls` per column), and the same central finite volumes
along x (uniform h_x, periodic).  Every flux is built from :mod:`shearstudy.theory.hydro.fluxes`, the one
set the 1D assembly uses: face means of ν, θ, u; normal gradients by central differences across the face;
tangential gradients at a face as the mean of the two cells' central differences (at the walls, of the
wall-face values: u_y = 0, u_x the Johnson–Jackson slip value).  The viscous heating is carried face by face
(:func:`~shearstudy.theory.hydro.fluxes.heating`), half of each face to either neighbour, as in 1D.

On an x-uniform state every x-flux difference vanishes and the residual is the 1D one
(:meth:`shearstudy.theory.hydro.HydroSystem.residual`) column by column; a test checks that a 2D run from
an x-uniform state stays on the 1D solution.

The equations are solved by Newton's method on :meth:`Hydro2D.residual` with a coloured finite-difference
Jacobian (:meth:`Hydro2D.jacobian`), as the 1D hydro's default solver; FiPy supplies the mesh
(:attr:`Hydro2D.mesh`) and the :class:`fipy.CellVariable` views of the fields (:meth:`Hydro2D.variables`).

Units: the paper's (Eqs. 19–20): lengths σ, time 2σ/U, velocity U/2, temperature U²/8, stresses ρ_pU²/4.
"""

from __future__ import annotations

import os
from dataclasses import replace

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("FIPY_SOLVERS", "scipy")

import numpy as np  # noqa: E402

from shearstudy.checks import number  # noqa: E402
from shearstudy.errors import InputError  # noqa: E402
from shearstudy.theory import kinetic  # noqa: E402
import shearstudy.theory.hydro.fluxes as fluxes  # noqa: E402  (the module itself, not the package face)
from shearstudy.theory.hydro.equations import IDX, NV, WALL_PASSES, HydroSystem  # noqa: E402
from shearstudy.theory.hydro.walls import energy_wall, extrapolate_face, shear_wall  # noqa: E402

X_STENCIL = 1  # a cell's residual depends on the columns i-1 .. i+1
Y_STENCIL = 2  # ... and on the rows j-2 .. j+2 (wall extrapolation, wall pressure), as in 1D


class Hydro2D:
    """The 2D channel: an (NV, N_x, N_y) state and its finite-volume residual.

    Parameters
    ----------
    length : box length L along x (σ), periodic.
    hx : target spacing along x (σ); N_x = max(3, round(L/hx)) columns, spacing exactly L/N_x (``hx``).
    height, h, e, model, phi, Phi, wall_speed, closure, closure_params : as :class:`~shearstudy.theory.hydro.HydroSystem`
        (whose checks they pass through: ``self.line`` is the 1D system of one column, with the same y grid).
    """

    def __init__(self, length: float, hx: float, height: float, h: float, e: float, model="full", phi: float = 0.2,
                 Phi: float = 0.24, wall_speed: float = 1.0, closure="paper", closure_params=None):
        self.line = HydroSystem(height, h, e, model=model, phi=phi, Phi=Phi, wall_speed=wall_speed, closure=closure,
                                closure_params=closure_params)
        ln = self.line
        self.e, self.model, self.closure = ln.e, ln.model, ln.closure
        self.height, self.h, self.N = ln.height, ln.h, ln.N
        self.phi, self.Phi, self.wall_speed = ln.phi, ln.Phi, ln.wall_speed
        self.length = number(length, "box length L", 0.0, lo_open=True, units="sigma")
        hx = number(hx, "grid spacing hx", 0.0, self.length / 3, lo_open=True,
                    units=f"sigma; at least 3 columns along L = {self.length:g}")
        self.Nx = max(3, int(round(self.length / hx)))
        self.hx = self.length / self.Nx
        self.x = self.hx * (np.arange(self.Nx) + 0.5)
        self.y = ln.y
        self.val = np.zeros((NV, self.Nx, self.N))
        self.old = None
        self._mesh = None

    @classmethod
    def like(cls, line: HydroSystem, length: float, hx: float) -> "Hydro2D":
        """A 2D box of length ``length`` (σ) with the physics and y grid of the 1D system ``line``."""
        return cls(length, hx, line.height, line.h, line.e, model=line.model, phi=line.phi, Phi=line.Phi,
                   wall_speed=line.wall_speed, closure=line.closure)

    def set_columns(self, line: HydroSystem):
        """Every column the state of the 1D system ``line`` (same y grid), Π included."""
        if line.N != self.N:
            raise InputError(f"the 1D system has {line.N} cells across, the 2D one {self.N}")
        self.val[:] = np.asarray(line.var.value, float)[:, None, :]

    # -- geometry and state -----------------------------------------------------------------------------
    @property
    def mesh(self):
        """The FiPy ``PeriodicGrid2DLeftRight`` of the box, x ∈ [0, L), y ∈ [−Δ/2, Δ/2] (cell ids run along x first)."""
        if self._mesh is None:
            from fipy import PeriodicGrid2DLeftRight

            self._mesh = PeriodicGrid2DLeftRight(nx=self.Nx, ny=self.N, dx=self.hx, dy=self.h) + ((0.0,), (-0.5 * self.height,))
        return self._mesh

    def variables(self) -> dict:
        """The fields as FiPy ``CellVariable`` s on :attr:`mesh` (copies)."""
        from fipy import CellVariable

        return {name: CellVariable(mesh=self.mesh, name=name, value=self.val[i].T.ravel()) for name, i in IDX.items()}

    def set_state(self, nu, ux, uy, theta):
        """Set the fields (arrays (N_x, N_y), or (N_y,) profiles repeated along x, or scalars); Π = p(ν)θ."""
        shape = (self.Nx, self.N)
        for name, v in (("nu", nu), ("ux", ux), ("uy", uy), ("theta", theta)):
            self.val[IDX[name]] = np.broadcast_to(np.asarray(v, float), shape)
        self.val[IDX["Pi"]] = kinetic.p(self.val[0], self.e) * self.val[3]

    def field(self, name: str) -> np.ndarray:
        return np.array(self.val[IDX[name]])

    def mass(self, val=None) -> float:
        """∫∫ν dx dy (σ²)."""
        v = self.val if val is None else val
        return float(np.sum(v[0]) * self.hx * self.h)

    def momentum_x(self, val=None) -> float:
        """∫∫ν u_x dx dy (units σ² U/2; times ρ_p, the x-momentum of the box)."""
        v = self.val if val is None else val
        return float(np.sum(v[0] * v[1]) * self.hx * self.h)

    def conserved(self, val) -> np.ndarray:
        """Q of the transient term of each row: ν, νu (ν u in the reduced model, whose rows are ν ∂_t u), νθ, 0."""
        nu = val[0]
        Q = np.zeros_like(val)
        Q[0] = nu
        Q[1], Q[2] = (nu * val[1], nu * val[2]) if self.model.momentum_advection else (val[1], val[2])
        Q[3] = nu * val[3]
        return Q

    def transient_change(self, val, old) -> np.ndarray:
        """Q(val) − Q(old) row by row; the reduced model's momentum rows are ν (u − u°) (as in 1D)."""
        out = self.conserved(val) - self.conserved(old)
        if not self.model.momentum_advection:
            out[1:3] = val[0] * (val[1:3] - old[1:3])
        return out

    # -- the residual -----------------------------------------------------------------------------------
    def residual(self, val=None, dt=None, old=None, a0: float = 1.0, hist=None, wall_out: dict | None = None):
        """Finite-volume residual (NV, N_x, N_y) of the equations at ``val`` (units of the 1D rows × h).

        ``dt`` None: the steady equations; else the implicit step of size dt from ``old`` (default
        :attr:`old`), ∂_t Q ≈ [a0 (Q − Q°) − hist·dt]/dt (a0 = 1, hist = 0: backward Euler; else BDF2).
        ``wall_out``: filled with the per-column wall quantities (``flux_in`` of x-momentum and ``heat_in``,
        ``loss`` per wall, and the bulk loss χ per cell).
        """
        val = self.val if val is None else np.asarray(val, float)
        e, h, hx, mdl, N = self.e, self.h, self.hx, self.model, self.N
        clo = self.closure
        nu, ux, uy, th, Pi = val
        Nx = self.Nx
        inner = np.ones(N + 1)
        inner[[0, -1]] = 0.0

        # -- y faces (N_x, N+1): values as in the 1D faces() -------------------------------------------------
        nf = np.empty((Nx, N + 1))
        tf = np.empty((Nx, N + 1))
        nf[:, 1:-1] = 0.5 * (nu[:, 1:] + nu[:, :-1])
        tf[:, 1:-1] = 0.5 * (th[:, 1:] + th[:, :-1])
        for f, P, Q in ((0, 0, 1), (-1, -1, -2)):
            nf[:, f] = extrapolate_face(nu[:, Q], nu[:, P], 0.5 * nu[:, P], nu[:, P] + 0.5 * (kinetic.NU_C - nu[:, P]))
        tf[:, 0], tf[:, -1] = th[:, 0], th[:, -1]
        uyf = np.zeros((Nx, N + 1))
        uyf[:, 1:-1] = 0.5 * (uy[:, 1:] + uy[:, :-1])
        uxf = np.zeros((Nx, N + 1))
        uxf[:, 1:-1] = 0.5 * (ux[:, 1:] + ux[:, :-1])
        cf = clo.coefficients(nf, e)
        tr = fluxes.transport(nf, tf, e, cf, mdl)
        dux, duy, dnu, dth = (np.zeros((Nx, N + 1)) for _ in range(4))
        dux[:, 1:-1] = np.diff(ux, axis=1) / h
        duy[:, 1:-1] = np.diff(uy, axis=1) / h
        dnu[:, 1:-1] = np.diff(nu, axis=1) / h
        dth[:, 1:-1] = np.diff(th, axis=1) / h
        duy[:, 0], duy[:, -1] = uy[:, 0] / (0.5 * h), -uy[:, -1] / (0.5 * h)
        dnu[:, 0], dnu[:, -1] = (nu[:, 0] - nf[:, 0]) / (0.5 * h), (nf[:, -1] - nu[:, -1]) / (0.5 * h)

        # -- Johnson–Jackson walls (29)–(32), column by column with the 1D conditions (walls.py) ---------------
        r = np.zeros_like(val)
        wall_model = replace(mdl, bulk_viscosity=False)
        walls = {}
        for f, P, n_out in ((0, 0, -1.0), (-1, -1, 1.0)):
            U_w = n_out * self.wall_speed
            cw = clo.coefficients(nf[:, f], e)
            tfw = tf[:, f].copy()
            for _ in range(WALL_PASSES):
                tw = fluxes.transport(nf[:, f], tfw, e, cw, wall_model)
                sw = shear_wall(nf[:, f], tfw, ux[:, P], U_w, tw.shear, h, e, self.phi)
                L_w = tw.dufour * n_out * dnu[:, f] if mdl.with_lambda else 0.0
                ew = energy_wall(nf[:, f], tfw, th[:, P], U_w - sw.u_face, tw.conduction, L_w, h, e, self.phi, self.Phi)
                t_new = np.maximum(ew.theta_face, 1e-12)
                done = bool(np.all(np.abs(t_new - tfw) <= 1e-14 * t_new))
                tfw = t_new
                if done:
                    break
            tf[:, f] = tfw
            tr.shear[:, f], tr.conduction[:, f] = tw.shear, tw.conduction
            if mdl.with_lambda:
                tr.dufour[:, f] = tw.dufour
            if mdl.bulk_viscosity:
                tr.normal[:, f] = fluxes.transport(nf[:, f], tfw, e, cw, mdl).normal
            uxf[:, f] = sw.u_face
            dux[:, f] = n_out * (sw.u_face - ux[:, P]) / (0.5 * h)
            # x-momentum and heat into the gas through the wall (the 1D Robin sources)
            r[1, :, P] -= sw.flux_in
            r[3, :, P] -= 2.0 * (ew.q_exp - ew.q_imp * th[:, P])
            walls["bottom" if n_out < 0 else "top"] = {"flux_in": sw.flux_in, "heat_in": ew.q_exp - ew.q_imp * th[:, P],
                                                       "loss": ew.B * ew.theta_face}

        # tangential (x) derivatives: cell-centred central differences; at y faces the mean of the two cells,
        # at the walls the difference of the wall-face values (u_y = 0 there)
        def ddx_cells(a):
            return (np.roll(a, -1, axis=0) - np.roll(a, 1, axis=0)) / (2.0 * hx)

        dxux_c, dxuy_c = ddx_cells(ux), ddx_cells(uy)
        dxux_f = np.empty((Nx, N + 1))
        dxuy_f = np.zeros((Nx, N + 1))
        dxux_f[:, 1:-1] = 0.5 * (dxux_c[:, 1:] + dxux_c[:, :-1])
        dxuy_f[:, 1:-1] = 0.5 * (dxuy_c[:, 1:] + dxuy_c[:, :-1])
        dxux_f[:, 0], dxux_f[:, -1] = ddx_cells(uxf[:, 0]), ddx_cells(uxf[:, -1])

        # -- y-face fluxes ----------------------------------------------------------------------------------
        Fy = nf * uyf * inner  # mass flux, zero through the walls (Eq. 38)
        Pxy_y, Pyy_v = fluxes.traction(tr, duy, dux, dxuy_f, dxux_f)  # n = y, t = x
        qy = fluxes.heat_flux(tr, dth, dnu)
        flux_y = np.zeros((4, Nx, N + 1))
        flux_y[0] = Fy
        adv = mdl.momentum_advection
        flux_y[1] = (Fy * uxf if adv else 0.0) + Pxy_y * inner
        Pi_f = np.zeros((Nx, N + 1))
        Pi_f[:, 1:-1] = 0.5 * (Pi[:, 1:] + Pi[:, :-1])
        Pi_f[:, 0] = 1.5 * Pi[:, 0] - 0.5 * Pi[:, 1]
        Pi_f[:, -1] = 1.5 * Pi[:, -1] - 0.5 * Pi[:, -2]
        flux_y[2] = (Fy * uyf if adv else 0.0) + Pi_f + Pyy_v
        thf = np.zeros((Nx, N + 1))
        thf[:, 1:-1] = tf[:, 1:-1]
        flux_y[3] = Fy * thf + 2.0 * qy * inner  # wall heat: the Robin source above
        Wy = fluxes.heating(tr, duy, dux, dxuy_f, dxux_f)

        # -- x-face fluxes (face i+1/2 between columns i and i+1) -------------------------------------------
        def right(a):
            return np.roll(a, -1, axis=0)

        nxf, txf = 0.5 * (nu + right(nu)), 0.5 * (th + right(th))
        uxx, uyx, Pix = 0.5 * (ux + right(ux)), 0.5 * (uy + right(uy)), 0.5 * (Pi + right(Pi))
        cfx = clo.coefficients(nxf, e)
        trx = fluxes.transport(nxf, txf, e, cfx, mdl)
        dx = {k: (right(a) - a) / hx for k, a in (("ux", ux), ("uy", uy), ("nu", nu), ("th", th))}
        dyux_c = np.diff(uxf, axis=1) / h  # cell-centred ∂_y from the y-face values
        dyuy_c = np.diff(uyf, axis=1) / h
        dyux_x, dyuy_x = 0.5 * (dyux_c + right(dyux_c)), 0.5 * (dyuy_c + right(dyuy_c))
        Fx = nxf * uxx
        Pyx_x, Pxx_v = fluxes.traction(trx, dx["ux"], dx["uy"], dyux_x, dyuy_x)  # n = x, t = y
        qx = fluxes.heat_flux(trx, dx["th"], dx["nu"])
        flux_x = np.zeros((4, Nx, N))
        flux_x[0] = Fx
        flux_x[1] = (Fx * uxx if adv else 0.0) + Pix + Pxx_v
        flux_x[2] = (Fx * uyx if adv else 0.0) + Pyx_x
        flux_x[3] = Fx * txf + 2.0 * qx
        Wx = fluxes.heating(trx, dx["ux"], dx["uy"], dyux_x, dyuy_x)

        # -- divergences and sources ------------------------------------------------------------------------
        r[:4] += np.diff(flux_y, axis=2) + (h / hx) * (flux_x - np.roll(flux_x, 1, axis=1))
        divu = np.diff(uyf, axis=1) / h + (uxx - np.roll(uxx, 1, axis=0)) / hx
        cc = clo.coefficients(nu, e)
        chi = clo.chi(cc, th, divu if mdl.chi_compression else 0.0, 0.5 * (dux[:, :-1] + dux[:, 1:]))
        W = 0.5 * (Wy[:, :-1] + Wy[:, 1:]) + 0.5 * (Wx + np.roll(Wx, 1, axis=0))
        r[3] -= h * 2.0 * (W - cc.p * divu * th - chi)
        r[4] = -h * (-Pi + cc.p * th)  # Π = p(ν)θ (Table I, Eq. 21)
        if wall_out is not None:
            wall_out.update(walls)
            wall_out["chi"] = chi
        if dt is not None:
            old = self.old if old is None else old
            r += h * (a0 * self.transient_change(val, old) - (0.0 if hist is None else hist * dt)) / dt
        return r

    # -- Jacobians ---------------------------------------------------------------------------------------
    def jacobian(self, val=None, r0=None, rel: float = 1e-7, central: bool = False):
        """d(steady residual)/dψ by coloured finite differences (sparse CSC; unknowns ordered (field, column, row)).

        Cells 3 columns and 5 rows apart share a colour (a residual depends on columns ±1 and rows ±2), so
        NV × 3 × 5 residual evaluations give every column (× 2 with ``central`` differences, for the
        eigenproblem of :mod:`.stability`).  N_x must be a multiple of 3, or then every column is its own colour.
        """
        from scipy import sparse

        val = self.val if val is None else np.asarray(val, float)
        Nx, N = self.Nx, self.N
        r0 = self.residual(val) if (r0 is None and not central) else r0
        sx = 2 * X_STENCIL + 1 if Nx % (2 * X_STENCIL + 1) == 0 else Nx
        sy = 2 * Y_STENCIL + 1
        scale = np.maximum(np.abs(val), 1e-3)
        scale[IDX["ux"]] = np.maximum(np.abs(val[IDX["ux"]]), 1e-2)
        scale[IDX["uy"]] = 1e-2
        rows, cols, data = [], [], []
        offs_x = np.arange(-X_STENCIL, X_STENCIL + 1) if sx < Nx else np.arange(Nx)
        offs_y = np.arange(-Y_STENCIL, Y_STENCIL + 1)
        for j in range(NV):
            for cx in range(sx):
                for cy in range(sy):
                    pi_, pj_ = np.meshgrid(np.arange(cx, Nx, sx), np.arange(cy, N, sy), indexing="ij")
                    pi_, pj_ = pi_.ravel(), pj_.ravel()
                    if pi_.size == 0:
                        continue
                    d = rel * scale[j, pi_, pj_]
                    v = val.copy()
                    v[j, pi_, pj_] += d
                    if central:
                        w = val.copy()
                        w[j, pi_, pj_] -= d
                        dr = (self.residual(v) - self.residual(w)) / 2.0
                    else:
                        dr = self.residual(v) - r0
                    # responding cells of every perturbed cell
                    ii = (pi_[:, None, None] + offs_x[None, :, None]) % Nx if sx < Nx else \
                        np.broadcast_to(offs_x[None, :, None], (pi_.size, offs_x.size, 1))
                    jj = pj_[:, None, None] + offs_y[None, None, :]
                    ii, jj = np.broadcast_arrays(ii, jj)
                    ok = (jj >= 0) & (jj < N)
                    src = np.broadcast_to(np.arange(pi_.size)[:, None, None], ok.shape)[ok]
                    ii, jj = ii[ok], jj[ok]
                    blk = dr[:, ii, jj] / d[src][None, :]  # (NV, n)
                    fi, k = np.nonzero(blk)
                    rows.append((fi * Nx + ii[k]) * N + jj[k])
                    cols.append((j * Nx + pi_[src[k]]) * N + pj_[src[k]])
                    data.append(blk[fi, k])
        n = NV * Nx * N
        return sparse.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))

    def mass_matrix(self, val=None):
        """dQ/dψ × h (sparse, diagonal blocks): the transient term's linearisation, so that the linearised
        equations are M dψ/dt = −J ψ (Π's row has none: it is algebraic)."""
        from scipy import sparse

        val = self.val if val is None else np.asarray(val, float)
        n = self.Nx * self.N
        nu = val[0].ravel()
        rows, cols, data = [], [], []

        def put(i, j, v):
            rows.append(i * n + np.arange(n))
            cols.append(j * n + np.arange(n))
            data.append(self.h * np.broadcast_to(v, (n,)))

        put(0, 0, 1.0)
        for i in (1, 2, 3):
            put(i, i, nu)
            if self.model.momentum_advection or i == 3:
                put(i, 0, val[i].ravel())
        return sparse.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))),
                                 shape=(NV * n, NV * n))


def check_state(sys: Hydro2D, val) -> str | None:
    """None if 0 < ν < ν_c, θ > 0 and every field is finite; else a one-line description of the first offence."""
    for name in ("nu", "ux", "uy", "theta"):
        v = val[IDX[name]]
        bad = ~np.isfinite(v)
        if name == "nu":
            bad |= (v <= 0) | (v >= kinetic.NU_C)
        if name == "theta":
            bad |= v <= 0
        if np.any(bad):
            i, j = (int(a[0]) for a in np.nonzero(bad))
            return f"{name} = {v[i, j]:.6g} out of range at x = {sys.x[i]:.3f}, y = {sys.y[j]:+.3f}"
    return None


def column_state(line: HydroSystem) -> dict:
    """The fields of a 1D system as profiles (for :meth:`Hydro2D.set_state`)."""
    s = line.state()
    if s["nu"].ndim != 1:
        raise InputError("column_state takes a 1D HydroSystem")
    return {k: s[k] for k in ("nu", "ux", "uy", "theta")}
