"""The file a warm start from a configuration reads (``initial.state``), mangled every way a file can be: a
scene that names it is accepted only when the file is a usable frame of the scene's own N and channel, and is
otherwise refused before anything runs, with one line naming ``initial.state``, through the Python API and
``shearstudy check`` alike.  Never a traceback."""

import json
import math
import tempfile
from pathlib import Path

import numpy as np
from fuzzing import BASE, assert_refused, run, scene_toml
from hypothesis import event, given
from hypothesis import strategies as st

from shearstudy.errors import SceneError

N = 300  # the quick scene's N, so that a well-formed frame of it is accepted
GOOD_META = {"L": BASE.length, "height": BASE.box.height, "n": N, "U": 1.0}

ARRAY = st.one_of(
    st.integers(0, 2 * N).map(lambda n: np.linspace(-1, 1, n)),  # the wrong length, or empty
    st.just(np.zeros((2, N))), st.just(np.zeros((3, N, 2))),  # frames, or a shape no frame has
    st.just(np.full(N, np.nan)), st.just(np.array(["a"] * N)), st.just(np.zeros(N)),
    st.just(np.full(N, 1e3)))  # outside the channel when it is y
META = st.one_of(
    st.just(GOOD_META),
    st.fixed_dictionaries({"L": st.one_of(st.floats(allow_nan=True), st.text(max_size=3), st.none()),
                           "height": st.floats(-1e3, 1e3)}),
    st.just([1, 2]), st.just("not json {"), st.just({}))


def _write(path: Path, meta, arrays: dict) -> None:
    text = meta if isinstance(meta, str) else json.dumps(meta)
    np.savez(path, meta=np.array(text), **arrays)


@given(meta=st.one_of(st.just(GOOD_META), META),
       drop=st.one_of(st.just(set()), st.sets(st.sampled_from(["x", "y", "ux", "uy", "omega", "meta"]))),
       bad=st.one_of(st.just({}), st.dictionaries(st.sampled_from(["x", "y", "ux", "uy", "omega"]), ARRAY, max_size=2)))
def test_a_mangled_configuration_is_refused_naming_initial_state(meta, drop, bad):
    arrays = {k: np.zeros(N) for k in ("x", "y", "ux", "uy", "omega")}
    arrays["x"] = np.linspace(0, BASE.length, N, endpoint=False)
    arrays.update(bad)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "state.npz"
        kept = {k: v for k, v in arrays.items() if k not in drop}
        if "meta" in drop:
            np.savez(path, **kept)
        else:
            _write(path, meta, kept)
        usable = meta == GOOD_META and not drop & {"x", "y", "ux", "uy", "meta"} and all(
            np.asarray(v).shape in ((N,), (2, N)) and np.asarray(v).dtype.kind == "f"
            and np.all(np.isfinite(np.asarray(v, float))) for v in kept.values()) \
            and len({np.asarray(v).shape for v in kept.values()}) == 1 \
            and float(np.abs(np.asarray(kept["y"])[-1] if np.ndim(kept["y"]) == 2 else kept["y"]).max()) <= BASE.box.height / 2
        try:
            BASE.with_values({"initial.state": str(path)})
            accepted = True
        except SceneError as exc:
            accepted = False
            assert any(p.startswith("initial.state = ") for p in exc.problems), exc.problems
        event("accepted" if accepted else "refused")
        assert accepted == usable, (meta, drop, {k: np.asarray(v).shape for k, v in kept.items()})
        if not accepted:  # the same file through the command line: one line, exit 2, no run folder
            toml = Path(tmp) / "scene.toml"
            toml.write_text(scene_toml({"initial.state": str(path)}))
            rc, err, _ = run(["check", toml])
            assert_refused(rc, err, "initial.state")
