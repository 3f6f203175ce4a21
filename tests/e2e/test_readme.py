"""The docs' promises, checked as a newcomer meets them: the README's Python example runs as written and prints
what it says; the commands it lists exist; every shell command README.md, docs/*.md and
analysis/benchmarks/CLUSTER.md tell a user to type is understood by the program it names.

A command is a line of a ```bash block (continued lines joined, ``&&`` chains split, comments dropped) or an
inline code span that starts with a program.  What "understood" means per program (:func:`_check`):

* ``shearstudy ...`` (also ``.venv/bin/shearstudy``, ``python -m shearstudy``): parsed by the CLI's own argparse
  with the same arguments (placeholders such as ``DIR`` or ``$SLURM_NTASKS`` given a value), and every
  ``inputs/`` or ``analysis/`` path it names exists; a synopsis (``[--json]``, ``a | b``) has every option it
  shows; a bare ``shearstudy NAME`` names a command that exists;
* ``python -m shearstudy.dem.worker`` (under ``mpiexec -n N``) and ``python analysis/benchmarks/run.py``: parsed by
  their own argparse;
* ``python -m pytest -m MARK``: MARK is a registered marker; the README's test command and the install line are
  what ``.ci/run`` runs; ``.ci/...`` scripts exist and are executable.

Long commands are parsed, not run.  Executed elsewhere on tiny scenes: CLUSTER.md's array line and
``sweep-summary`` (tests/lammps/test_sweep.py), ``shearstudy run --resume DIR`` as the interrupted run's message
says it (tests/lammps/test_signals.py), ``shearstudy run --json`` (tests/lammps/test_run.py); here the cheap ones.
"""

import argparse
import contextlib
import io
import os
import re
import shlex
import subprocess
import sys
import tomllib

import pytest
from repo_paths import BENCHMARKS, REPO

README = (REPO / "README.md").read_text()
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md")), BENCHMARKS / "CLUSTER.md"]
SHEARSTUDY = os.path.join(os.path.dirname(sys.executable), "shearstudy")

#: values for the placeholders the docs write in capitals (whole words) ...
PLACEHOLDERS = {"SCENE.toml": "scene.toml", "SCENE": "quick", "RUN_DIR": "runs/r", "DIR": "runs/d", "T": "200",
                "N": "2", "E": "0.9", "M": "0.2", "PATH": "deck.lmp", "REPORT.html": "report.html"}
#: ... and for the Slurm variables of CLUSTER.md (inside words too)
VARIABLES = {"$SLURM_NTASKS": "64", "$SLURM_ARRAY_TASK_ID": "7", "$SLURM_SUBMIT_DIR": "."}
#: how a command may start: the words before the program's own arguments
SHEARSTUDY_PROGRAMS = (["shearstudy"], [".venv/bin/shearstudy"], ["python", "-m", "shearstudy"])
#: an inline code span that is a command: a program and its arguments, or a script of .ci/ on its own
PROGRAM = re.compile(r"(shearstudy|python3?|mpiexec|\.venv/bin/\S+|\.) |\.ci/\S+$")


def _python_block() -> str:
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert len(blocks) == 1, "the README has one Python example"
    return blocks[0]


