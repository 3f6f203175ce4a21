"""The second route to the collisional stress (measure.stress_pairs): every contact's force and branch vector.

A dense hand-built cluster (static Hooke overlaps, no damping, so every force is known exactly) with slabs
a quarter of a disk wide, so most branches cross several slabs: the contacts' Irving–Kirkwood slab form, the
per-atom sums of the same step and the deck's LAMMPS-binned sums (``measure.stress``) must agree with the hand
values to round-off.  Then real sheared runs, frictionless and frictional: the contact route sampled every
``sample_every`` steps against ``stress.npz`` summed every ``stress_every`` steps, window by window.
"""

import math

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.deck import stress_pairs_lines
from shearstudy.dem.measurements.protocol import Frame, RunContext
from shearstudy.dem.measurements.stress import Stress
from shearstudy.dem.measurements.stress_pairs import StressPairs, slab_shares
from shearstudy.dem.measurements.windows import load
from shearstudy.dem.run import run_scene
from shearstudy.dem.sampling import gather
from shearstudy.errors import InputError
from shearstudy.runfolder import RunFolder
from shearstudy.study import local
from small_systems import KN, disks
from test_stress import _hand_ik


def _cluster():
    """A triangular patch of 14 disks 0.93σ apart: 33 contacts, branches 0.8σ tall across 0.25σ slabs."""
    a = 0.93
    xy = [(3.0 + a * (i + 0.5 * (row % 2)), -1.2 + a * math.sqrt(3) / 2 * row)
          for row in range(4) for i in range(4 - (row % 2))]
    return xy[:14]


def test_shares_of_a_branch_by_hand():
    edges = np.array([0.0, 1.0, 2.0, 3.0])
    w = slab_shares(np.array([0.5, 2.5, 1.2]), np.array([2.5, 0.5, 1.2]), edges)
    assert w[0] == pytest.approx([0.25, 0.5, 0.25]) and w[1] == pytest.approx(w[0])  # either order
    assert w[2] == pytest.approx([0.0, 1.0, 0.0])  # a level branch counts in its slab


def test_three_routes_agree_on_a_dense_cluster_by_hand(tmp_path):
    s = scene_mod.shipped("quick").with_values({
        "box.height": 6.0, "particles.n": 14, "box.nubar": 0.05, "time.t_end": 0.002, "measure.window": 0.002,
        "measure.sample_every": 1, "measure.blocks": 2, "measure.stress": True, "measure.stress_pairs": True,
        "measure.bin": 0.25, "contact.eta_n": 0.0, "contact.eta_t": 0.0, "contact.tangential": False,
        "measure.contacts": False, "measure.wall_forces": False})
    xy = _cluster()
    vel = np.random.default_rng(7).normal(0.0, 0.5, (len(xy), 2))
    lmp = disks(s, xy, v=vel.tolist(), extra=stress_pairs_lines(s))
    try:
        ctx = RunContext(lmp=lmp, scene=s, folder=RunFolder(tmp_path), root=True)
        ms = [Stress(ctx), StressPairs(ctx)]
        for m in ms:
            m.prepare(None)
        n = len(xy)
        for k in range(2):
            lmp.command(f"run 1 pre {'yes' if k == 0 else 'no'} post no")
            frame = Frame(step=k + 1, t=0.0, x=gather(lmp, "x", 1, 3), v=gather(lmp, "v", 1, 3), omega=None,
                          mobile=np.ones(n, bool))
            for m in ms:
                m.sample(frame)
        for m in ms:
            m.close_window(0.0, 1.0)
            m.save()
    finally:
        lmp.close()
    pairs, atoms = load(tmp_path / "stress-pairs.npz"), load(tmp_path / "stress.npz")
    ik, _ = _hand_ik(xy, pairs["y_edges"], s.length)
    contacts = sum(1 for i in range(n) for j in range(i + 1, n) if math.dist(xy[i], xy[j]) < 1.0)
    assert contacts >= 25 and pairs["n_contacts"][0].sum() == pytest.approx(contacts)
    crossing = pairs["n_contacts"][0]
    assert np.count_nonzero(crossing) >= 10  # the cluster's contacts spread over 2.6σ of slabs
    unit = s.units.stress
    for name, row in (("Pxy_c", 0), ("Pyy_c", 1)):
        assert pairs[name][0] * unit == pytest.approx(ik[row], rel=1e-9, abs=1e-9), name
    # P_xx: the level branches of the lattice rows (r_y = 0) count wholly in the slab that holds them
    pxx, qy = np.zeros(len(pairs["y_edges"]) - 1), np.zeros(len(pairs["y_edges"]) - 1)
    for i in range(n):
        for j in range(i + 1, n):
            r = np.subtract(xy[i], xy[j])
            d = math.hypot(*r)
            if d < 1.0:
                lo, hi = sorted((xy[i][1], xy[j][1]))
                e = pairs["y_edges"]
                share = (np.clip(np.minimum(hi, e[1:]) - np.maximum(lo, e[:-1]), 0, None) / (hi - lo) if hi > lo
                         else (np.searchsorted(e, lo, side="right") - 1 == np.arange(e.size - 1)).astype(float))
                F = KN * (1.0 - d) * r / d  # on i from j
                pxx += F[0] * r[0] * share
                qy += F @ (0.5 * (vel[i] + vel[j])) * r[1] * share  # no spin: contact points move with the disks
    assert pairs["Pxx_c"][0] * unit == pytest.approx(pxx / (s.length * 0.25), rel=1e-9)
    for name, row in (("Pxy_c", 0), ("Pyy_c", 1)):
        assert pairs[name + "_atoms"][0] * unit == pytest.approx(ik[row], rel=1e-9, abs=1e-9)
        assert atoms[name][0] * unit == pytest.approx(ik[row], rel=1e-9, abs=1e-9)
    assert pairs["Pyx_c"][0] == pytest.approx(pairs["Pxy_c"][0], abs=1e-12)  # central forces: symmetric
    assert pairs["Jy_c"][0] * s.units.heat_flux == pytest.approx(qy / (s.length * 0.25), rel=1e-6, abs=1e-9)
    assert np.max(np.abs(ik[1])) > 10 * KN * 1e-4  # a real, dense stress


