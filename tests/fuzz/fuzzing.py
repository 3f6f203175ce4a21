"""What the fuzz tests share: the real program run in-process, the check of a refusal, and strategies of bad and
valid values for every scene key, read from the scene's own declaration (``shearstudy.scene.SECTIONS``)."""

import contextlib
import io
import json
import math
from dataclasses import fields
from importlib import resources

from hypothesis import strategies as st

from shearstudy import cli
from shearstudy import scene as scene_mod

BASE = scene_mod.load(None)  # the embedded quick scene
QUICK = str(resources.files("shearstudy").joinpath("data/quick.toml"))

#: (dotted key, dataclass field) of every scene key
KEYS = [(f"{sec}.{f.name}", f) for sec, cls in scene_mod.SECTIONS.items() for f in fields(cls)]
KEY_NAMES = [k for k, _ in KEYS]
FIELD = dict(KEYS)


def run(argv):
    """``shearstudy ARGV`` in this process: (exit code, stderr, stdout)."""
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = cli.main([str(a) for a in argv])
    return rc, err.getvalue(), out.getvalue()


def assert_refused(rc, err, *fragments):
    """Exit 2 with one line on stderr, ``shearstudy ...: error: ...``, holding every fragment; no traceback."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert "Traceback" not in err, err[-2000:]
    assert rc == 2, (rc, err[-1000:])
    assert len(lines) == 1, err[-2000:]
    assert lines[0].startswith("shearstudy") and ": error: " in lines[0], lines[0]
    for f in fragments:
        assert f in lines[0], f"{f!r} not in: {lines[0][:2000]}"
    return lines[0]


def kind(f) -> str:
    t = f.type if isinstance(f.type, str) else f.type.__name__
    return "bool" if t.startswith("bool") else "int" if t.startswith("int") else "str" if t.startswith("str") \
        else "float"


def allowed_text(key: str, value=None) -> str:
    """What the message of ``value``, refused by the key's own declaration, says is allowed."""
    f = FIELD[key]
    m = f.metadata
    if kind(f) == "bool":
        return "true or false"
    if m["choices"]:
        return "must be one of " + ", ".join(map(repr, m["choices"]))
    if kind(f) == "str":
        if not isinstance(value, str):
            return "must be a string"
        return "a shipped name" if key in SOURCES else "comma-separated positive times"
    return scene_mod._describe_range(m)


#: the free-text keys that name a file (a warm start's source, a profile or a configuration), refused when that
#: file is not usable; each with the shipped names it also takes
PROFILE = "initial.profile"
STATE = "initial.state"


def _shipped(key: str) -> tuple[str, ...]:
    from shearstudy.profiles import SHIPPED_STEADY
    from shearstudy.states import SHIPPED_STATES

    return {PROFILE: SHIPPED_STEADY, STATE: SHIPPED_STATES}[key]


SOURCES = (PROFILE, STATE)


def _not_a_source(key: str, text: str) -> bool:
    from pathlib import Path

    return text not in ("", *_shipped(key)) and not Path(text).exists()


# -- values -------------------------------------------------------------------------------------------------
TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x7f"), max_size=30)
HUGE_TEXT = st.integers(1000, 100_000).map(lambda n: "x" * n)
FOREIGN = st.one_of(TEXT, HUGE_TEXT, st.lists(st.integers(), min_size=0, max_size=3),
                    st.dictionaries(st.sampled_from("ab"), st.integers(), max_size=2))
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
MAGNITUDE = st.floats(1e-12, 1e300)


def _below(lo, closed):
    edge = st.just(math.nextafter(lo, -math.inf)) if closed else st.just(float(lo))
    return st.one_of(edge, MAGNITUDE.map(lambda d: lo - d).filter(lambda v: v < lo))  # lo - 1e-12 may round to lo


def _above(hi, closed):
    edge = st.just(math.nextafter(hi, math.inf)) if closed else st.just(float(hi))
    return st.one_of(edge, MAGNITUDE.map(lambda d: hi + d).filter(lambda v: v > hi))


def _is_snapshot_list(text: str) -> bool:
    try:
        times = [float(x) for x in text.replace(";", ",").split(",") if x.strip()]
    except ValueError:
        return False
    return all(math.isfinite(t) and t > 0 for t in times)


