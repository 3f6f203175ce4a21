"""2D (x, y) hydrodynamics of the sheared channel and the linear stability of its 1D steady state.

* :mod:`.equations` — :class:`Hydro2D`, the finite-volume residual on a FiPy periodic grid, built from the
  flux functions the 1D hydro uses (:mod:`shearstudy.theory.hydro.fluxes`);
* :mod:`.solve` — BDF2 time stepping with Newton's method (:func:`integrate`);
* :mod:`.stability` — the generalized eigenproblem of perturbations ∝ exp(i k x + s t) about an x-uniform
  steady state (:func:`spectrum`, :func:`dispersion`).

Units are the paper's (Eqs. 19–20): lengths σ, time 2σ/U, velocity U/2, temperature U²/8.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("FIPY_SOLVERS", "scipy")
