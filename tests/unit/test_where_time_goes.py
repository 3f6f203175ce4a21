"""The drift correction of analysis/benchmarks/where_time_goes.py on sample counts whose answer is known."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "analysis" / "benchmarks"))
from where_time_goes import YARDSTICK, per_step, yardstick  # noqa: E402

INTEGRATOR, MOVE = (f"liblammps.so: {YARDSTICK[0]}", f"liblammps.so: {YARDSTICK[2]}")
PAIR, PLUGIN, PYTHON = "liblammps.so: Pair", "stress_bins.so: evaluate", "libpython3.11.so: eval"


def _run(steps: int, slowness: float, per_step_cost: dict, setup: dict) -> dict:
    """Samples of one run: each function's cost per step times the steps, plus its start-up, all times the
    machine's slowness in that run (samples per unit of work)."""
    keys = set(per_step_cost) | set(setup)
    return {k: round(slowness * (per_step_cost.get(k, 0.0) * steps + setup.get(k, 0.0))) for k in keys}


def test_a_run_on_a_slower_machine_costs_the_same_in_yardsticks_and_start_up_drops_out():
    cost = {INTEGRATOR: 30.0, MOVE: 10.0, PAIR: 50.0, PLUGIN: 8.0, PYTHON: 2.0}  # samples per step at speed 1
    setup = {PYTHON: 40000.0, PAIR: 500.0}  # imports and the first neighbour list: not per step
    short, long = _run(1000, 1.0, cost, setup), _run(4000, 2.0, cost, setup)  # the longer run on a machine half as fast
    assert yardstick(long) == 2 * 40 * 4000
    got = per_step(short, long, (1000, 4000), corrected=True)
    want = {k: c / 40.0 for k, c in cost.items()}  # in yardsticks: the integrator and the walls' motion sum to 1
    assert got == pytest.approx(want, rel=1e-6)
    assert got[INTEGRATOR] + got[MOVE] == pytest.approx(1.0, rel=1e-9)
    raw = per_step(short, long, (1000, 4000), corrected=False)
    assert raw[PLUGIN] > 2.3 * cost[PLUGIN]  # uncorrected, the slow phase and the start-up both leak in
