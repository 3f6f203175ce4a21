"""The Lees–Edwards scene kind without LAMMPS: its validation, its growth schedule, the sheared-image geometry of
its contact losses, and that channel scenes are untouched by it."""

from types import SimpleNamespace

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem.measurements.homogeneous import HomogeneousDissipation
from shearstudy.dem.measurements.protocol import Frame
from shearstudy.errors import SceneError
from shearstudy.lees_edwards import GROWTH_STEP, NU_PLACE, growth_diameters, shear_rate_lammps

BASE = {"particles": {"n": 100}, "box": {"kind": "lees-edwards", "height": 10.0, "nubar": 0.6, "shear_rate": 0.3},
        "contact": {"tangential": False}, "time": {"t_end": 10.0}}


def _scene(**box):
    return scene_mod.from_dict({**BASE, "box": {**BASE["box"], **box}})


@pytest.mark.parametrize("box, words", [
    ({"shear_rate": 0.0}, ["box.shear_rate", "> 0"]),
    ({"nubar": 0.9}, ["box.nubar", "(0, 0.85]"]),
    ({"height": 3.0}, ["box.height", "at least 5"]),
])
def test_bad_lees_edwards_fields_are_one_line_messages_naming_the_field_and_range(box, words):
    with pytest.raises(SceneError) as info:
        _scene(**box)
    assert len(info.value.problems) == 1
    for w in words:
        assert w in info.value.problems[0], info.value.problems[0]


def test_a_channel_keeps_its_own_area_fraction_range():
    raw = {"particles": {"n": 100}, "box": {"height": 20.0, "nubar": 0.6}, "time": {"t_end": 10.0}}
    with pytest.raises(SceneError) as info:
        scene_mod.from_dict(raw)
    assert "(0, 0.4]" in str(info.value)


def test_growth_reaches_the_diameter_in_small_steps_from_a_placeable_density():
    s = _scene()
    d = growth_diameters(s)
    assert d[-1] == pytest.approx(1.0, rel=1e-12)
    assert s.box.nubar * d[0] ** 2 == pytest.approx(NU_PLACE, rel=1e-12)
    assert np.all(np.diff(d) > 0) and np.max(np.array(d[1:]) / d[:-1]) <= 1 + GROWTH_STEP + 1e-12
    assert growth_diameters(_scene(nubar=0.3)) == []


def test_the_shear_rate_is_du_dy_in_paper_units():
    """∂_y u_x in (U/2)/σ over the scene time unit 2σ/U: γ̇ = 0.3 U/(2σ) is 0.15 per LAMMPS time at U = 1."""
    assert shear_rate_lammps(_scene()) == pytest.approx(0.15, rel=1e-12)


def test_a_pair_across_the_sheared_boundary_is_taken_on_its_image():
    """Disk 0 just below the top, disk 1 just above the bottom, the box tilted by xy: the image of 0 below the
    bottom sits at x − xy and moves at v − γ̇L_y, so the pair's branch is short and its relative velocity small."""
    s = _scene()
    L, H, xy = s.length, s.box.height, 1.3
    rate = shear_rate_lammps(s)
    x = np.array([[2.0, H / 2 - 0.3, 0.0], [2.0 - xy + 0.4, -H / 2 + 0.2, 0.0]])
    v = np.array([[rate * (H / 2 - 0.3), 0.0, 0.0], [rate * (-H / 2 + 0.2) + 0.01, 0.02, 0.0]])
    m = HomogeneousDissipation.__new__(HomogeneousDissipation)
    m.scene = s
    m.ctx = SimpleNamespace(lmp=SimpleNamespace(extract_box=lambda: ([0, -H / 2, -0.5], [L, H / 2, 0.5], xy, 0, 0,
                                                                      [1, 1, 1], 1)))
    frame = Frame(step=0, t=0.0, x=x, v=v, omega=None, mobile=np.array([True, True]))
    d, dv, ymid = m._separation(frame, np.array([0]), np.array([1]))
    assert d[0] == pytest.approx([-0.4, -0.5], abs=1e-12)
    # both disks move with the imposed shear at their own image's height: relative velocity is only the peculiar part
    assert dv[0] == pytest.approx([rate * (-0.5) - 0.01, -0.02], abs=1e-12)
    assert ymid[0] == pytest.approx(H / 2 - 0.05, abs=1e-12)  # the midpoint, below the bottom, wrapped into the box
