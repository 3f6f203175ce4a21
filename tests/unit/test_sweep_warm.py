"""Which point of a warm sweep continues which (shearstudy.dem.sweep_warm.parents), on hand-made sweeps."""

from shearstudy import scene as scene_mod
from shearstudy.dem import sweep, sweep_warm
from shearstudy.dem.sweep import parse_vary, points

TINY = {"name": "tiny", "particles": {"n": 60}, "box": {"height": 10.0, "nubar": 0.1}, "time": {"t_end": 4.0},
        "measure": {"window": 2.0}}


def _points(vary: list[str], seeds: int = 1):
    return points(scene_mod.from_dict(TINY), parse_vary(vary), seeds)


def test_a_line_of_points_grows_two_chains_from_its_middle():
    pts = _points(["walls.U=0.6,0.8,1.0,1.2,1.4"])
    assert sweep_warm.parents(pts) == [1, 2, None, 2, 3]


def test_unevenly_spaced_points_continue_their_nearest_neighbour():
    # U = 0.5, 0.6, 2.0: the medoid is 0.6 (summed distance 0.1 + 1.4); 0.5 continues it, 2.0 continues 0.6 too
    pts = _points(["walls.U=0.5,0.6,2.0"])
    assert sweep_warm.parents(pts) == [1, None, 1]


def test_seeds_keep_their_own_chains():
    pts = _points(["walls.U=0.8,1.0,1.2"], seeds=2)  # order: (U, seed) = (0.8,1) (0.8,2) (1.0,1) (1.0,2) ...
    par = sweep_warm.parents(pts)
    assert par == [2, 3, None, None, 2, 3]
    assert all(q is None or pts[q].seed == p.seed for p, q in zip(pts, par))


def test_a_grid_grows_from_its_centre_and_each_axis_counts_in_its_own_range():
    # walls.U spans 0.5 (0.75..1.25), initial.theta spans 2 (1..3): both scaled to 0..1, so the grid is square
    pts = _points(["walls.U=0.75,1.0,1.25", "initial.theta=1,2,3"])
    par = sweep_warm.parents(pts)
    centre = next(i for i, p in enumerate(pts) if p.overrides == {"walls.U": 1.0, "initial.theta": 2})
    assert par[centre] is None and par.count(None) == 1
    scales = sweep_warm._scales(pts)
    assert scales == {"walls.U": 0.5, "initial.theta": 2}
    for i, q in enumerate(par):
        if q is not None:  # every point continues a neighbour one grid step away (edges) or the centre's
            assert sweep_warm.distance(pts[i], pts[q], scales) == 0.5


def test_the_cli_offers_the_sweeps_starts():
    import argparse

    from shearstudy.commands import sweep as cmd

    ap = argparse.ArgumentParser()
    cmd.register(ap.add_subparsers())
    action = next(a for a in ap._subparsers._group_actions[0].choices["sweep"]._actions if a.dest == "warm")
    assert tuple(action.choices) == sweep.WARM
