"""Every numeric option of every command: wrong types, NaN, inf, values outside its range and just past its open
ends are refused with exit 2 and one line naming the option, its allowed range and the text given — before
anything runs; the values at the ends of the range are taken as they are.  Ranges that depend on other options
or on the scene (hydro --times >= t0, cool --seed + --replicas, collide --speed and --dt, study and sweep
--seeds, run --t-end) are refused the same way, leaving no folder behind."""

import math
import string
import tempfile
from pathlib import Path

import pytest
from fuzzing import BASE, QUICK, assert_refused, run
from hypothesis import assume, given
from hypothesis import strategies as st

from shearstudy.cli import INT_MAX, allowed_range, build_parser
from shearstudy.theory.kinetic import NU_C


class Opt:
    """A numeric option: the argv that reaches it (with every required argument), its range and its kind."""

    def __init__(self, argv, opt, lo=None, hi=None, lo_open=False, hi_open=False, whole=False, symbol="x",
                 many=False, dest=None):
        self.argv, self.opt, self.lo, self.hi = argv, opt, lo, hi
        self.lo_open, self.hi_open, self.whole, self.symbol, self.many = lo_open, hi_open, whole, symbol, many
        self.dest = dest or opt.lstrip("-").replace("-", "_")

    @property
    def allowed(self):
        return allowed_range(self.lo, self.hi, self.lo_open, self.hi_open, self.symbol)

    def __repr__(self):
        return f"{self.argv[0]} {self.opt}"


E = dict(lo=0, hi=1, lo_open=True, symbol="e")
NU = dict(lo=0, hi=NU_C, lo_open=True, hi_open=True, symbol="nu")
POS = dict(lo=0, lo_open=True)
NONNEG = dict(lo=0)
COUNT = dict(lo=1, whole=True)
C_INT = dict(lo=1, hi=INT_MAX, whole=True, symbol="n")
MU = dict(lo=0, hi=1, symbol="mu")
STEADY = ["steady", "--e", "0.9", "--tau", "-0.01", "--p", "0.1", "--nubar", "0.1", "--height", "30"]
HYDRO = ["hydro", "--uniform", "0.1", "--e", "0.9", "--out", "OUT"]
OPTIONS = [
    Opt(["run"], "--np", **C_INT), Opt(["run"], "--threads", **C_INT), Opt(["run"], "--t-end", **POS),
    Opt(["sweep", QUICK, "--out", "OUT"], "--seeds", **C_INT), Opt(["sweep", QUICK, "--out", "OUT"], "--jobs", **C_INT),
    Opt(["theory", "coeffs", "--nu", "0.1"], "--e", **E),
    Opt(["theory", "coeffs", "--e", "0.9"], "--nu", many=True, **NU),
    Opt(["theory", "coeffs", "--e", "0.9", "--nu", "0.1", "--closure", "measured-cooling"], "--mu", **MU),
    Opt(["theory", "coeffs", "--e", "0.9", "--nu", "0.1", "--closure", "ekt"], "--ekt-c", **POS),
    Opt(["theory", "renorm", "--mu", "0.2"], "--ebar", lo=0, hi=1, lo_open=True, symbol="ebar"),
    Opt(["theory", "renorm", "--ebar", "0.9"], "--mu", **MU),
    *(Opt(STEADY, o, **kw) for o, kw in [("--e", E), ("--nubar", NU), ("--height", POS), ("--tau", {}),
                                         ("--p", POS), ("--cooling", POS), ("--bin", POS), ("--measured-tau", {}),
                                         ("--window", dict(whole=True)), ("--ekt-c", POS), ("--mu", MU)]),
    Opt(["steady", "--Phi", "0.24"], "--phi", **POS), Opt(["steady", "--phi", "0.2"], "--Phi", **NONNEG),
    Opt(["hydro", "--e", "0.9", "--out", "OUT"], "--uniform", **NU),
    *(Opt(HYDRO, o, **kw) for o, kw in [("--e", E), ("--t0", NONNEG), ("--times", dict(NONNEG, many=True)),
                                        ("--phi", NONNEG), ("--Phi", NONNEG), ("--h", POS), ("--height", POS),
                                        ("--theta0", POS), ("--lte-tol", POS), ("--mu", MU), ("--ekt-c", POS)]),
    Opt(["collide"], "--speed", **POS), Opt(["collide"], "--phases", **COUNT), Opt(["collide"], "--dt", **POS),
    Opt(["cool"], "--n", **C_INT), Opt(["cool"], "--nu", **NU), Opt(["cool"], "--theta0", **POS),
    Opt(["cool"], "--replicas", **COUNT), Opt(["cool"], "--seed", **C_INT),
    Opt(["study", "--out", "OUT", "--preset", "fast"], "--seeds", **COUNT),
    Opt(["report", "--from", "STUDY", "--out", "OUT.html"], "--timeout", **COUNT),
]


