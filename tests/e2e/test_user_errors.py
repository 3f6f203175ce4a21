"""What a user meets: every subcommand given a missing path, a folder of the wrong kind or a value of the wrong type
ends with exit 2 and one line naming what is wrong and what is allowed — never a traceback; a closed stdout
(`shearstudy check --keys | head`) ends quietly with exit 0.

Each user-error case runs the program's entry point, :func:`shearstudy.cli.main` (what `python -m shearstudy` and
the `shearstudy` script call), in this process, with its stderr captured at the file descriptor and every Python
warning counted as a line it would print: a process per case cost about a second each, mostly imports.  The
closed-stdout cases run the real program in a subprocess, since only a process has a stdout to close.  A case that
fails in a command owned elsewhere is marked ``xfail(strict=True)`` with the fix it needs, so it turns red once
fixed.
"""

import os
import re
import subprocess
import sys
import traceback
import warnings
from dataclasses import dataclass

import pytest
from repo_paths import REPO

QUICK_SCENE = str(REPO / "shearstudy" / "data" / "quick.toml")


@dataclass
class Case:
    argv: list
    names: str  # regex: the message names what is wrong (the offending path or value) ...
    allowed: str  # ... and what is allowed
    fix: str | None = None  # set: a known failure in a command owned elsewhere (xfail, strict)


