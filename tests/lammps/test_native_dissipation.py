"""The dissipation summed inside LAMMPS (measure.dissipation with measure.compiled, the plugin's
``fix shearstudy/dissipation/bins``) against hand-computed contacts and against the Python route.

Three pairs placed by hand (a frictional pair in the bulk, a pair across the periodic boundary, a mobile–wall
pair) give every number the fix reports in closed form: the normal dashpot m_eff γ_n v_n² of Eq. (3), the
tangential loss m_eff γ_t |v_t|² of a contact that has just formed (no spring stretch yet, below the Coulomb
limit), the elastic energy ½K_n δ², the contact counts, the slab of each midpoint and its slab in a band frame
stored by hand.  A real run of the quick scene, its losses evaluated at the sample steps only (``dissipation_every`` =
``sample_every``), writes the same dissipation files as the Python route, which reads the same contacts at the
same instants.
"""

import math

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem import deck, native
from shearstudy.dem.run import run_scene
from shearstudy.runfolder import DISSIPATION_PROFILES, DISSIPATION_SERIES, RunFolder
from small_systems import KN, disks, needs_plugin

pytestmark = needs_plugin

GAMMA_N, GAMMA_T, KT, MU = 6.0, 2.0, 750.0, 0.5


def _hand_pairs(fixes_before=()):
    """The three pairs, their frames and the fix's readings (vector, channel rows, band rows); ``fixes_before``:
    deck lines placed just before the dissipation fix (so that they act on the forces before it reads them)."""
    s = scene_mod.shipped("quick").with_values({"measure.stress": True, "measure.band": True,
                                                "measure.compiled": True})
    L, H, nb = s.length, s.box.height, s.n_bins
    gb = deck.dissipation_band_bins(s)
    xy = [(10.0, 0.3), (10.9, 0.3), (0.3, 5.3), (L - 0.5, 5.3), (50.0, -3.0)]
    v = [(1.0, 0.3), (-1.0, 0.0), (0.5, 0.0), (-0.5, 0.0), (0.0, 1.0)]
    fix = (f"fix dis mobile {native.DISSIPATION_STYLE} 1 1 1 {GAMMA_N!r} {KN!r} 1 channel {-H / 2!r} {H / nb!r} {nb} "
           f"band {gb['y0']!r} {gb['h']!r} {gb['bins']}")
    extra = ["create_atoms 2 single 50.0 -2.1 0 units box", "set type 2 diameter 1.0", "set type 2 mass 1.0",
             "group mobile type 1", *fixes_before, fix]
    lmp = disks(s, xy, v, pair=f"pair_style gran/hooke/history {KN!r} {KT!r} {GAMMA_N!r} {GAMMA_T!r} {MU!r} 1",
                extra=extra)
    try:
        n = lmp.extract_global("nlocal")
        x = np.array(lmp.numpy.extract_atom("x")[:n, :2])
        # a straight band centreline y = c + s x at the pairs A and C (atoms 1, 2, 5, 6), flat at c for the pair
        # across the boundary (atoms 3, 4), stored as the band-frame stress stores its centreline
        c, slope = 1.0, np.where(np.isin(np.arange(n), [2, 3]), 0.0, 0.2)
        frame = {"d_sbyc": c + slope * x[:, 0], "d_sbsl": slope, "d_sbis": 1 / np.sqrt(1 + slope**2),
                 "d_sbx0": x[:, 0]}
        for name, values in frame.items():
            lmp.numpy.extract_atom(name)[:n] = values
        lmp.command("run 0 post no")  # Nevery = Nrepeat = Nfreq = 1: evaluated at the setup
        vec = np.array([lmp.extract_fix("dis", 0, 1, k) for k in range(7)])
        rows = np.array([[lmp.extract_fix("dis", 0, 2, r, k) for k in range(2)] for r in range(nb + gb["bins"])])
    finally:
        lmp.close()
    return s, vec, rows[:nb], rows[nb:]


