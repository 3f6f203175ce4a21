"""Distinct inputs never collide: two override sets that `check` accepts name distinct sweep points unless they
give the identical scene, and then the sweep refuses the duplicate instead of running one folder twice.  A
point is never reported as run by a process that does not exist."""

import json
import os
import platform
import tempfile
from pathlib import Path

import pytest
from fuzzing import BASE, KEY_NAMES, boundary_values
from hypothesis import assume, event, given
from hypothesis import strategies as st

from shearstudy.dem.sweep import identity_hash, points
from shearstudy.errors import SceneError
from shearstudy.runfolder import CLAIM, Claimed, RunFolder

#: keys the quick scene accepts across wide ranges (so that most drawn override sets are valid scenes)
POOL = {
    "particles.n": st.integers(50, 2000),
    "box.nubar": st.floats(0.01, 0.4),
    "walls.spacing": st.floats(0.3, 1.99),
    "walls.gamma": st.floats(0, 100),
    "walls.friction": st.booleans(),
    "contact.mu": st.floats(0, 1),
    "contact.kt": st.floats(1, 3000),
    "initial.theta": st.floats(0.01, 4),
    "time.seed": st.integers(1, 2**31 - 1),
    "measure.contacts": st.booleans(),
    "measure.dissipation": st.booleans(),
    "monitor.max_energy": st.floats(1, 1e6),
    "monitor.max_overlap": boundary_values("monitor.max_overlap"),
}


def _respell(overrides: dict, data) -> dict:
    """The same scene written differently: whole numbers as floats, defaults given explicitly."""
    out = {k: float(v) if isinstance(v, int) and not isinstance(v, bool) and data.draw(st.booleans()) else v
           for k, v in overrides.items()}
    for key in data.draw(st.lists(st.sampled_from(KEY_NAMES), max_size=3)):
        sec, _, name = key.partition(".")
        if key not in out and key != "contact.eta_n" and getattr(getattr(BASE, sec), name) is not None:
            out[key] = getattr(getattr(BASE, sec), name)
    return out


OVERRIDES = st.dictionaries(st.sampled_from(sorted(POOL)), st.none(), max_size=4)


@given(data=st.data())
def test_two_accepted_override_sets_get_distinct_points_unless_they_give_one_scene(data):
    a = {k: data.draw(POOL[k], label=k) for k in data.draw(OVERRIDES)}
    b = _respell(a, data) if data.draw(st.booleans()) else {k: data.draw(POOL[k], label=k)
                                                              for k in data.draw(OVERRIDES)}
    try:
        sa, sb = BASE.with_values(a), BASE.with_values(b)
    except SceneError:
        assume(False)
    same = sa == sb
    event("one scene" if same else "two scenes")
    assert (identity_hash(sa) == identity_hash(sb)) == same
    keys = sorted(set(a) | set(b))
    base_value = {k: getattr(getattr(BASE, k.split(".")[0]), k.split(".")[1]) for k in keys}
    zipped = {k: [a.get(k, base_value[k]), b.get(k, base_value[k])] for k in keys}
    if not keys:
        return
    if same:
        with pytest.raises(SceneError, match="gives the same scene"):
            points(BASE, {}, zipped=zipped)
    else:
        pts = points(BASE, {}, zipped=zipped)
        assert [p.scene for p in pts] == [sa, sb] and pts[0].key != pts[1].key


def _pid_max() -> int:
    try:
        return int(Path("/proc/sys/kernel/pid_max").read_text())
    except OSError:
        return 4_194_304  # Linux's largest


NO_PROCESS = st.one_of(st.integers(max_value=0), st.integers(_pid_max() + 1, 2**80), st.text(max_size=8), st.none(),
                       st.booleans(), st.floats(allow_nan=True), st.lists(st.integers(), max_size=2))


@given(pid=NO_PROCESS, shape=st.sampled_from(["object", "list", "garbage"]))
def test_a_claim_naming_no_live_process_is_taken_over_not_reported(pid, shape):
    """A claim whose PID is no process of this host (0 and -1 among them: kill() asks about process groups
    there), or whose claim.json is not a claim at all, is stale: the point is run, not reported as running."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = RunFolder(Path(tmp) / "point")
        (folder.path / CLAIM).mkdir(parents=True)
        holder = {"host": platform.node(), "pid": pid, "started": "then"}
        text = {"object": json.dumps(holder), "list": json.dumps([pid]), "garbage": "{pid: "}[shape]
        (folder.path / CLAIM / "claim.json").write_text(text)
        with folder.claim():
            mine = json.loads((folder.path / CLAIM / "claim.json").read_text())
            assert mine["pid"] == os.getpid() and mine["host"] == platform.node()
        assert not (folder.path / CLAIM).exists()


@given(host=st.sampled_from([platform.node(), "another-host"]))
def test_a_claim_of_a_live_process_is_reported_with_that_process(host):
    live = os.getppid() if host == platform.node() else 12345
    with tempfile.TemporaryDirectory() as tmp:
        folder = RunFolder(Path(tmp) / "point")
        (folder.path / CLAIM).mkdir(parents=True)
        (folder.path / CLAIM / "claim.json").write_text(json.dumps({"host": host, "pid": live, "started": "now"}))
        with pytest.raises(Claimed) as info:
            with folder.claim():
                pass
        assert info.value.holder["pid"] == live and f"process {live} on {host}" in str(info.value)
        assert (folder.path / CLAIM).exists()  # the other process's claim is left as it was
