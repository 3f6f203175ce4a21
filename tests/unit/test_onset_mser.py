"""The MSER truncation of analysis/warm/onset_stability.py on series whose answer is known by hand."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "analysis" / "warm"))
from onset_stability import mser_index  # noqa: E402


def test_a_step_is_truncated_where_it_ends():
    # ten blocks of a transient at 1, then a plateau at 0: dropping exactly the ten leaves no variance
    y = np.r_[np.ones(10), np.zeros(30)]
    assert mser_index(y) == 10
    y[3] = np.nan  # a block without data is left out, not counted
    assert mser_index(y) == 10


def test_a_ramp_never_settles():
    # Σ(z − z̄)²/m² = (m² − 1)/(12 m) for m points of a unit ramp: smallest for the shortest tail, d = n/2
    assert mser_index(np.arange(40.0)) is None


def test_a_plateau_is_not_truncated():
    y = np.r_[0.0, 1.0] * np.ones((20, 2))  # alternating 0, 1: every tail of even length has the same spread
    assert mser_index(y.ravel()) in (0, 1)
