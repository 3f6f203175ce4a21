"""Scene loading and validation: shipped scenes load, bad scenes name the field and its range."""

import tomllib
import math

import pytest
from repo_paths import INPUTS

from shearstudy import scene as scene_mod
from shearstudy.errors import SceneError

SHIPPED = list(scene_mod.SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_scenes_load(name):
    s = scene_mod.shipped(name)
    # L follows from N, Δ, ν̄: N π/4 = ν̄ L Δ
    assert s.particles.n * math.pi / 4 == pytest.approx(s.box.nubar * s.length * s.box.height, rel=1e-12)
    assert s.n_wall * s.wall_spacing == pytest.approx(s.length, rel=1e-12)


def test_embedded_default_is_the_shipped_quick_scene():
    assert scene_mod.load(None).to_dict() == scene_mod.shipped("quick").to_dict()


@pytest.mark.parametrize("name", SHIPPED)
def test_inputs_hold_unchanged_copies_of_the_shipped_scenes(name):
    """inputs/<name>.toml is the user-editable copy of the shipped scene (``shearstudy scene NAME`` writes one)."""
    assert (INPUTS / f"{name}.toml").read_text() == scene_mod.shipped_text(name), (
        f"inputs/{name}.toml drifted from shearstudy/data/{name}.toml: copy one onto the other")


def test_paper_scenes_use_paper_geometry():
    """The literal scenes and their -fast and -full presets: the paper's geometry and contact law; only the
    -fast presets may change δt (to what the time-step benchmark chose) and their cadences; every preset samples
    at its design's interval in time (analysis/benchmarks/make_presets.py writes them with it)."""
    from shearstudy.dem.deck import dissipation_every, stress_every
    from shearstudy.study.pipeline import FAST_SAMPLE_TIME, FAST_STRESS_CONTACTS, SAMPLE_TIME

    for name in SHIPPED[1:]:
        s = scene_mod.shipped(name)
        assert (s.particles.n, s.box.height, s.box.nubar) == (5000, 180.0, 0.121)
        assert s.contact.kn == 3000 and s.contact.eta_n == 3.0
        assert s.contact.tangential == ("nonrotational" not in name)
        if name.endswith(("-fast", "-full")):
            assert s.time.dt >= 4e-4 and s.time.stop == "steady" and s.time.steady_rule == "settled"
            fast = name.endswith("-fast")
            assert s.measure.sample_every * s.time.dt == pytest.approx(FAST_SAMPLE_TIME if fast else SAMPLE_TIME)
            # the sums' cadence: the fast design's fraction of a contact duration t_c, or the default (about half
            # a contact); the contacts' losses always keep the default (the loss is a pulse of one t_c)
            default = stress_every(s.with_values({"measure.stress_every": 0, "measure.dissipation_every": 0}))
            steps_per_contact = s.contact_time / s.dt_lammps
            assert stress_every(s) == (int(FAST_STRESS_CONTACTS * steps_per_contact) if fast else default)
            assert dissipation_every(s) == default and 0.3 < default / steps_per_contact <= 0.5
        if not name.endswith("-fast"):
            assert s.time.dt == 4e-4


def test_target_e_sets_eta_n_by_closed_form():
    s = scene_mod.shipped("quick")
    raw = s.to_dict()
    del raw["contact"]["eta_n"]
    raw["contact"]["target_e"] = 0.85
    t = scene_mod.from_dict(raw)
    assert t.e_pp_closed_form() == pytest.approx(0.85, abs=1e-12)
    # notes §6: ē = 0.85 needs η_n ≈ 4.0 for k_n = 3000
    assert t.eta_n == pytest.approx(4.0, abs=0.05)


def test_target_e_scene_round_trips_and_overrides_replace_eta_n():
    """A calibrated scene written to a run folder must load again (η_n is derived, not written),
    and a sweep override of target_e replaces the base scene's η_n (and back)."""
    s = scene_mod.shipped("paper-rotational")
    t = s.with_values({"contact.target_e": 0.85})
    assert t.e_pp_closed_form() == pytest.approx(0.85, abs=1e-12)
    assert scene_mod.from_dict(tomllib.loads(t.to_toml())) == t
    back = t.with_values({"contact.eta_n": 3.0})
    assert back.contact.target_e is None and back.eta_n == 3.0 and back == s


BASE = {"particles": {"n": 100}, "box": {"height": 20.0, "nubar": 0.1},
        "time": {"t_end": 4.0}, "measure": {"window": 2.0}}


def _with(section, key, value):
    raw = {k: dict(v) for k, v in BASE.items()}
    raw.setdefault(section, {})
    if value is None:
        raw[section].pop(key, None)
    else:
        raw[section][key] = value
    return raw


BAD = [
    # (section, key, value, words the message must contain)
    ("particles", "n", 0, ["particles.n", "[1, 2147483647]"]),
    ("particles", "n", 2.5, ["particles.n", "whole number"]),
    ("particles", "n", None, ["particles.n", "missing"]),
    ("particles", "diameter", -1.0, ["particles.diameter", "> 0"]),
    ("particles", "mass", 0.0, ["particles.mass", "> 0"]),
    ("box", "height", 0.0, ["box.height", "> 0"]),
    ("box", "nubar", 0.0, ["box.nubar", "(0, 0.4]"]),
    ("contact", "eta_n", -1.0, ["contact.eta_n", ">= 0"]),
    ("contact", "eta_n", 80.0, ["contact.eta_n", "2 k_n"]),
    ("time", "seed", 0, ["time.seed", "[1, "]),
    ("time", "checkpoint", 3.0, ["time.checkpoint", "whole number of windows"]),
    ("initial", "theta", 0.0, ["initial.theta", "> 0"]),
    ("monitor", "max_overlap", 2.0, ["monitor.max_overlap", "(0, 1]"]),
    ("contact", "calibrate", "measured", ["contact.calibrate", "only applies with contact.target_e"]),
    ("particles", "colour", "red", ["particles.colour", "unknown key"]),
    ("box", "nubar", 0.7, ["box.nubar", "(0, 0.4]"]),
    ("contact", "kt", 0.0, ["contact.kt", "> 0"]),
    ("box", "height", "tall", ["box.height", "number"]),
    ("box", "height", float("inf"), ["box.height", "finite"]),
    ("contact", "mu", 1.5, ["contact.mu", "[0, 1]"]),
    ("contact", "target_e", 1.2, ["contact.target_e", "(0, 1)"]),
    ("contact", "kn", 0.0, ["contact.kn", "> 0"]),
    ("walls", "U", float("nan"), ["walls.U", "finite"]),
    ("walls", "dynamics", "wobbly", ["walls.dynamics", "'constant'"]),
    ("walls", "spacing", 2.5, ["walls.spacing", "gap"]),
    ("time", "dt", 0.02, ["time.dt", "contact duration"]),
    ("time", "t_end", 4.1, ["measure.window", "whole windows"]),
    ("measure", "bin", 30.0, ["measure.bin", "channel height"]),
    ("measure", "bin", 0.7, ["measure.bin", "whole slabs"]),
    ("measure", "sample_every", 333, ["measure.sample_every", "divide"]),
    ("measure", "dump_every", 150, ["measure.dump_every", "multiple"]),
    ("measure", "tangential", True, ["measure.tangential", "unknown key"]),
]


@pytest.mark.parametrize("section,key,value,words", BAD, ids=[f"{b[0]}.{b[1]}={b[2]}" for b in BAD])
def test_bad_scene_message_names_field_and_range(section, key, value, words):
    with pytest.raises(SceneError) as info:
        scene_mod.from_dict(_with(section, key, value))
    msg = str(info.value)
    for w in words:
        assert w in msg, msg


def test_unknown_section_and_both_target_e_and_eta_n():
    with pytest.raises(SceneError, match="gravity: unknown key or section"):
        scene_mod.from_dict(dict(BASE, gravity={"g": 1.0}))
    raw = _with("contact", "target_e", 0.85)
    raw["contact"]["eta_n"] = 3.0
    with pytest.raises(SceneError, match="target_e and contact.eta_n are both given"):
        scene_mod.from_dict(raw)


def test_with_values_dotted_override_and_toml_round_trip(tmp_path):
    s = scene_mod.shipped("quick").with_values({"walls.spacing": 1.5, "time.seed": 7})
    assert s.walls.spacing == 1.5 and s.time.seed == 7
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    assert scene_mod.load(path) == s
