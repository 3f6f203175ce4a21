"""Sweep points are named by what their scene sets beyond the defaults, so a new defaulted key renames nothing."""

import dataclasses
import json


from repo_paths import ANALYSIS
from shearstudy import scene as scene_mod
from shearstudy.dem import sweep


def _point(base, overrides, seed=1):
    return sweep.Point(overrides, seed, base.with_values({**overrides, "time.seed": seed}))


def test_a_new_scene_key_with_a_default_changes_no_hash(monkeypatch):
    base = scene_mod.shipped("quick")
    before = [_point(base, {"walls.spacing": s}, k).key for s in (1.0, 1.5) for k in (1, 2)]
    # a future release adds measure.new_thing = 3 (default): every existing point keeps its name
    Measure = dataclasses.make_dataclass(
        "Measure", [("new_thing", int, scene_mod.spec(3, lo=0, doc="a key added later"))], bases=(scene_mod.Measure,),
        frozen=True)
    monkeypatch.setitem(scene_mod.SECTIONS, "measure", Measure)
    grown = scene_mod.from_dict(base.to_dict())
    assert "new_thing" in grown.to_dict()["measure"]  # the key exists and is written out ...
    after = [_point(grown, {"walls.spacing": s}, k).key for s in (1.0, 1.5) for k in (1, 2)]
    assert after == before  # ... but names no point differently
    # giving it a non-default value is a different physics: a different name
    assert _point(grown, {"measure.new_thing": 4}).key != _point(grown, {}).key


def test_hash_depends_on_physics_and_seed_not_on_how_it_was_given():
    base = scene_mod.shipped("quick")
    a = _point(base, {"walls.spacing": 1.5})
    assert a.key == _point(base, {"walls.spacing": 1.5}).key
    assert a.key != _point(base, {"walls.spacing": 1.6}).key
    assert a.key != _point(base, {"walls.spacing": 1.5}, seed=2).key
    # an override equal to the default is the same point as no override
    assert _point(base, {"walls.friction": True}).key == _point(base, {}).key


def test_committed_sensitivity_points_carry_their_identity_hash():
    """Every committed point folder is named by the hash of its own recorded scene (migrated once)."""
    folders = sorted((ANALYSIS / "sensitivity" / "points").glob("*/*/statepoint.json"))
    assert len(folders) == 63
    for sp_path in folders:
        sp = json.loads(sp_path.read_text())
        assert sweep.identity_hash(scene_mod.from_dict(sp["scene"])) == sp["hash"] == sp_path.parent.name
