"""A per-window store of arrays in one ``.npz`` (windows × ...), rewritten atomically by :meth:`WindowStore.save`.

Used by the measurements whose results are per profile window (dissipation, stress, band line).  The windows
are kept in memory as they close and the file is rewritten when the measurement saves: the worker saves at
every checkpoint and when the run ends (:class:`shearstudy.dem.measurements.protocol.Measurement`).  A
rewrite at every window instead cost the file's whole size each time, so a run of W windows wrote about W²/2
windows' worth (rewriting an 800-unit seed of the fast preset window by window took 3.2 s; the run took
212 s, and the cost grows with the square of a run's length).  On resume the windows that end after the
checkpoint are dropped, so the file matches the samples kept.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


class WindowStore:
    """Windows [t_start, t_end] (2σ/U) each holding named arrays of fixed shape; ``static`` arrays once."""

    def __init__(self, path: Path, meta: dict, static: dict | None = None):
        self.path, self.meta, self.static = Path(path), dict(meta), dict(static or {})
        self.t_start: list[float] = []
        self.t_end: list[float] = []
        self.rows: dict[str, list] = {}
        self.unsaved = False  # windows appended (or dropped on resume) since the file was last written

    def resume(self, t_keep: float | None) -> None:
        """Keep the windows of an existing file that end at or before ``t_keep``; None: start afresh."""
        if t_keep is None or not self.path.exists():
            return
        data = load(self.path)
        keep = np.asarray(data["t_end"]) <= t_keep + 1e-9
        self.t_start = [float(x) for x in np.asarray(data["t_start"])[keep]]
        self.t_end = [float(x) for x in np.asarray(data["t_end"])[keep]]
        skip = {"t_start", "t_end", "meta", *self.static}
        self.rows = {k: list(np.asarray(v)[keep]) for k, v in data.items() if k not in skip}
        self.unsaved = not keep.all()

    def append(self, t0: float, t1: float, arrays: dict) -> None:
        """Add one window.  A field the earlier windows lack (a run resumed by a newer version that measures
        more) is NaN in them; a field this window lacks is NaN in it, so every field keeps one row per window."""
        n = len(self.t_start)
        for k, v in arrays.items():
            if k not in self.rows:
                self.rows[k] = [np.full(np.shape(v), np.nan) for _ in range(n)]
        for k, rows in self.rows.items():
            if k not in arrays:
                arrays = {**arrays, k: np.full(np.shape(rows[-1]), np.nan)}
        self.t_start.append(float(t0))
        self.t_end.append(float(t1))
        for k, v in arrays.items():
            self.rows[k].append(np.asarray(v))
        self.unsaved = True

    def save(self) -> None:
        """Write every window so far to the file (atomically), if any changed since the last save."""
        if not self.unsaved:
            return
        tmp = self.path.with_name(self.path.name + ".tmp.npz")
        np.savez(tmp, t_start=np.array(self.t_start), t_end=np.array(self.t_end), meta=np.array(json.dumps(self.meta)),
                 **self.static, **{k: np.array(v) for k, v in self.rows.items()})
        tmp.replace(self.path)
        self.unsaved = False


def load(path: str | Path) -> dict:
    """A window-store file as a dict of arrays plus ``meta`` (a dict)."""
    with np.load(path, allow_pickle=False) as f:
        out = {k: f[k] for k in f.files if k != "meta"}
        out["meta"] = json.loads(str(f["meta"])) if "meta" in f.files else {}
    return out
