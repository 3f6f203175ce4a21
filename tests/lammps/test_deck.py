"""Decks: generated text for the shipped scenes, only the blocks a scene needs, the contact mapping."""

import math

import pytest
from repo_paths import INPUTS

from shearstudy import scene as scene_mod
from shearstudy.dem.deck import lammps_contact, pair_lines, shear_deck

SHIPPED = list(scene_mod.SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_committed_decks_match_generator(name):
    """inputs/decks/*.lmp must be what the generator writes (regenerate with `shearstudy deck`)."""
    text = shear_deck(scene_mod.shipped(name)).text
    committed = (INPUTS / "decks" / f"{name}.lmp").read_text()
    assert committed == text, f"inputs/decks/{name}.lmp drifted: run shearstudy deck inputs/{name}.toml --out inputs/decks/{name}.lmp"


def test_deck_holds_only_what_the_scene_needs():
    rot = shear_deck(scene_mod.shipped("paper-rotational")).text
    non = shear_deck(scene_mod.shipped("paper-nonrotational")).text
    assert "nve/sphere disc" in rot and "gran/hooke/history" in rot
    assert "nve/sphere" not in non and "gran/hooke/history" not in non and "pair_style      gran/hooke " in non
    for text in (rot, non):
        assert "dump " not in text
        assert text.index("enforce2d") > text.rindex("fix             move")  # enforce2d is the last fix
        assert "dimension       2" in text and "comm_modify     vel yes" in text
    quiet = scene_mod.shipped("quick").with_values({"measure.contacts": False, "measure.wall_forces": False})
    text = shear_deck(quiet).text
    assert "contact/atom" not in text and "ave/time" not in text
    dumping = scene_mod.shipped("quick").with_values({"measure.dump_every": 1000})
    assert "dump            frames mobile custom 1000" in shear_deck(dumping).text


def test_contact_mapping_through_effective_mass():
    """Eq. (3) F = m k_n Δ − m η_n v with LAMMPS's F = K_n δ − m_eff γ_n v, m_eff = m/2 (notes §6)."""
    s = scene_mod.shipped("paper-rotational").with_values({"particles.mass": 2.0})
    law = lammps_contact(s)
    m, m_eff = 2.0, 1.0
    assert law.Kn == pytest.approx(m * 3000) and law.Kt == pytest.approx(m * 750)
    assert m_eff * law.gamma_n == pytest.approx(m * 3.0) and m_eff * law.gamma_t == pytest.approx(m * 1.5)
    assert law.mu == 0.2


@pytest.mark.parametrize("spacing, d_w", [(1.3, 0.8), (0.5, 0.5), (1.9, 1.0)])
def test_wall_rows_sit_at_the_crests(tmp_path, spacing, d_w):
    """Wall-disk centres at ±(Δ/2 + d_w/2), n_wall per wall with spacing L/n_wall (checked in LAMMPS),
    and the mobile disks placed at least σ apart whatever the wall lattice: the overlap distance of
    create_atoms is in lattice units (x unit: the wall spacing) unless told otherwise: 0.5σ or 1.9σ before."""
    import numpy as np

    from shearstudy.dem.engine import new_lammps

    s = scene_mod.shipped("quick").with_values({"walls.spacing": spacing, "walls.diameter": d_w})
    lmp = new_lammps(["-log", "none"])
    try:
        lmp.commands_string(shear_deck(s).setup)
        x = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)
        t = np.ctypeslib.as_array(lmp.gather_atoms("type", 0, 1))
        r = np.ctypeslib.as_array(lmp.gather_atoms("radius", 1, 1))
        mass = np.ctypeslib.as_array(lmp.gather_atoms("rmass", 1, 1))
    finally:
        lmp.close()
    walls = x[t == 2]
    assert len(walls) == 2 * s.n_wall and (t == 1).sum() == s.particles.n
    top = np.sort(walls[walls[:, 1] > 0, 0])
    assert np.allclose(walls[:, 1] ** 2, (s.box.height / 2 + d_w / 2) ** 2)
    assert np.allclose(np.diff(top), s.wall_spacing)
    assert np.allclose(r[t == 2], d_w / 2) and np.allclose(r[t == 1], 0.5) and np.allclose(mass, 1.0)
    mobile = x[t == 1]
    assert np.abs(mobile[:, 1]).max() <= s.box.height / 2 - 0.5 + 1e-9
    d = np.hypot(*(mobile[:, None, :2] - mobile[None, :, :2]).transpose(2, 0, 1))
    d[np.diag_indices_from(d)] = np.inf
    dx = np.abs(mobile[:, None, 0] - mobile[None, :, 0])
    d = np.minimum(d, np.hypot(s.length - dx, mobile[:, None, 1] - mobile[None, :, 1]))
    assert 1.0 - 1e-9 <= d.min() < 1.1  # no initial overlaps (periodic in x), exclusion σ, not more