def _cases(study, run, tmp):
    missing = str(tmp / "no-such-thing")
    folder = str(tmp)
    bad_scene, binary = tmp / "bad.toml", tmp / "picture.toml"  # written by the fixture
    out = str(tmp / "out")
    S = str(study)
    scene_ok = r"TOML|scene"
    return {
        # -- missing paths ---------------------------------------------------------------------------------------
        "run: missing scene": Case(["run", missing, "--out", out], re.escape(missing), r"not found|does not exist"),
        "run --resume: missing": Case(["run", "--resume", missing], re.escape(missing), r"run folder"),
        "deck: missing scene": Case(["deck", missing], re.escape(missing), r"not found|does not exist"),
        "check: missing scene": Case(["check", missing], re.escape(missing), r"not found|does not exist"),
        "sweep: missing scene": Case(["sweep", missing, "--out", out], re.escape(missing), r"not found|does not exist"),
        "sweep-summary: missing": Case(["sweep-summary", missing], re.escape(missing), r"sweep folder"),
        "steady --fit: missing": Case(["steady", "--e", "0.9", "--fit", missing], re.escape(missing),
                                      r"profile|run folder"),
        "hydro --from: missing": Case(["hydro", "--from", missing, "--out", out], re.escape(missing), r"run folder"),
        "collide --scene: missing": Case(["collide", "--scene", missing], re.escape(missing), r"not found|does not exist"),
        "cool --scene: missing": Case(["cool", "--scene", missing], re.escape(missing), r"not found|does not exist"),
        "study --runs: missing": Case(["study", "--quick", "--dem", "none", "--runs", missing, "--out", out],
                                      re.escape(missing), r"run folders|--runs"),
        "study --sensitivity: missing": Case(["study", "--quick", "--dem", "none", "--runs", str(study / "runs"),
                                              "--sensitivity", missing, "--out", out], re.escape(missing),
                                             r"results\.json|analysis/sensitivity"),
        "report --from: missing": Case(["report", "--from", missing, "--out", out + ".html"], re.escape(missing),
                                       r"study folder"),
        "report --notebook: missing": Case(["report", "--from", S, "--out", out + ".html", "--notebook", missing],
                                           re.escape(missing), r"ipynb"),
        # -- folders of the wrong kind -------------------------------------------------------------------------------
        "hydro --from: a study folder": Case(["hydro", "--from", S, "--out", out], re.escape(S), r"run folder"),
        "report --from: a run folder": Case(["report", "--from", str(run), "--out", out + ".html"], re.escape(str(run)),
                                            r"study folder"),
        "steady --fit: a study folder": Case(["steady", "--e", "0.9", "--fit", S], re.escape(S), r"profile|run folder"),
        "sweep-summary: a study folder": Case(["sweep-summary", S], re.escape(S), r"sweep folder"),
        "sweep-summary: a run folder": Case(["sweep-summary", str(run)], re.escape(str(run)), r"sweep folder"),
        "run --resume: a study folder": Case(["run", "--resume", S], re.escape(S), r"run folder"),
        "check: a folder": Case(["check", folder], re.escape(folder), scene_ok),
        "deck: a folder": Case(["deck", folder], re.escape(folder), scene_ok),
        "run: a folder as scene": Case(["run", folder, "--out", out], re.escape(folder), scene_ok),
        "sweep: a folder as scene": Case(["sweep", folder, "--out", out], re.escape(folder), scene_ok),
        "study --out: a file": Case(["study", "--quick", "--dem", "none", "--out", str(study / "results.json")],
                                    re.escape(str(study / "results.json")), r"folder"),
        "report --out: a folder": Case(["report", "--from", S, "--out", folder], re.escape(folder), r"HTML file|file"),
        # -- wrong types and values -----------------------------------------------------------------------------
        "check: wrong-typed scene": Case(["check", str(bad_scene)], r"particles\.n", r"whole number"),
        "deck: wrong-typed scene": Case(["deck", str(bad_scene)], r"box\.height", r"allowed range"),
        "check: a binary file": Case(["check", str(binary)], re.escape(str(binary)), scene_ok),
        "run: a binary file as scene": Case(["run", str(binary), "--out", out], re.escape(str(binary)), scene_ok),
        "run: --np not a number": Case(["run", "--np", "two"], r"--np.*two", r"int|number"),
        "sweep: bad --vary": Case(["sweep", QUICK_SCENE, "--vary", "bogus", "--out", out], r"bogus", r"KEY=V1"),
        "sweep: --seeds not a number": Case(["sweep", QUICK_SCENE, "--seeds", "x", "--out", out], r"--seeds.*'x'",
                                            r"int|number"),
        "theory coeffs: --e not a number": Case(["theory", "coeffs", "--e", "abc", "--nu", "0.1"], r"--e.*abc",
                                                r"float|number"),
        "theory coeffs: --e out of range": Case(["theory", "coeffs", "--e", "2", "--nu", "0.1"], r"--e.*'2'", r"0 < e <= 1"),
        "theory coeffs: --nu not numbers": Case(["theory", "coeffs", "--e", "0.9", "--nu", "a,b"], r"'a,b'",
                                                r"comma-separated"),
        "theory: no subcommand": Case(["theory"], r"WHAT", r"--help"),
        "steady: --tau not a number": Case(["steady", "--e", "0.9", "--tau", "x"], r"--tau.*'x'", r"float|number"),
        "steady: two modes": Case(["steady", "--e", "0.9", "--tau", "-0.001", "--p", "0.1", "--fit", S], r"exactly one",
                                  r"--tau and --p"),
        "hydro: --uniform not a number": Case(["hydro", "--uniform", "abc", "--out", out], r"--uniform.*abc",
                                              r"float|number"),
        "collide: bad --angles": Case(["collide", "--angles", "0:95:5"], r"0:95:5", r"0 <= angle < 90"),
        "collide: --phases zero": Case(["collide", "--phases", "0"], r"--phases.*'0'", r">= 1"),
        "cool: --n not a number": Case(["cool", "--n", "abc"], r"--n.*abc", r"1 <= n"),
        "cool: --nu out of range": Case(["cool", "--nu", "0.9"], r"--nu.*0\.9", r"0 < nu < 0\.82"),
        "study: bad --dem": Case(["study", "--out", out, "--dem", "most"], r"'most'", r"all.*usweep.*none"),
        "report: --timeout zero": Case(["report", "--from", S, "--out", out + ".html", "--timeout", "0"],
                                       r"--timeout.*'0'", r">= 1"),
        "check: --keys with a scene": Case(["check", "--keys", QUICK_SCENE], r"--keys", r"one or the other"),
    }


