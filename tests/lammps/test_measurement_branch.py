"""A study's measurement branch in real LAMMPS: a finished steady run that predates the band-frame stress is
continued from its final checkpoint with it on.

The parent is a small, strongly inelastic frictionless sheared gas (100 disks, Δ = 10σ, e = 0.8, steady after
t ≈ 10, as in ``test_local_run.py``) that stops at its steady state.  The band-frame lines are taken out of
its recorded deck, which leaves the folder as the code before that measurement wrote it (such a gas forms no
band, so it writes no ``stress-band.npz`` either way).  What is checked: the study sees the gap and branches
once (a second pass reuses the branch), the branch keeps the parent's physics and seed and starts from its
final state (the energy carries on from the parent's last sample), it stops by the same steadiness criterion,
and it is no seed of its own.  A run whose deck measured the band-frame stress is never branched.
"""

import re

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem import steadiness
from shearstudy.dem.deck import measures_band_stress
from shearstudy.errors import InputError
from shearstudy.dem.run import run_scene
from shearstudy.runfolder import DECK, RunFolder
from shearstudy.study import pipeline

pytestmark = pytest.mark.full  # a steady run and its branch (about 12 s); -m full in CI

PARENT = {"particles.n": 100, "box.height": 10.0, "box.nubar": 0.2, "contact.target_e": 0.8,
          "contact.tangential": False, "initial.theta": 0.3, "time.t_end": 80.0, "time.stop": "steady",
          "time.average": 20.0, "time.steady_block": 10.0, "time.checkpoint": 10.0, "measure.window": 5.0,
          "measure.stress": True, "measure.band": True, "time.seed": 3}


@pytest.fixture(scope="module")
def old_run(tmp_path_factory):
    """A finished steady run without the band-frame stress, and the scene it ran."""
    folder = tmp_path_factory.mktemp("branch") / "case-seed3"
    s = scene_mod.shipped("quick").with_values(PARENT)
    run_scene(s, folder, progress=False)
    rf = RunFolder(folder)
    assert rf.finished and not pipeline.lacks_band_stress(folder)  # today's deck measures it: nothing to add
    deck = rf.file(DECK).read_text().splitlines()
    old = [line for line in deck if not re.search(r"\b(sb\w*|stressband)\b", line)]
    assert len(old) < len(deck), "the deck has no band-frame stress lines"
    rf.file(DECK).write_text("\n".join(old) + "\n")
    assert not measures_band_stress(rf.file(DECK).read_text())
    return s, folder


def test_the_study_branches_a_run_without_the_band_frame_stress_once(old_run):
    s, folder = old_run
    assert pipeline.lacks_band_stress(folder)
    assert pipeline.band_stress_source(folder, 10.0, 30.0) is None  # nothing to take the band frame from yet
    said = []
    assert pipeline._run_one(s, folder, said.append) == folder
    bdir = pipeline.branch_folder(folder)
    assert any("branching" in m and bdir.name in m for m in said), said
    bf, pf = RunFolder(bdir), RunFolder(folder)
    assert bf.finished and measures_band_stress(bf.file(DECK).read_text())
    # the parent's physics and seed; only the cap differs (twice the averaging time, on the branch's own clock)
    differ = {k for sec, d in s.to_dict().items() if isinstance(d, dict)
              for k, v in d.items() if bf.scene().to_dict()[sec][k] != v}
    assert differ == {"t_end"} and bf.scene().time.t_end == 2 * s.time.average
    restarts = pf.restarts()
    assert bf.run_info()["branched_from"] == str(restarts[max(restarts)].resolve())
    # it starts from the parent's final state: the first sample carries on from the parent's last one
    E_parent, E_branch = pf.timeseries()["E"], bf.timeseries()["E"]
    jumps = np.abs(np.diff(E_parent[-50:]))
    assert abs(E_branch[0] - E_parent[-1]) <= 5 * jumps.max()
    # it stopped by the parent's criterion once steady for time.average, or at its cap when not steady by then
    # (in a gas this small the criterion's false alarms, ≈ 5 % per order parameter, can delay the onset)
    v = steadiness.of_run(bf)
    end = bf.summary()["t_end"]
    if v.t_steady is not None:
        assert end == pytest.approx(v.t_steady + s.time.average) or end == pytest.approx(2 * s.time.average)
    else:
        assert end == pytest.approx(2 * s.time.average)
    # a second pass reuses it
    stamp = bf.file("summary.json").stat().st_mtime_ns
    said.clear()
    pipeline._run_one(s, folder, said.append)
    assert not any("branching" in m for m in said) and bf.file("summary.json").stat().st_mtime_ns == stamp


def test_a_branch_without_a_band_gives_no_band_frame_data_and_is_no_seed(old_run):
    s, folder = old_run
    pipeline._run_one(s, folder, lambda m: None)
    assert pipeline.branch_folder(folder).is_dir()
    assert pipeline.band_stress_source(folder, 10.0, 30.0) is None  # no band formed, in the branch either
    with pytest.raises(InputError, match="band-frame profiles"):  # nor a band frame to judge its steadiness in
        steadiness.of_run(RunFolder(pipeline.branch_folder(folder)), frame="band")
    assert pipeline.case_folders(folder.parent, "case", log=lambda m: None) == [folder]
