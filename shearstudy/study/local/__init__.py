"""Local tests of the continuum theory against the DEM, slab by slab (issue "Which continuum theory reproduces
this DEM").

Four checks, each on the steady windows [t0, t1] of one or several runs (seeds):

1. :func:`momentum_balance` — the stress measurement's own test (docs/physics.md §8): in a steady state with
   u_y = 0 the momentum equations of docs/physics.md §1 give ∂_y P_xy = ∂_y P_yy = 0, so P_xy(y) and P_yy(y)
   (kinetic + collisional, ``stress.npz``) must be uniform and equal the stresses on both walls (wall forces of
   ``timeseries.csv``, :func:`shearstudy.study.measurements.wall_stresses`).
2. :func:`constitutive_test` — every slab of every seed against a closure of :mod:`shearstudy.theory.kinetic`,
   element by element (:data:`ELEMENTS`, each the measured quantity over the closure's, in the paper's
   normalisation of docs/physics.md §1 with u_y = 0):

   ``pressure``      P_yy/(νθ) against p(ν)/ν, i.e. P_yy/(p(ν)θ) (Eq. 21: P_yy = p(ν)θ when ∂_y u_y = 0);
   ``viscosity``     η_eff/2 := −P_xy/(θ^½ ∂_y u_x) against η(ν)/2 (Eq. 21: P_xy = −(η/2)θ^½∂_y u_x);
   ``conductivity``  κ_eff := −(q_y + λθ^{3/2}∂_yν)/(θ^½∂_yθ) against κ(ν) (Eq. 22), λ the closure's own;
   ``loss``          Γ/(ν²gθ^{3/2}) with Γ = χ measured (``dissipation.npz``) against the closure's χ at
                     ∂_y u_y = 0 over ν²gθ^{3/2}, i.e. (1−e²)/√(2π) × ``chi_factor`` (Eq. 23; for ``ekt``
                     also its correlation-length reduction at the slab's shear rate, docs/closures.md §4);
   ``contact``       g_eff := P^c_yy/(½(1+ē)ν²θ), the contact value of the pair distribution implied by the
                     collisional part of P_yy (ē the contact law's normal restitution, docs/physics.md §8),
                     against the closure's g(ν) of Eq. (24): it tells whether a pressure that misses is the
                     equation of state's g or the kinetic part (not in the wall layer, whose P^c_yy holds the
                     wall disks' contacts too).

   The viscosity is tested only where |∂_y u_x| and the conductivity only where |∂_y θ| exceed ``n_sigma``
   times their errors; the other elements in every slab with 0 < ν < ν_c.  Slabs are classed
   (:func:`classify_slabs`) into the ``wall`` layer (slab centre within ``wall_layer`` σ of a wall crest, default
   :data:`WALL_LAYER`; x-averaged slabs only, the band frame has no wall layer), else the ``dense`` band
   (ν ≥ ``nu_dense``, default :data:`DENSE_FACTOR` × ν̄, the run's channel mean), else the ``dilute`` bulk.  Per closure, element and region a :class:`RegionStat` gives the
   mean and median of the ratio measured/closure with errors.
3. :func:`wall_laws` — the Johnson–Jackson constants of Eqs. (29)–(32) (docs/physics.md §5) measured per case,
   seed and wall, and whether one (φ, Φ) describes them all.
4. :func:`heat_flux_check` — q_y integrated from each wall through the steady energy balance
   ∂_y q_y = −P_xy ∂_y u_x − χ (docs/physics.md §1, u_y = 0) against the measured q_y (a consistency check of the
   half-split collisional q^c_y, docs/physics.md §8).
6. :func:`stress_methods` — the collisional stress by two routes, the per-atom force sums of ``stress.npz``
   against every contact's force and branch vector (``stress-pairs.npz``, ``measure.stress_pairs``), slab by
   slab over the same windows (:mod:`~shearstudy.study.local.methods`).
7. :func:`energy_balance_local` — the channel-frame energy flux J_y(y) against J_y integrated from both walls
   through the measured losses, with the storage term, so it holds in any state (docs/physics.md §8).
8. :func:`locality` — the channel's slabs against the closure measured in homogeneous shear
   (``dem-calibrated``), with the fit's uncertainty band, region by region (wall layer, the band's edges and
   core, dilute gas; :mod:`~shearstudy.study.local.locality`).
5. :func:`contact_pairs` — from the steady snapshots, per band-frame slab, the contact value g(σ⁺) counted in
   pairs and the normal speeds of the pairs about to collide (R₂, R₃; 1 for molecular chaos), the two factors of
   the stress's g_eff = g(σ⁺)R₂ (:mod:`shearstudy.study.local.pairs`).

Units (the paper's, Eqs. 19–20): y [σ], t [2σ/U], u [U/2], θ [U²/8], stresses [ρ_pU²/4], heat flux and
power per unit wall length [ρ_pU³/8], loss rate χ [ρ_pU³/(8σ)]; φ, Φ, ratios [1].

Averaging and errors.  :func:`steady_run` averages the profile windows inside [t0, t1]: ν and the stresses,
fluxes and loss plainly, u_x and θ weighted by ν (per-particle means, as
:func:`shearstudy.study.measurements.average_windows`).  Windows are correlated, so the error of each slab's mean
is the batch-means error of the window series (:data:`N_BATCHES` contiguous batches of windows; with fewer windows
every window is a batch, i.e. the window scatter), never less than the within-window block errors combined
(√Σerr²/n).  Wall stresses use :func:`~shearstudy.study.measurements.wall_stresses` (block means of the wall
series), the wall power and dE/dt :func:`~shearstudy.study.measurements.energy_balance`, both restricted to
[t0, t1].  Seeds combine (:func:`combine_runs`) as the seed mean ± the larger of the seed-to-seed standard error
and the combined within-seed error (:func:`shearstudy.study.measurements.combine`).  Derived quantities carry
first-order (linear) error propagation of independent inputs, evaluated by numerical differentiation.

Gradients (:func:`slab_gradient`): the central difference of Eq. (28), ∂_y f_k = (f_{k+1} − f_{k−1})/(y_{k+1} −
y_{k−1}), on the slab centres, one-sided (f_1 − f_0)/(y_1 − y_0) in the first and last slab; errors
√(err_{k+1}² + err_{k−1}²)/(y_{k+1} − y_{k−1}) from independent slab errors.

Modules: :mod:`~shearstudy.study.local.slabs` (the elementary slab operations and shared constants),
:mod:`~shearstudy.study.local.steady` (:class:`SteadyRun`, either frame), :mod:`~shearstudy.study.local.balance`
(checks 1 and 4), :mod:`~shearstudy.study.local.constitutive` (check 2), :mod:`~shearstudy.study.local.walls`
(check 3); every public name is importable from here.
"""

