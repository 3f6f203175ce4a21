"""The per-window store the DEM measurements write (shearstudy.dem.measurements.windows)."""

import numpy as np

from shearstudy.dem.measurements.windows import WindowStore, load


def test_a_resumed_store_that_gains_a_field_keeps_one_row_per_window(tmp_path):
    """A run resumed by a version that measures more: the new field is NaN in the windows before, a field
    that stopped being written is NaN after, and resume still drops the windows after the checkpoint."""
    path = tmp_path / "w.npz"
    first = WindowStore(path, {"what": "test"}, static={"y_edges": np.arange(4.0)})
    first.append(0.0, 1.0, {"a": np.ones(3)})
    first.append(1.0, 2.0, {"a": 2 * np.ones(3)})
    assert not path.exists()  # windows are written when the measurement saves, not as they close
    first.save()
    written = path.stat().st_ino
    first.save()  # nothing new: the file is not rewritten (a rewrite replaces it by a new file)
    assert path.stat().st_ino == written
    again = WindowStore(path, {"what": "test"}, static={"y_edges": np.arange(4.0)})
    again.resume(2.0)
    again.append(2.0, 3.0, {"a": 3 * np.ones(3), "b": np.arange(3.0)})
    again.append(3.0, 4.0, {"b": np.ones(3)})
    again.save()
    d = load(path)
    assert d["t_end"].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert d["a"].shape == d["b"].shape == (4, 3)
    assert np.isnan(d["b"][:2]).all() and d["b"][2].tolist() == [0.0, 1.0, 2.0]
    assert d["a"][:3, 0].tolist() == [1.0, 2.0, 3.0] and np.isnan(d["a"][3]).all()
    cut = WindowStore(path, {"what": "test"}, static={"y_edges": np.arange(4.0)})
    cut.resume(2.5)
    assert cut.t_end == [1.0, 2.0] and len(cut.rows["b"]) == 2