def _head_on_restitution(law, dt: float) -> float:
    """Two disks (m = σ = 1) meeting head-on at relative speed 1 under ``law``; returns ē."""
    import numpy as np

    from shearstudy.dem.engine import new_lammps

    lmp = new_lammps(["-log", "none"])
    try:
        lmp.commands_string("\n".join([
            "units lj", "dimension 2", "atom_style sphere", "atom_modify map array",
            "boundary f f p", "comm_modify vel yes",
            "region box block -5 5 -5 5 -0.5 0.5", "create_box 1 box",
            "create_atoms 1 single -0.6 0 0", "create_atoms 1 single 0.6 0 0",
            "set type 1 diameter 1.0", "set type 1 mass 1.0",
            *pair_lines(law),
            "group a id 1", "group b id 2",
            "velocity a set 0.5 0 0", "velocity b set -0.5 0 0",
            f"timestep {dt}", "fix 1 all nve/sphere disc", "fix 2 all enforce2d",
            f"run {int(1.6 / dt)}"]))
        v = np.ctypeslib.as_array(lmp.gather_atoms("v", 1, 3)).reshape(-1, 3)
    finally:
        lmp.close()
    return float(v[1, 0] - v[0, 0])


def test_binary_collision_converges_to_closed_form_restitution():
    """The deck's contact law gives ē → exp(−π η_n/√(2k_n − η_n²)) as δt → 0 (Eq. 3 with m_eff, notes §6).

    A single head-on collision at the paper's δt (51 steps per contact) sits ~3e-3 above the
    closed form: ē depends on where the first overlapping step falls within a step (a saw-tooth of
    ±2.5e-3, see collide.py), and a collision starting exactly on a step is its top end.  The
    saw-tooth shrinks with δt, so at a quarter of it the error must be at least three times smaller.
    """
    s = scene_mod.shipped("paper-rotational")
    law = lammps_contact(s)
    e_closed = s.e_pp_closed_form()
    assert e_closed == pytest.approx(math.exp(-math.pi * 3.0 / math.sqrt(2 * 3000 - 9.0)), rel=1e-12)
    err_paper = abs(_head_on_restitution(law, s.dt_lammps) - e_closed)
    err_fine = abs(_head_on_restitution(law, s.dt_lammps / 4) - e_closed)
    assert err_paper < 5e-3
    assert err_fine < err_paper / 3 and err_fine < 1.5e-3


@pytest.mark.parametrize("wall_friction", [True, False])
def test_restarts_issue_the_pair_settings_again(wall_friction):
    """A restart does not keep gran/hooke's limit_damping flag: resume and branch decks issue the scene's own
    pair_style and pair_coeff lines right after read_restart, as the first deck did."""
    from shearstudy.dem.deck import branch_setup, resume_setup

    s = scene_mod.shipped("quick").with_values({"walls.friction": wall_friction})
    first = [ln for ln in shear_deck(s).setup.splitlines() if ln.startswith(("pair_style", "pair_coeff"))]
    assert first == pair_lines(lammps_contact(s)) and first
    for text in (resume_setup(s, "R"), branch_setup(s, "R")):  # the channel's
        rows = text.splitlines()
        after = rows[rows.index("read_restart    R") + 1:]
        assert [ln for ln in after if ln.startswith(("pair_style", "pair_coeff"))] == first


def test_lees_edwards_restarts_issue_the_pair_settings_again():
    """The homogeneous box's resume and branch decks too (shearstudy.dem.decks dispatches by box.kind)."""
    from shearstudy.dem import decks

    s = scene_mod.from_dict({"particles": {"n": 100}, "time": {"t_end": 10.0},
                             "box": {"kind": "lees-edwards", "height": 10.0, "nubar": 0.6, "shear_rate": 0.3}})
    first = pair_lines(lammps_contact(s))
    for text in (decks.resume_setup(s, "R"), decks.branch_setup(s, "R")):
        rows = text.splitlines()
        after = rows[rows.index("read_restart    R") + 1:]
        assert [ln for ln in after if ln.startswith(("pair_style", "pair_coeff"))] == first
