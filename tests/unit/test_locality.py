"""The locality test (shearstudy.study.local.locality) on a profile built to obey dem-calibrated exactly: uniform
ν and θ, linear u_x, wall stresses P_yy = p_dc(ν)θ and P_xy = −(η_dc/2)θ^½∂_yu_x from the closure's coefficients,
and χ = χ_dc; every ratio must be 1 and the fit's error ratio·σ_r/r (an analytic limit, no LAMMPS)."""

import numpy as np
import pytest

from shearstudy import calibration
from shearstudy.errors import InputError
from shearstudy.profiles import Profiles
from shearstudy.study import local
from shearstudy.theory import kinetic

MU, E, NU, THETA, RATE = 0.0, 0.885, 0.3, 0.05, 0.004


def _profile(n=40, height=40.0):
    edges = np.linspace(-height / 2, height / 2, n + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    one = np.ones((1, n))
    return Profiles(y_edges=edges, t_start=np.array([0.0]), t_end=np.array([100.0]), nu=NU * one,
                    ux=(RATE * y)[None, :], uy=0 * one, theta=THETA * one, nu_err=1e-4 * one, ux_err=1e-5 * one,
                    uy_err=1e-5 * one, theta_err=1e-4 * one)


def _exact_run(prof):
    model = kinetic.get_closure("dem-calibrated", {"mu": MU})
    c = kinetic.coefficients([NU], E, closure=model)
    p = float(c.p[0]) * THETA  # Eq. (21), ∂_y u_y = 0
    tau = -0.5 * float(c.eta[0]) * np.sqrt(THETA) * RATE
    chi = float(model.chi(c, THETA, 0.0)[0]) * np.ones(prof.y.size)
    return local.steady_from_profiles(prof, label="exact", e=E, ebar=E, tangential=False, nubar=NU, L=50.0,
                                      tau=tau, tau_err=1e-9, p=p, p_err=1e-9, chi=chi, chi_err=1e-6 * chi)


def test_ratios_are_one_where_the_closure_holds():
    run = _exact_run(_profile())
    test = local.constitutive_test(run, closures=("dem-calibrated",), closure_params={"dem-calibrated": {"mu": MU}},
                                   wall_layer=0.0, nu_dense=0.2)
    fits = calibration.closure_fits(MU)
    loc = local.locality(test, fits)
    assert set(loc) == {"pressure", "viscosity", "loss"}
    for el, le in loc.items():
        np.testing.assert_allclose(le.ratio, 1.0, rtol=1e-9, err_msg=el)
        rname = local.FITTED[el]
        np.testing.assert_allclose(le.err_fit, fits[rname].error(NU) / fits[rname](NU), rtol=1e-9)
        s = le.regions["all"]
        assert s.mean == pytest.approx(1.0) and not s.differs and s.beyond == 0
        # uniform ν ≥ nu_dense: every slab is the band's core (ν = ν_peak)
        assert set(le.region) == {"core"}


def test_split_dense_and_rescale_region():
    reg = local.split_dense(["dense", "dense", "dense", "dilute", "wall"], [0.2, 0.5, 0.7, 0.1, 0.01], 0.15)
    assert list(reg) == ["edge", "core", "core", "dilute", "wall"]  # cut ½(0.15 + 0.7) = 0.425
    fit = calibration.closure_fits(MU)["eta"]
    nu = np.array([0.3, 0.5])
    ratio, e_dem, e_fit = local.rescale_region(1.2, 0.1, fit, nu)
    r = float(np.mean(fit(nu)))
    assert ratio == pytest.approx(1.2 / r) and e_dem == pytest.approx(0.1 / r)
    assert e_fit == pytest.approx(ratio * float(np.mean(fit.error(nu))) / r)


def test_bad_input_is_one_line():
    prof = _profile()
    with pytest.raises(InputError, match="half_width"):
        local.steady_from_profiles(prof, label="x", e=E, ebar=E, tangential=False, nubar=NU, L=50.0, tau=-1e-4,
                                   tau_err=1e-6, p=1e-3, p_err=1e-5, half_width=-1.0)
    with pytest.raises(InputError, match="tau"):
        local.steady_from_profiles(prof, label="x", e=E, ebar=E, tangential=False, nubar=NU, L=50.0,
                                   tau=float("nan"), tau_err=1e-6, p=1e-3, p_err=1e-5)