def _sheared(folder, frictional):
    values = {"particles.n": 100, "box.height": 10.0, "box.nubar": 0.3, "contact.target_e": 0.8,
              "initial.theta": 0.3, "time.t_end": 30.0, "measure.window": 5.0, "measure.stress": True,
              "measure.stress_pairs": True, "measure.sample_every": 20, "measure.stress_every": 4, "time.seed": 3}
    if not frictional:
        values["contact.tangential"] = False
    run_scene(scene_mod.shipped("quick").with_values(values), folder, progress=False)
    return folder


@pytest.fixture(scope="module", params=[pytest.param(False, marks=pytest.mark.full), True],
                ids=["frictionless", "frictional"])
def sheared(request, tmp_path_factory):
    return request.param, _sheared(tmp_path_factory.mktemp("pairs") / "run", request.param)


def test_contacts_and_per_atom_sums_give_one_stress_in_a_sheared_gas(sheared):
    frictional, folder = sheared
    pairs, atoms = load(folder / "stress-pairs.npz"), load(folder / "stress.npz")
    w = pairs["t_start"] >= 5.0
    for name in ("Pxy_c", "Pyy_c"):
        # the same steps: the contacts' forces are the applied ones (exact without friction)
        same = pairs[name][w] - pairs[name + "_atoms"][w]
        scale = np.max(np.abs(pairs[name + "_atoms"][w]))
        assert np.max(np.abs(same)) < (1e-3 if frictional else 1e-9) * scale, name
    asym = np.abs(pairs["Pxy_c"][w] - pairs["Pyx_c"][w]).max()
    if frictional:  # tangential forces: F_x r_y ≠ F_y r_x, the couple stress
        assert asym > 1e-3 * np.abs(pairs["Pyy_c"][w]).max()
    else:
        assert asym < 1e-9 * np.abs(pairs["Pyy_c"][w]).max()


def test_the_study_compares_the_two_routes_slab_by_slab(sheared):
    """On the same steps the contacts and the per-atom sums are one force balance written twice: equal to
    round-off without friction (the applied forces are reconstructed exactly), within a small part of the
    stress's own error with it.  Against stress.npz (LAMMPS's sums every 4 steps, the contacts every 20) the
    window-by-window difference has pulls of unit spread: neither misses stress the other carries."""
    frictional, folder = sheared
    sm = local.stress_methods([folder], 5.0, label="small")
    assert sm.seeds == (3,) and sm.y.size == 10
    if frictional:
        assert sm.same_step_max_rel < 1e-3 and sm.rms_over_err < 0.5
    else:
        assert sm.same_step_max_rel < 1e-9 and sm.rms_over_err < 1e-6
    assert sm.lammps_rms_over_err < 2.0, sm.z_lammps
    for c in ("Pxy_c", "Pyy_c"):
        assert np.all(np.isfinite(sm.z_lammps[c])) and np.all(sm.pairs_err[c] > 0)
        assert np.all(np.abs(sm.pairs[c] - sm.lammps[c]) < 3 * sm.lammps_err[c] + 1e-12)
    scale = np.abs(sm.atoms["Pyy_c"]).max()
    assert (sm.couple_rms > 1e-3 * scale) == frictional and sm.couple_rms < 0.5 * scale
    with pytest.raises(InputError, match="measure.stress_pairs = true"):
        local.stress_methods([folder.parent / "missing"], 5.0)