def test_the_table_covers_every_numeric_option_of_every_command():
    """A new numeric option is fuzzed too: every option whose type is one of cli.number's is in OPTIONS."""
    import argparse

    found = set()

    def walk(path, parser):
        for a in parser._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(path + [name], sub)
            elif a.type is not None and getattr(a.type, "__name__", "") in ("number", "whole number", "area_fraction",
                                                                            "area_fractions", "float", "int"):
                found.add((path[0], a.option_strings[0]))

    walk([], build_parser())
    covered = {(o.argv[0], o.opt) for o in OPTIONS}
    assert found <= covered, sorted(found - covered)


WORDS = st.text(string.ascii_letters + "_-:/", min_size=1, max_size=12).filter(
    lambda s: s.lower().strip("+-") not in ("nan", "inf", "infinity"))


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def _bad_texts(o: Opt):
    out = [st.sampled_from(["nan", "NaN", "inf", "-inf", "+inf", "1e400", "", " "]), WORDS]
    if o.lo is not None:
        edge = o.lo if o.lo_open else (o.lo - 1 if o.whole else math.nextafter(o.lo, -math.inf))
        out.append(st.one_of(st.just(edge), st.floats(1e-9, 1e300).map(lambda d: o.lo - d).filter(lambda v: v < o.lo)).map(_fmt))
    if o.hi is not None:
        edge = o.hi if o.hi_open else (o.hi + 1 if o.whole else math.nextafter(o.hi, math.inf))
        out.append(st.one_of(st.just(edge), st.floats(1e-9, 1e300).map(lambda d: o.hi + d).filter(lambda v: v > o.hi)).map(_fmt))
    if o.whole:
        out.append(st.integers(-10**6, 10**6).map(lambda i: f"{i}.5"))
    bad = st.one_of(*out)
    if o.many:  # one bad entry spoils the list
        bad = st.one_of(bad, st.tuples(st.just("0.1"), bad.filter(str.strip)).map(",".join))
    return bad


CASES = st.sampled_from(OPTIONS).flatmap(lambda o: st.tuples(st.just(o), _bad_texts(o)))


@given(case=CASES)
def test_a_bad_option_value_is_one_line_naming_the_option_its_range_and_the_value(case):
    o, text = case
    with tempfile.TemporaryDirectory() as tmp:
        argv = [a.replace("OUT", str(Path(tmp) / "out")) for a in o.argv] + [f"{o.opt}={text}"]
        rc, err, out = run(argv)
        allowed = o.allowed if o.allowed != "any" else "whole number" if o.whole else "finite number"
        assert_refused(rc, err, f"argument {o.opt}:", allowed, repr(text))
        assert not out and list(Path(tmp).iterdir()) == []


def _ends(o: Opt):
    """The ends of the range (just inside an open one) and a value well inside."""
    vals = []
    if o.lo is not None:
        vals.append(o.lo + 1 if o.lo_open and o.whole else math.nextafter(o.lo, math.inf) if o.lo_open else o.lo)
    if o.hi is not None:
        vals.append(o.hi - 1 if o.hi_open and o.whole else math.nextafter(o.hi, -math.inf) if o.hi_open else o.hi)
    if o.lo is None or o.hi is None:
        vals.append((o.lo or 0) + 1e6 if o.hi is None else o.hi - 1e6)
    return [int(v) if o.whole else float(v) for v in vals]


@pytest.mark.parametrize("o", OPTIONS, ids=repr)
def test_the_ends_of_every_option_range_are_taken_as_given(o):
    for v in _ends(o):
        args = build_parser().parse_args(o.argv + [f"{o.opt}={v!r}"])
        got = getattr(args, o.dest)
        assert got == ([v] if o.many else v) and type(got if not o.many else got[0]) is type(v), (o, v, got)


# -- ranges that depend on other options or on the scene ------------------------------------------------------
@given(t0=st.floats(0.5, 1e6), frac=st.floats(0, 0.999))
def test_hydro_output_times_before_t0_are_refused_before_the_output_folder_is_made(t0, frac):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        rc, err, _ = run(["hydro", "--uniform", "0.1", "--e", "0.9", "--height", "10", "--h", "2",
                          f"--t0={t0!r}", f"--times={t0 * frac!r}", "--out", out])
        assert_refused(rc, err, "--times", f"t0 = {t0:g}", "--t0")
        assert not out.exists()