def test_hand_computed_contacts_give_every_number_of_the_fix():
    s, vec, channel, band = _hand_pairs()
    H, nb, gb = s.box.height, s.n_bins, deck.dissipation_band_bins(s)
    m_eff = 0.5
    normal_a = m_eff * GAMMA_N * 2.0**2  # v_n = (v_1 − v_2)·(x_1 − x_2)/r = −1.8/0.9
    tangential_a = m_eff * GAMMA_T * 0.3**2  # v_t = 0.3 across the normal; a contact one step old: no spring yet
    normal_b = m_eff * GAMMA_N * 1.0**2  # across x = L: separation 0.8 on the nearest image, v_n = 1
    normal_c = m_eff * GAMMA_N * 1.0**2  # the wall pair
    D_pp, D_pw, Dt_pp, Dt_pw, E_el, n_pp, n_pw = vec
    assert D_pp == pytest.approx(normal_a + normal_b, rel=1e-9)  # D_pp is the normal dashpot; Dt_pp the rest
    assert Dt_pp == pytest.approx(tangential_a, rel=1e-6)
    assert D_pw == pytest.approx(normal_c, rel=1e-9) and Dt_pw == pytest.approx(0.0, abs=1e-9)
    assert E_el == pytest.approx(0.5 * KN * (0.1**2 + 0.2**2 + 0.1**2), rel=1e-9)
    assert (n_pp, n_pw) == (2, 1)
    # channel slabs of the midpoints (y = 0.3, 5.3): bulk power normal + tangential, and the tangential part
    slab = lambda y: int(math.floor((y + H / 2) / (H / nb)))  # noqa: E731
    want = np.zeros((nb, 2))
    want[slab(0.3)] += [normal_a + tangential_a, tangential_a]
    want[slab(5.3)] += [normal_b, 0.0]
    np.testing.assert_allclose(channel, want, rtol=1e-6, atol=1e-9)
    # band slabs: ỹ = (y_mid − c − s x_mid)/√(1 + s²) on the straight line, ỹ = y_mid − c on the flat one
    yt_a = (0.3 - 1.0 - 0.2 * 10.45) / math.sqrt(1.04)
    yt_b = 5.3 - 1.0
    want = np.zeros((gb["bins"], 2))
    for yt, row in ((yt_a, [normal_a + tangential_a, tangential_a]), (yt_b, [normal_b, 0.0])):
        want[int(math.floor((yt - gb["y0"]) / gb["h"]))] += row
    assert slab(0.3) != int(math.floor((yt_a + H / 2) / gb["h"]))  # the band frame moved pair A's slab
    np.testing.assert_allclose(band, want, rtol=1e-6, atol=1e-9)


def test_a_fix_that_sets_forces_does_not_hide_a_contact_from_the_scan():
    # The scan skips disks without force, which touch nothing when the pair style is the only force.  A fix that
    # sets forces breaks that: here every force is zeroed before the fix reads them, and every contact must
    # still be found, with the same numbers.
    _, vec, channel, band = _hand_pairs()
    _, vec0, channel0, band0 = _hand_pairs(["fix zero all setforce 0.0 0.0 0.0"])
    assert vec[5:].tolist() == vec0[5:].tolist() == [2, 1]  # the contact counts: two bulk pairs, one wall pair
    assert np.array_equal(vec0, vec) and np.array_equal(channel0, channel) and np.array_equal(band0, band)


def test_a_run_evaluated_at_the_samples_writes_the_python_routes_files(tmp_path):
    """dissipation_every = sample_every: the fix sees exactly the contacts the Python route reads, at the same
    steps, while the stress's sums keep their own, denser cadence (stress_every)."""
    base = scene_mod.shipped("quick").with_values({"measure.stress": True, "measure.dissipation": True,
                                                   "time.t_end": 4.0, "measure.window": 2.0})
    runs = {}
    for compiled in (False, True):
        sc = base.with_values({"measure.compiled": compiled, "measure.dissipation_every": base.measure.sample_every})
        run_scene(sc, tmp_path / f"c{compiled}", progress=False)
        runs[compiled] = RunFolder(tmp_path / f"c{compiled}")
    assert native.DISSIPATION_STYLE in (runs[True].path / "deck.lmp").read_text()
    assert "pair/local" not in (runs[True].path / "deck.lmp").read_text()
    S, E = base.measure.sample_every, deck.stress_every(base.with_values({"measure.compiled": True}))
    assert E < S  # the stress is still summed several times per sample interval
    text = (runs[True].path / "deck.lmp").read_text()
    assert f"{native.DISSIPATION_STYLE} {S} 1 {S} " in text and f"{native.FIX_STYLE} {E} {S // E} {S} " in text
    a, b = (np.genfromtxt(r.file(DISSIPATION_SERIES), delimiter=",", names=True) for r in (runs[False], runs[True]))
    assert a.size == b.size == 100 and a["D_pp"].max() > 0 and np.nanmax(a["Dt_pp"]) > 0
    for name in a.dtype.names:
        np.testing.assert_allclose(b[name], a[name], rtol=1e-8, atol=1e-10, err_msg=name)
    pa, pb = np.load(runs[False].file(DISSIPATION_PROFILES)), np.load(runs[True].file(DISSIPATION_PROFILES))
    assert sorted(pa.files) == sorted(pb.files)
    for key in ("D", "D_err", "D_t", "D_t_err"):
        np.testing.assert_allclose(pb[key], pa[key], rtol=1e-8, atol=1e-10, err_msg=key)