def bad_values(key: str):
    """Values that the key's own declaration refuses: wrong types, non-finite, out of range, boundaries just
    outside, non-whole numbers for whole keys, strings that are no choice, empty and huge strings."""
    f = FIELD[key]
    m, k = f.metadata, kind(f)
    if k == "bool":
        return st.one_of(st.integers(), st.floats(allow_nan=False), NON_FINITE, FOREIGN)
    if k == "str":
        if m["choices"]:
            return st.one_of(TEXT.filter(lambda s: s not in m["choices"]), HUGE_TEXT, st.booleans(), st.integers(),
                             NON_FINITE, st.lists(st.integers(), max_size=2))
        bad_text = st.one_of(st.sampled_from(["nan", "inf", "-1", "0", "1, x", "20;;-3", "1e400", "abc"]),
                             TEXT.filter(lambda s: not _is_snapshot_list(s)))
        if key in SOURCES:
            bad_text = st.one_of(st.sampled_from(["nan", "no/such/run", "paper-sideways"]), TEXT).filter(
                lambda text, key=key: _not_a_source(key, text))
        return st.one_of(bad_text, st.booleans(), st.integers(), NON_FINITE)
    out = [NON_FINITE, st.booleans(), FOREIGN]
    if m["lo"] is not None:
        out.append(_below(m["lo"], not m["lo_open"]))
    if m["hi"] is not None:
        out.append(_above(m["hi"], not m["hi_open"]))
    if k == "int":
        lo = m["lo"] if m["lo"] is not None else -10**6
        out.append(st.integers(lo, lo + 10**6).map(lambda i: i + 0.5))  # not whole
        if m["lo"] is not None:
            out.append(st.integers(max_value=m["lo"] - 1))
        if m["hi"] is not None:
            out.append(st.integers(min_value=m["hi"] + 1))
    return st.one_of(*out)


def boundary_values(key: str):
    """Values at (or just inside) the ends of the key's allowed range, plus the default and the choices: each
    one the declaration allows (a cross rule may still refuse it)."""
    f = FIELD[key]
    m, k = f.metadata, kind(f)
    if k == "bool":
        return st.booleans()
    if k == "str":
        if key in SOURCES:
            return st.sampled_from(["", *_shipped(key)])
        return st.sampled_from(m["choices"]) if m["choices"] else st.sampled_from(["", "1", "5, 10", "0.5;100"])
    ends = []
    if m["lo"] is not None:
        ends.append(m["lo"] + (1 if k == "int" else 0) if m["lo_open"] else m["lo"])
        if m["lo_open"] and k == "float":
            ends[-1] = math.nextafter(m["lo"], math.inf)
    if m["hi"] is not None:
        ends.append((m["hi"] - 1 if k == "int" else math.nextafter(m["hi"], -math.inf)) if m["hi_open"] else m["hi"])
    if f.default not in (None, scene_mod.REQUIRED):
        ends.append(f.default)
    if k == "int":
        return st.one_of(st.sampled_from(ends), st.integers(m["lo"] or 0, m["hi"] or 10**9))
    hi = m["hi"] if m["hi"] is not None else 1e6
    return st.one_of(st.sampled_from(ends), st.floats(m["lo"] or 0.0, hi, allow_nan=False,
                                                      exclude_min=m["lo_open"], exclude_max=m["hi_open"]))


def toml_literal(v) -> str:
    """``v`` as a TOML value (written independently of the package's own writer)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # JSON's escapes are TOML's (no surrogates, no DEL here)
    if isinstance(v, list):
        return "[" + ", ".join(map(toml_literal, v)) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_literal(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def scene_toml(overrides: dict) -> str:
    """The quick scene's TOML with dotted keys set to raw values (any TOML value)."""
    raw = BASE.to_dict()
    for key, value in overrides.items():
        sec, _, k = key.partition(".")
        raw[sec][k] = value
    lines = [f"{k} = {toml_literal(v)}" for k, v in raw.items() if not isinstance(v, dict)]
    for sec, table in raw.items():
        if isinstance(table, dict):
            lines += [f"[{sec}]"] + [f"{k} = {toml_literal(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