from shearstudy.study.local.balance import (EnergyBalance, HeatFluxCheck, MomentumBalance, energy_balance_local,
                                            heat_flux_check, momentum_balance)
from shearstudy.study.local.constitutive import (ConstitutiveTest, ElementComparison, closure_curves,
                                                 constitutive_test, contact_against_henderson)
from shearstudy.study.local import pairs
from shearstudy.study.local.locality import (FITTED, LOCALITY_LIMIT, LOCALITY_REGIONS, LocalityElement, LocalityStat,
                                             locality, rescale_region, split_dense, steady_from_profiles)
from shearstudy.study.local.methods import StressMethods, stress_methods
from shearstudy.study.local.pairs import ContactPairs, contact_pairs
from shearstudy.study.local.slabs import (CONSTANT_P, DEFAULT_CLOSURES, DENSE_FACTOR, ELEMENTS, N_BATCHES, N_SIGMA,
                                          PULL_LIMIT, REGIONS, WALL_LAYER, RegionStat, classify_slabs, propagate,
                                          region_stat, slab_gradient, window_average)
from shearstudy.study.local.steady import FRAMES, SteadyRun, combine_runs, steady_run
from shearstudy.study.local.walls import Constancy, WallLaws, WallPoint, constancy, wall_laws

__all__ = ["CONSTANT_P", "DEFAULT_CLOSURES", "DENSE_FACTOR", "ELEMENTS", "EnergyBalance", "FRAMES", "N_BATCHES",
           "N_SIGMA", "energy_balance_local",
           "PULL_LIMIT", "REGIONS", "WALL_LAYER", "Constancy", "ConstitutiveTest", "ContactPairs",
           "ElementComparison", "FITTED", "HeatFluxCheck", "LOCALITY_LIMIT", "LOCALITY_REGIONS", "LocalityElement",
           "LocalityStat", "MomentumBalance", "RegionStat", "SteadyRun", "StressMethods", "WallLaws",
           "WallPoint", "classify_slabs", "closure_curves", "combine_runs", "constancy", "constitutive_test",
           "contact_against_henderson", "contact_pairs", "heat_flux_check", "locality", "momentum_balance", "pairs",
           "propagate", "region_stat", "rescale_region", "slab_gradient", "split_dense", "steady_from_profiles",
           "steady_run", "stress_methods", "wall_laws",
           "window_average"]
