"""The compiled stress sums (measure.compiled, shearstudy.dem.native) against the deck's LAMMPS variables.

The plugin's ``fix shearstudy/stress/bins`` must give the same per-slab sums as the atom-style variables and
``fix ave/chunk`` it replaces, in the channel and in the band frame.  Both run side by side in one real LAMMPS
instance of the quick scene, on one trajectory, with a band frame stored by hand in every atom (heights and
slopes that differ from atom to atom, disks crossing the periodic boundary between frames), and are compared
bit for bit.  On one process the plugin reads the pair style's per-atom virial itself while the variables read
``compute stress/atom``; on two ranks both read the compute.  A real run with ``measure.compiled = true`` writes
the same stress files as one without.  The hand-computed configurations of ``test_stress.py`` run both ways too.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem import native
from shearstudy.dem.run import run_scene
from shearstudy.runfolder import STRESS_BAND_PROFILES, STRESS_PROFILES
from small_systems import compiled_beside_variables, needs_plugin

pytestmark = needs_plugin


def _quick(**values):
    return scene_mod.shipped("quick").with_values({"measure.stress": True, "measure.band": True, **values})


def test_compiled_sums_equal_the_variables_bit_for_bit_on_one_trajectory():
    res = compiled_beside_variables()
    assert res["equal"] == [True] * 4  # four intervals, each with new per-atom frames
    assert res["every_disk_binned"] and res["loaded"]  # every disk in a ỹ bin, walls included; f·y, f·ỹ sums loaded
    assert res["crossed"] > 0  # some disks crossed x = L between frames: the unwrapped x is exercised
    # on one process every evaluation read the pair style's per-atom virial itself, ghost images included
    # (newton on), and still equalled the variables, which read compute stress/atom
    assert res["direct"] == res["evaluations"] > 0


@pytest.mark.parametrize("width", [0.5, 0.75])
def test_compiled_sums_equal_the_variables_bit_for_bit_at_other_slab_widths(width):
    # 0.5: 1/H exact, the plugin multiplies where the band variable divides; 0.75: it divides as the variable does
    res = compiled_beside_variables(intervals=2, bin_width=width)
    assert res["equal"] == [True] * 2 and res["every_disk_binned"] and res["loaded"]


@pytest.mark.full  # two MPI ranks: the plugin sums each rank's atoms and reduces them as fix ave/chunk does
def test_compiled_sums_equal_the_variables_on_two_mpi_ranks():
    mpiexec = Path(sys.executable).with_name("mpiexec")
    assert mpiexec.exists(), "no mpiexec beside this Python: the mpich wheel (a dependency of lammps[mpi]) installs one"
    # one write per rank ("RESULT {...}" as one string), so the two ranks' results cannot be cut into each other
    code = ("import json, sys, small_systems; "
            "sys.stdout.write('RESULT ' + json.dumps(small_systems.compiled_beside_variables()) + '\\n'); sys.stdout.flush()")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1]), "OMP_NUM_THREADS": "1"}
    out = subprocess.run([str(mpiexec), "-n", "2", sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    # the two ranks share one pipe: a result may follow another rank's output on the same line, so find each one
    decoder = json.JSONDecoder()
    results = [decoder.raw_decode(chunk)[0] for chunk in out.stdout.split("RESULT ")[1:]]
    assert len(results) == 2 and all(r["ranks"] == 2 for r in results)
    for r in results:
        assert r["equal"] == [True] * 4 and r["every_disk_binned"] and r["loaded"]
        assert r["direct"] == 0  # on two ranks a ghost's owner may be elsewhere: the plugin invokes the compute


def test_a_run_with_compiled_sums_writes_the_same_stress_files(tmp_path):
    values = {"time.t_end": 4.0, "measure.window": 2.0}
    runs = {}
    for compiled in (False, True):
        folder = tmp_path / f"compiled-{compiled}"
        run_scene(_quick(**values, **{"measure.compiled": compiled}), folder, progress=False)
        runs[compiled] = folder
    text = (runs[True] / "deck.lmp").read_text()
    assert native.FIX_STYLE in text and "ave/chunk" not in text.split("measure.stress")[1]
    assert native.FIX_STYLE not in (runs[False] / "deck.lmp").read_text()
    for name in (STRESS_PROFILES, STRESS_BAND_PROFILES):
        if not (runs[False] / name).exists():  # no band yet in so short a run: no band-frame windows
            assert not (runs[True] / name).exists()
            continue
        a, b = np.load(runs[False] / name), np.load(runs[True] / name)
        assert sorted(a.files) == sorted(b.files)
        for key in a.files:
            numeric = a[key].dtype.kind == "f"
            assert np.array_equal(a[key], b[key], equal_nan=numeric), (name, key)


def test_no_compiler_is_one_line_naming_the_field(monkeypatch):
    monkeypatch.setenv("CXX", "")
    monkeypatch.setenv("PATH", "")
    native.plugin_path.cache_clear()
    try:
        with pytest.raises(native.NativeUnavailable) as err:
            native.plugin_path()
        assert "measure.compiled" in str(err.value) and "\n" not in str(err.value)
        assert native.unavailable() == str(err.value)
    finally:
        monkeypatch.undo()
        native.plugin_path.cache_clear()
    assert native.plugin_path().exists()


def test_an_unwritable_cache_is_one_line_naming_the_folder(monkeypatch, tmp_path):
    blocked = tmp_path / "a-file"  # a file where the cache folder should be: no one can create folders in it
    blocked.write_text("")
    monkeypatch.setenv("SHEARSTUDY_CACHE", str(blocked))
    native.plugin_path.cache_clear()
    try:
        with pytest.raises(native.NativeUnavailable) as err:
            native.plugin_path()
        assert "SHEARSTUDY_CACHE" in str(err.value) and "\n" not in str(err.value)
    finally:
        monkeypatch.undo()
        native.plugin_path.cache_clear()
