"""Every scene key, given a value its declaration refuses, through every path that sets a key — the Python API
(``Scene.with_values``), a TOML scene file (``shearstudy check``, ``shearstudy run``) and a sweep
(``--vary``/``--zip``) — is refused before anything runs, naming the key, the value and what is allowed, with
exit 2, one line and no run folder.  Values at the ends of the allowed ranges are accepted (or refused by a rule
that names the keys it involves, never a crash) and an accepted scene reads back from its TOML unchanged."""

import math
import tempfile
import tomllib
from pathlib import Path

import pytest
from fuzzing import BASE, KEY_NAMES, QUICK, allowed_text, assert_refused, bad_values, boundary_values, run, scene_toml
from hypothesis import event, given
from hypothesis import strategies as st

from shearstudy import scene as scene_mod
from shearstudy.dem.deck import shear_deck
from shearstudy.errors import SceneError


def _bad_case():
    return st.sampled_from(KEY_NAMES).flatmap(lambda key: st.tuples(st.just(key), bad_values(key)))


def _problem_of(problems, key):
    own = [p for p in problems if p.startswith(f"{key} = ")]
    assert own, f"no problem names {key}: {problems}"
    return own[0]


@given(case=_bad_case())
def test_with_values_refuses_a_bad_value_naming_key_value_and_range(case):
    key, value = case
    with pytest.raises(SceneError) as info:
        BASE.with_values({key: value})
    msg = _problem_of(info.value.problems, key)
    assert msg.startswith(f"{key} = {value!r}"), msg
    assert allowed_text(key, value) in msg, msg


@given(case=_bad_case(), command=st.sampled_from(["check", "run"]))
def test_a_bad_value_in_a_scene_file_is_refused_before_anything_runs(case, command):
    key, value = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzzed.toml"
        path.write_text(scene_toml({key: value}), encoding="utf-8")
        read = tomllib.loads(path.read_text(encoding="utf-8"))[key.split(".")[0]][key.split(".")[1]]
        out = Path(tmp) / "out"
        rc, err, _ = run([command, path] + (["--out", out] if command == "run" else []))
        assert_refused(rc, err, str(path), f"{key} = {read!r}", allowed_text(key, read))
        assert not out.exists(), "a refused scene left a run folder"


def _cli_text(value):
    """A --vary value as typed: TOML for numbers and booleans, bare words as they are."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else "inf" if value > 0 else "-inf"
    return repr(value) if isinstance(value, (int, float)) else str(value)


def _sweep_value(v):
    """Values a command line can carry: scalars and words without a comma (the list separator)."""
    return isinstance(v, (bool, int, float)) or (isinstance(v, str) and "," not in v and v == v.strip() and v
                                                 and "\n" not in v and "\r" not in v)


@given(case=_bad_case().filter(lambda c: _sweep_value(c[1])), flag=st.sampled_from(["--vary", "--zip"]))
def test_a_bad_sweep_value_is_refused_before_any_point_runs(case, flag):
    key, value = case
    from shearstudy.dem.sweep import parse_value

    typed = parse_value(_cli_text(value))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep"
        rc, err, _ = run(["sweep", QUICK, flag, f"{key}={_cli_text(value)}", "--out", out])
        line = assert_refused(rc, err, key)
        if isinstance(typed, type(value)) and typed == value:  # the value arrived as given
            assert f"{key} = {typed!r}" in line and allowed_text(key, typed) in line, line
        assert not out.exists(), "a refused sweep made its folder"


def _accepted_again(s):
    """An accepted scene reads back from its TOML unchanged, `check` accepts the file, and its deck builds."""
    text = s.to_toml()
    assert scene_mod.from_dict(tomllib.loads(text)) == s
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "again.toml"
        path.write_text(text, encoding="utf-8")
        rc, err, out = run(["check", path])
        assert rc == 0 and out.startswith("scene is valid"), err
    deck = shear_deck(s).text
    assert f"run             {s.n_steps}" in deck and "nan" not in deck and "inf " not in deck


@given(data=st.data())
def test_values_at_the_ends_of_every_range_are_accepted_or_refused_by_a_named_rule(data):
    keys = data.draw(st.lists(st.sampled_from(KEY_NAMES), min_size=1, max_size=3, unique=True))
    overrides = {k: data.draw(boundary_values(k), label=k) for k in keys}
    try:
        s = BASE.with_values(overrides)
    except SceneError as exc:  # a rule between keys: it names them, and no value is refused by its own range
        event("refused by a rule between keys")
        for p in exc.problems:
            assert any(k in p for k in KEY_NAMES), p
            assert not any(p.startswith(f"{k} = {overrides[k]!r}: allowed range") for k in keys), p
        return
    event("accepted")
    _accepted_again(s)


#: values at the ends of their ranges that the quick scene must accept as they are
ENDS = [("contact.mu", 0.0), ("contact.mu", 1.0), ("box.nubar", scene_mod.NU_PLACEMENT_MAX), ("time.seed", 1),
        ("time.seed", scene_mod.INT_MAX), ("measure.blocks", 2), ("walls.gamma", 0.0), ("contact.eta_t", 0.0),
        ("contact.eta_n", 0.0), ("time.checkpoint", 0.0), ("measure.wall_every", 0), ("measure.stress_every", 0),
        ("measure.dump_every", 0), ("measure.band_frame_time", 0.0), ("monitor.max_overlap", 1.0),
        ("contact.target_e", math.nextafter(1.0, 0.0)), ("contact.target_e", 1e-9), ("measure.snapshots", ""),
        ("measure.wall_every", 1), ("measure.sample_every", 1), ("particles.n", 1000)]


@pytest.mark.parametrize("key,value", ENDS, ids=[f"{k}={v!r}" for k, v in ENDS])
def test_the_quick_scene_accepts_the_ends_of_the_ranges(key, value):
    s = BASE.with_values({key: value})
    sec, _, name = key.partition(".")
    assert getattr(getattr(s, sec), name) == value
    _accepted_again(s)


NAMES = st.one_of(st.text(max_size=20), st.sampled_from(["", "a\nrun 10", "../up", "/abs", ".hidden", "x" * 201,
                                                           "tab\there", "quick", "ok-name_2 σ"]))


@given(name=NAMES, description=st.text(max_size=40))
def test_names_and_descriptions_are_safe_or_refused_and_read_back(name, description):
    try:
        s = scene_mod.from_dict({**BASE.to_dict(), "name": name, "description": description})
    except SceneError as exc:
        assert any(p.startswith("name = ") for p in exc.problems), exc.problems
        assert "/" in name or "\\" in name or not name.isprintable() or name.startswith(".") or not name \
            or len(name.encode("utf-8", "surrogatepass")) > scene_mod.NAME_MAX or "\udcff" in name
        return
    assert "\n" not in s.name and "/" not in s.name and not s.name.startswith(".")
    deck = shear_deck(s).text
    assert deck.splitlines()[0].startswith("# shearstudy") and "\n" not in s.name
    _accepted_again(s)