@given(replicas=st.integers(2, 10**6), data=st.data())
def test_cool_seeds_past_a_c_int_are_refused(replicas, data):
    seed = data.draw(st.integers(INT_MAX - replicas + 2, INT_MAX))  # the last replica's seed passes INT_MAX
    rc, err, _ = run(["cool", "--seed", seed, "--replicas", replicas])
    assert_refused(rc, err, f"--seed {seed}", f"--replicas {replicas}", f"seed <= {INT_MAX}")


@given(factor=st.floats(1.0, 1e300, exclude_min=True), which=st.sampled_from(["--speed", "--dt"]))
def test_collide_speed_and_step_outside_what_the_contact_resolves_are_refused(factor, which):
    from shearstudy.dem.collide import max_speed, min_dt

    value = max_speed(BASE) / BASE.walls.U * factor if which == "--speed" else min_dt(BASE) / BASE.time_unit / factor
    assume(math.isfinite(value) and value > 0)
    rc, err, _ = run(["collide", f"{which}={value!r}"])
    limit = max_speed(BASE) / BASE.walls.U if which == "--speed" else min_dt(BASE) / BASE.time_unit
    assert_refused(rc, err, f"{which}:", f"{limit:.12g}", "quick")


@given(seeds=st.integers(100_001, 10**12))
def test_study_seeds_beyond_the_bound_are_refused_before_the_study_folder_is_made(seeds):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "study"
        rc, err, _ = run(["study", "--preset", "fast", "--seeds", seeds, "--out", out])
        assert_refused(rc, err, f"--seeds = {seeds}", "[1, 100000]")
        assert not out.exists()


@given(preset=st.text(string.ascii_letters + string.digits + "-_./", max_size=12).filter(lambda p: p not in ("fast", "full")))
def test_an_unknown_study_preset_is_refused_naming_the_shipped_ones(preset):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "study"
        rc, err, _ = run(["study", f"--preset={preset}", "--out", out] + (["--seeds", "2"] if not preset else []))
        assert_refused(rc, err, "--preset" if preset else "--seeds", "paper-rotational-fast" if preset else "--preset")
        assert not out.exists()


@given(seed=st.integers(2, INT_MAX), data=st.data())
def test_sweep_seeds_past_the_largest_seed_are_refused(seed, data):
    seeds = data.draw(st.integers(INT_MAX - seed + 2, INT_MAX))
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "s.toml"
        scene.write_text(BASE.with_values({"time.seed": seed}).to_toml())
        rc, err, _ = run(["sweep", scene, "--seeds", seeds, "--out", Path(tmp) / "sweep"])
        assert_refused(rc, err, f"--seeds = {seeds}", f"[1, {2**31 - seed}]")
        assert not (Path(tmp) / "sweep").exists()


@pytest.fixture(scope="module")
def prepared_run(tmp_path_factory):
    """A run folder as `shearstudy run` prepares it (scene, deck, provenance), nothing run."""
    from shearstudy.dem.run import prepare

    return prepare(BASE, tmp_path_factory.mktemp("resume") / "run")


@given(t_end=st.floats(1e-300, BASE.time.t_end))
def test_resume_t_end_not_beyond_the_cap_is_refused_and_changes_nothing(prepared_run, t_end):
    before = (prepared_run / "scene.toml").read_text()
    rc, err, _ = run(["run", "--resume", prepared_run, f"--t-end={t_end!r}"])
    assert_refused(rc, err, "--t-end", f"({BASE.time.t_end:g}, inf]")
    assert (prepared_run / "scene.toml").read_text() == before


@given(plan=st.one_of(st.tuples(st.just(False), st.just("fast"), st.one_of(st.none(), st.integers(1, 12))),
                      st.tuples(st.booleans(), st.just(""), st.none())))
def test_every_study_plan_is_made_of_valid_scenes_one_folder_each(plan):
    """What presets, seeds and the study's own overrides make of the shipped scenes are scenes `check` accepts,
    each seed in its own folder and with its own time.seed."""
    import tomllib

    from shearstudy import scene as scene_mod
    from shearstudy.study.pipeline import config, dem_plan

    quick, preset, seeds = plan
    cfg = config(quick, preset, seeds)
    runs = dem_plan(cfg, Path("runs"), Path("usweep"))
    folders = [f for _, f in runs]
    per_case = {case: len(cfg.seeds_of(case)) for case in cfg.scenes}
    assert len(set(folders)) == len(folders) == sum(per_case.values()) + len(cfg.u_values)
    if seeds is not None:
        assert set(per_case.values()) == {seeds}
    for s, folder in runs:
        if "-seed" in folder.name:
            assert folder.name.endswith(f"-seed{s.time.seed}")
        assert scene_mod.from_dict(tomllib.loads(s.to_toml())) == s