CASE_IDS = list(_cases(REPO / "s", REPO / "r", REPO / "t"))  # the ids only: paths are not touched here


@pytest.fixture(scope="module")
def cases(quick_study, tmp_path_factory):
    study, _ = quick_study
    tmp = tmp_path_factory.mktemp("user-errors")
    (tmp / "bad.toml").write_text('[particles]\nn = "many"\n[box]\nheight = -3\nnubar = 0.12\n[time]\nt_end = 10\n')
    (tmp / "picture.toml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe" * 20)
    return _cases(study, study / "runs" / "rotational-seed1", tmp)


def _run(argv, capfd, monkeypatch) -> tuple[int, str, list[str]]:
    """`shearstudy ARGV` through :func:`shearstudy.cli.main` in this process: (exit code, stdout, stderr lines
    with a line per warning raised)."""
    from shearstudy import cli

    monkeypatch.delenv("SHEARSTUDY_TRACEBACK", raising=False)
    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")  # what a process shows: not the categories Python hides by default
        for hidden in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
            warnings.simplefilter("ignore", hidden)
        try:
            code = cli.main(list(argv))
        except SystemExit as exc:
            code = exc.code
        except Exception:  # what a process would print as a traceback
            pytest.fail("Traceback (the program did not catch it):\n" + traceback.format_exc()[-1500:])
    out, err = capfd.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    return code, out, lines + [f"{w.category.__name__}: {w.message}" for w in caught]


@pytest.mark.parametrize("case_id", CASE_IDS)
def test_a_user_error_is_one_line_and_exit_2(case_id, cases, request, capfd, monkeypatch):
    case = cases[case_id]
    if case.fix:
        request.applymarker(pytest.mark.xfail(strict=True, reason=case.fix))
    code, out, lines = _run(case.argv, capfd, monkeypatch)
    assert code == 2, (code, lines[-5:], out[-300:])
    assert len(lines) == 1, lines
    msg = lines[0]
    assert msg.startswith("shearstudy") and "error:" in msg, msg
    assert re.search(case.names, msg), f"does not name what is wrong: {msg}"
    assert re.search(case.allowed, msg), f"does not name what is allowed: {msg}"


# -- a closed stdout --------------------------------------------------------------------------------------------
def _subcommands():
    from shearstudy.cli import build_parser

    import argparse

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    out = []
    for name, p in sub.choices.items():
        out.append([name])
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                out += [[name, n] for n in a.choices]
    return out


CLOSED = [["--help"], ["--version"]] + [c + ["--help"] for c in _subcommands()] + [
    ["check", "--keys"], ["check"], ["check", QUICK_SCENE], ["deck", QUICK_SCENE, "--out", "-"],
    ["theory", "coeffs", "--e", "0.9", "--nu", "0.05,0.1,0.2,0.3"], ["theory", "renorm", "--ebar", "0.9", "--mu", "0.2"],
    ["theory", "coeffs", "--e", "0.9", "--nu", "0.1", "--json"],
]


@pytest.mark.parametrize("argv", CLOSED, ids=[" ".join(a) for a in CLOSED])
def test_a_closed_stdout_ends_quietly(argv):
    """stdout is a pipe whose reader has already gone: every write fails with EPIPE, at once."""
    r, w = os.pipe()
    os.close(r)
    try:
        p = subprocess.run([sys.executable, "-m", "shearstudy", *argv], stdout=w, stderr=subprocess.PIPE, text=True,
                           timeout=300, env={**os.environ, "SHEARSTUDY_TRACEBACK": ""})
    finally:
        os.close(w)
    assert p.returncode == 0, p.stderr[-800:]
    assert p.stderr == "", p.stderr[-800:]


def test_a_closed_stdout_through_a_shell_pipe():
    """The user's own line: `shearstudy check --keys | head -1` prints one line and no error."""
    p = subprocess.run(f"'{sys.executable}' -m shearstudy check --keys | head -1", shell=True, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0 and len(p.stdout.splitlines()) == 1 and p.stderr == "", p.stderr
    assert p.stdout.startswith("particles.")