def test_the_python_example_runs_as_written(tmp_path):
    p = subprocess.run([sys.executable, "-c", _python_block()], cwd=tmp_path, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    nu = float(re.search(r"mean nu of the last window: ([0-9.eE+-]+)", p.stdout).group(1))
    assert abs(nu - 0.121) < 1e-9  # mass conservation of the slab profiles: Σ ν h = ν̄ Δ
    m = re.search(r"p = ([0-9.eE+-]+), tau = ([0-9.eE+-]+)", p.stdout)
    assert float(m.group(1)) > 0 and float(m.group(2)) < 0  # the walls drive the gas: τ opposes the motion
    assert (tmp_path / "runs" / "api-example" / "stress.npz").exists()
    assert re.search(r"hydro: [1-9]\d* output", p.stdout), p.stdout
    assert (tmp_path / "momentum_balance.png").stat().st_size > 10_000


def test_every_command_the_readme_lists_exists():
    """Each prints its --help (tests/e2e/test_user_errors.py runs every --help as a process of its own)."""
    from shearstudy.cli import build_parser

    listed = set(re.findall(r"^\| `shearstudy ([a-z-]+)", README, flags=re.M))
    assert {"run", "study", "report", "steady", "theory"} <= listed
    for name in sorted(listed):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as done:
            build_parser().parse_args([name, "--help"])
        assert done.value.code == 0 and f"usage: shearstudy {name}" in out.getvalue(), name


# -- every shell command of the docs ------------------------------------------------------------------------
def _commands(text: str) -> list[str]:
    """The shell commands of a Markdown text (module docstring)."""
    out = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = " ".join(re.sub(r"\s#.*$", "", line).split())
            if line and not line.startswith("#"):
                out += [part.strip() for part in line.split("&&")]
    prose = re.sub(r"```.*?```", "", text, flags=re.S)
    for span in re.findall(r"`((?:[^`\n]|\n(?!\s*\n))+)`", prose):  # a span may run on within its paragraph
        span = " ".join(span.replace("\\|", "|").split())  # a table cell escapes its pipes
        if PROGRAM.match(span):
            out.append(span)
    return out


def _is_synopsis(cmd: str) -> bool:
    return bool(re.search(r"[\[\]|()]", cmd))


def _check_synopsis(parser: argparse.ArgumentParser, cmd: str) -> None:
    """Every option a synopsis shows belongs to its command."""
    known = {s for a in parser._actions for s in a.option_strings}
    shown = set(re.findall(r"(?<![\w-])--?[A-Za-z][\w-]*", cmd))
    assert shown <= known, f"{cmd!r}: {sorted(shown - known)} are not options of `{parser.prog}`"


def _words(cmd: str) -> list[str]:
    for var, value in VARIABLES.items():
        cmd = cmd.replace(var, value)
    return [PLACEHOLDERS.get(w, w) for w in shlex.split(cmd)]


def _parse(parser: argparse.ArgumentParser, argv: list[str], cmd: str) -> argparse.Namespace:
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            return parser.parse_args(argv)
    except SystemExit as exc:
        code = exc.code
    pytest.fail(f"{cmd!r}: argparse refuses it (exit {code}): {err.getvalue().strip()}")


def _subparser(argv: list[str]) -> argparse.ArgumentParser:
    """The (sub)parser of the command that ``argv`` names (``theory coeffs ...`` -> that of ``coeffs``)."""
    from shearstudy.cli import build_parser

    p = build_parser()
    for word in argv:
        sub = next((a for a in p._actions if isinstance(a, argparse._SubParsersAction)), None)
        if sub is None or word not in sub.choices:
            break
        p = sub.choices[word]
    return p


def _check_shearstudy(argv: list[str], cmd: str) -> None:
    from shearstudy.cli import build_parser

    if argv and not argv[0].startswith("-"):
        assert _subparser(argv[:1]).prog.endswith(argv[0]), f"{cmd!r}: no such command"
    if _is_synopsis(cmd):
        return _check_synopsis(_subparser(argv), cmd)
    if len(argv) == 1 and not argv[0].startswith("-"):  # `shearstudy study` named in a sentence
        return
    _parse(build_parser(), argv, cmd)
    for w in argv:
        if w.startswith(("inputs/", "analysis/")):
            assert (REPO / w).exists(), f"{cmd!r}: {w} is not in the repository"


def _ci_commands() -> set[str]:
    """The commands .ci/run runs, quiet flags dropped (the docs show them without)."""
    out = set()
    for line in (REPO / ".ci" / "run").read_text().replace("\\\n", " ").splitlines():
        if line.lstrip().startswith("#"):
            continue
        for part in re.split(r"&&|\|\|", line):
            words = [w for w in shlex.split(part) if w not in ("--quiet", "-qq", "-q")]
            if words:
                out.add(" ".join(words))
    return out


def _check(cmd: str) -> None:
    """Fail unless ``cmd`` is understood by the program it names (module docstring)."""
    words = _words(cmd)
    if words[:1] == ["exec"]:  # a batch script's last line: the shell becomes the command
        words = words[1:]
    if words[:1] == ["mpiexec"]:  # the launcher: what matters is the program it launches
        words = words[3:] if words[1:2] == ["-n"] else words[1:]
        if not words:
            return
    if words[0] == "cd":
        return
    for prefix in SHEARSTUDY_PROGRAMS:
        if words[:len(prefix)] == prefix:
            return _check_shearstudy(words[len(prefix):], cmd)
    if words[:3] == ["python", "-m", "shearstudy.dem.worker"]:
        from shearstudy.dem.worker import build_parser

        _parse(build_parser(), words[3:], cmd)
        return
    if words[:2] == ["python", "analysis/benchmarks/run.py"]:
        import run as bench_run  # analysis/benchmarks/run.py (tests/conftest.py puts its folder on the path)

        parser = bench_run.build_parser()
        return _check_synopsis(parser, cmd) if _is_synopsis(cmd) else _parse(parser, words[2:], cmd)
    if words[1:3] == ["-m", "pytest"]:
        markers = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["markers"]
        registered = {m.split(":")[0].strip() for m in markers}
        args = words[3:]
        for i, w in enumerate(args):
            if w == "-m":
                assert args[i + 1] in registered, f"{cmd!r}: marker {args[i + 1]!r} is not registered"
        if words[0].startswith(".venv/"):  # the README's test command is what CI runs
            assert " ".join(words) in _ci_commands(), f"{cmd!r} is not what .ci/run runs"
        return
    if words[0].startswith(".ci/"):
        script = REPO / words[0]
        assert script.is_file() and os.access(script, os.X_OK), f"{cmd!r}: no executable {script}"
        return
    if words[:3] == ["python3", "-m", "venv"] or words[0] == ".venv/bin/pip":  # the install, as CI does it
        assert " ".join(words) in _ci_commands(), f"{cmd!r} is not what .ci/run runs"
        return
    if words[:2] == [".", ".venv/bin/activate"]:
        assert os.path.exists(os.path.join(sys.prefix, "bin", "activate")), cmd  # made by `python3 -m venv`
        return
    pytest.fail(f"{cmd!r}: a command the docs tell a user to type that no test checks (tests/e2e/test_readme.py)")


@pytest.mark.parametrize("doc", DOCS, ids=[str(d.relative_to(REPO)) for d in DOCS])
def test_every_shell_command_of_the_docs_is_understood_by_its_program(doc):
    cmds = _commands(doc.read_text())
    for cmd in cmds:
        _check(cmd)
    if doc.name in ("README.md", "CLUSTER.md"):
        assert cmds  # the extraction found the commands these files are about


def test_the_command_check_refuses_what_the_program_would():
    """The check above is not vacuous: an unknown option, a missing required one, a wrong value, a synopsis
    option the command lacks, a missing input, an unregistered marker, a program nobody checks."""
    for bad in ("shearstudy run --bogus", "shearstudy study --quick", "shearstudy run --np two",
                "shearstudy run [--fast]", "shearstudy bogus [--json]", ".venv/bin/shearstudy run inputs/no-such-scene.toml",
                "python -m pytest -m nightly", "shearstudy theory nope", "make all"):
        with pytest.raises((pytest.fail.Exception, AssertionError)):
            _check(bad)
    _check("shearstudy theory coeffs --e 0.9 --nu 0.1")
    assert _commands("x `shearstudy sweep-summary DIR` and `shearstudy.dem.band`\n```bash\n# note\n"
                     "a --b \\\n  c && d  # why\n```\nrun `shearstudy run\n--json` now\n") == [
        "a --b c", "d", "shearstudy sweep-summary DIR", "shearstudy run --json"]


def test_the_cheap_commands_run_as_written(tmp_path):
    """`shearstudy check --keys` lists the keys, and `python -m shearstudy` is the same program as `shearstudy`."""
    keys = subprocess.run([SHEARSTUDY, "check", "--keys"], capture_output=True, text=True, timeout=120)
    assert keys.returncode == 0 and "time.t_end" in keys.stdout and "measure.band" in keys.stdout
    as_module = subprocess.run([sys.executable, "-m", "shearstudy"], capture_output=True, text=True, timeout=120)
    as_script = subprocess.run([SHEARSTUDY], capture_output=True, text=True, timeout=120)
    assert as_module.returncode == as_script.returncode == 2 and as_module.stdout == as_script.stdout
    assert "usage: shearstudy" in as_module.stdout
