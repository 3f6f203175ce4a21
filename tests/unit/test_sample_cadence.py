"""The added-noise and shift measures of analysis/benchmarks/sample_cadence.py on window files whose answer is known."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "analysis" / "benchmarks"))
from sample_cadence import added_noise, design, same_trajectory  # noqa: E402


def _write(folder: Path, nu: np.ndarray, theta: np.ndarray, edges: np.ndarray, t: np.ndarray, E: np.ndarray):
    folder.mkdir()
    n = nu.shape[0]
    np.savez(folder / "profiles.npz", y_edges=edges, t_start=np.arange(n) * 10.0, t_end=np.arange(1, n + 1) * 10.0,
             meta=np.array("{}"), nu=nu, ux=np.zeros_like(nu), theta=theta)
    rows = "\n".join(f"{k},{tk},{Ek}" for k, (tk, Ek) in enumerate(zip(t, E)))
    (folder / "timeseries.csv").write_text("step,t,E\n" + rows + "\n")


def test_added_noise_is_the_spread_of_the_difference_over_the_spread_of_the_reference(tmp_path):
    rng = np.random.default_rng(7)
    n, slabs = 400, 6
    edges = np.arange(slabs + 1.0)
    nu = np.r_[0.5, 0.5, 0.5, 0.2, 0.2, 0.05] + 0.01 * rng.standard_normal((n, slabs))  # band, edges, gas
    theta = 1.0 + 0.02 * rng.standard_normal((n, slabs))
    extra = 0.5 * 0.02 * rng.standard_normal((n, slabs))  # the sparser sampling adds half θ's window spread
    t = np.arange(10) * 0.2
    _write(tmp_path / "a", nu, theta, edges, t, 1.0 + t)
    shift = 3 * 0.01 / np.sqrt(n)  # ν of the sparser design shifted by three errors of its n-window average
    _write(tmp_path / "b", nu + shift, theta + extra, edges, t[::2], 1.0 + t[::2])
    res = added_noise({"0.2": tmp_path / "a", "0.4": tmp_path / "b"})
    added, shifted = res["added"], res["shift"]
    assert added["0.2"]["profiles theta band (nu > 0.4)"] == 0.0
    assert abs(added["0.4"]["profiles theta band (nu > 0.4)"] - 0.5) < 0.06  # 400 windows: ±3.5 % per slab
    assert abs(added["0.4"]["profiles theta edges (0.15 < nu < 0.4)"] - 0.5) < 0.06
    assert added["0.4"]["profiles nu band (nu > 0.4)"] < 1e-9  # ν was sampled alike, only shifted
    assert abs(shifted["0.4"]["profiles nu band (nu > 0.4)"] - 3.0) < 0.3  # the spread of ν's windows: ±5 %
    assert shifted["0.4"]["profiles theta band (nu > 0.4)"] < 2.0  # θ's noise, not a shift: |z| ~ 0.7 ± 0.6
    assert same_trajectory({"0.2": tmp_path / "a", "0.4": tmp_path / "b"}) == 0.0


def test_a_design_names_the_sampling_the_sums_and_the_losses_cadence():
    """S, S/E and S/E/D: the losses follow the sums unless D is given (0 is the scene's default)."""
    assert design("0.4") == (0.4, 0, 0)
    assert design("2/20") == (2.0, 20, 0)
    assert design("2/20/10") == (2.0, 20, 10)
    with pytest.raises(ValueError, match="S/E/D"):
        design("2/20/10/5")


def test_the_overhead_benchmark_times_the_fast_preset_at_its_own_cadences():
    """worker_overhead's all-on row reads the -fast preset's sampling and sums from the shipped preset, in steps
    of the benchmark's δt: at the preset's δt the preset's own numbers, at half of it twice as many steps."""
    from shearstudy import scene as scene_mod
    from worker_overhead import preset_cadences, preset_windows

    for case in ("rotational", "nonrotational"):
        fast = scene_mod.shipped(f"paper-{case}-fast")
        m = fast.measure
        same = preset_cadences(case, fast.time.dt)
        assert same == {"measure.sample_every": m.sample_every, "measure.stress_every": m.stress_every,
                        "measure.dissipation_every": m.dissipation_every}
        assert preset_cadences(case, fast.time.dt / 2) == {k: 2 * v for k, v in same.items()}
        # and closes its windows and saves its files as the preset does (in time units, whatever δt)
        assert preset_windows(case) == {"measure.window": m.window, "time.checkpoint": fast.time.checkpoint}
