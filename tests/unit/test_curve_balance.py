"""The band frame's momentum balance across moving curves (``measurements.stress.curve_moments``), by hand.

Three disks of mass 1 against the ỹ slab edges −2, −1, 0, 1, 2 (σ): A at ỹ = −0.5 moving (1, 0.2), B at 0.25
moving (−2, 0) where the old frame's slope is 0.5, C at −3 (below every edge) moving (0.5, 0).  The frame then
moves up by 0.5σ, so every ỹ drops by 0.5."""

import math

import numpy as np
import pytest

from shearstudy.dem.measurements.stress import CURVE, curve_moments

EDGES = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
YT = np.array([-0.5, 0.25, -3.0])
VX, VY = np.array([1.0, -2.0, 0.5]), np.array([0.2, 0.0, 0.0])
SLOPE = np.array([0.0, 0.5, 0.0])


@pytest.fixture
def m():
    return dict(zip(CURVE, curve_moments(YT, YT - 0.5, SLOPE, VX, VY, 1.0, EDGES)))


def test_content_below_each_curve_averaged_over_the_slab(m):
    # slab [−1, 0]: A counts for the half of the slab above it (0.5 × 1), C wholly (0.5), B not at all
    # slab [0, 1]: A wholly (1), B for 0.75 of it (−1.5), C (0.5); [−2, −1]: C only; [1, 2]: all three
    assert m["mvx_below"] == pytest.approx([0.5, 1.0, 0.0, -0.5])
    assert m["mvy_below"] == pytest.approx([0.0, 0.1, 0.2, 0.2])
    assert m["mvx_all"] == pytest.approx([-0.5] * 4)


def test_momentum_relabelled_when_the_frame_moves(m):
    # after the move A is at −1.0, B at −0.25: slab [−1, 0] holds A wholly (1), B for 0.25 (−0.5), C (0.5) → 1.0
    # (it held 1.0), slab [0, 1]: A, B, C wholly → −0.5 (it held 0), slab [−2, −1]: C → 0.5 (held 0.5)
    assert m["mvx_relabel"] == pytest.approx([0.0, 0.0, -0.5, 0.0])


def test_kinetic_flux_uses_the_speed_normal_to_the_tilted_curve(m):
    # A: slope 0, dỹ/dt = v_y = 0.2, in slab [−1, 0]; B: (0 − 0.5 × (−2))/√1.25 in slab [0, 1]; C outside the edges
    b = 1.0 / math.sqrt(1.25)
    assert m["mvx_ydot"] == pytest.approx([0.0, 0.2, -2.0 * b, 0.0])
    assert m["mvy_ydot"] == pytest.approx([0.0, 0.2 * 0.2, 0.0, 0.0])


def test_a_frame_that_does_not_move_relabels_nothing():
    rng = np.random.default_rng(1)
    yt = rng.uniform(-2.5, 2.5, 50)
    out = dict(zip(CURVE, curve_moments(yt, yt, rng.normal(0, 0.1, 50), rng.normal(size=50), rng.normal(size=50),
                                        2.0, EDGES)))
    assert np.all(out["mvx_relabel"] == 0.0) and np.all(out["mvy_relabel"] == 0.0)
