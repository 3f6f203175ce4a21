"""The compiled stress sums (measure.compiled, shearstudy.dem.native) against the deck's LAMMPS variables.

The plugin's ``fix shearstudy/stress/bins`` must give the same per-slab sums as the atom-style variables and
``fix ave/chunk`` it replaces, in the channel and in the band frame.  Both run side by side in one real LAMMPS
instance of the quick scene, on one trajectory, with a band frame stored by hand in every atom (heights and
slopes that differ from atom to atom, disks crossing the periodic boundary between frames), and are compared
bit for bit.  A real run with ``measure.compiled = true`` writes the same stress files as one without.  The
hand-computed configurations of ``test_stress.py`` run both ways too.
"""

import os

import numpy as np
import pytest

from shearstudy import scene as scene_mod
from shearstudy.dem import deck, native
from shearstudy.dem.engine import new_lammps
from shearstudy.dem.run import run_scene
from shearstudy.runfolder import STRESS_BAND_PROFILES, STRESS_PROFILES
from small_systems import needs_plugin

pytestmark = needs_plugin


def _quick(**values):
    return scene_mod.shipped("quick").with_values({"measure.stress": True, "measure.band": True, **values})


def _array(lmp, fix, rows, cols):
    return np.array([[lmp.extract_fix(fix, 0, 2, r, c) for c in range(cols)] for r in range(rows)])


def test_compiled_sums_equal_the_variables_bit_for_bit_on_one_trajectory():
    s = _quick(**{"time.t_end": 2.0, "measure.window": 1.0})
    E, S = deck.stress_every(s), s.measure.sample_every
    g, gb = deck.stress_bins(s), deck.band_stress_bins(s)
    every = f"{E} {S // E} {S} stsa"
    compiled = [f"plugin load {native.plugin_path()}",
                f"fix cstress all {native.FIX_STYLE} {every} channel {g['y0']!r} {g['h']!r} {g['bins']}",
                f"fix cband all {native.FIX_STYLE} {every} band {gb['y0']!r} {gb['h']!r} {gb['bins']}"]
    setup = deck.shear_deck(s, dump_path=os.devnull).setup.splitlines()
    last = next(i for i, line in enumerate(setup) if line.startswith("fix             2d"))
    lmp = new_lammps()
    rng = np.random.default_rng(11)
    try:
        lmp.commands_string("\n".join(setup[:last] + compiled + setup[last:]))
        lmp.command("run 0 post no")
        n = lmp.extract_global("nlocal")
        for interval in range(4):
            # a frame per atom, as StressBand._set_frame stores it: height, slope, 1/sqrt(1 + slope²), unwrapped x
            slope = rng.uniform(-0.4, 0.4, n)
            frame = {"d_sbyc": rng.uniform(-3.0, 3.0, n), "d_sbsl": slope, "d_sbis": 1.0 / np.sqrt(1.0 + slope**2),
                     "d_sbx0": np.array(lmp.numpy.extract_compute("sbxu", 1, 1)[:n])}
            for name, values in frame.items():
                lmp.numpy.extract_atom(name)[:n] = values
            lmp.command(f"run {20 * S} pre no post no")  # 2 time units between frames: some disks cross x = L
            channel = _array(lmp, "stress", g["bins"], 10)
            band = _array(lmp, "stressband", gb["bins"], 9)
            assert np.array_equal(_array(lmp, "cstress", g["bins"], 10), channel)
            assert np.array_equal(_array(lmp, "cband", gb["bins"], 9), band)
            assert band[:, 0].sum() == pytest.approx(lmp.get_natoms())  # every disk in a ỹ bin, walls included
            assert np.abs(band[:, 3]).max() > 0 and np.abs(channel[:, 4]).max() > 0  # f·ỹ, f·y sums loaded
        x = np.array(lmp.numpy.extract_atom("x")[:n, 0])
        crossed = np.sum(np.abs(np.array(lmp.numpy.extract_compute("sbxu", 1, 1)[:n]) - x) > 1.0)
    finally:
        lmp.close()
    assert crossed > 0  # some disks crossed x = L between frames: the unwrapped x is exercised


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
