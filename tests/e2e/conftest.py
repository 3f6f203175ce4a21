"""What the end-to-end tests share: one real quick study (LAMMPS, theory, FiPy) and one report of it per session.

The study and its report are made in the background: when collection ends and some collected test needs them,
a thread runs ``shearstudy study --quick`` and then ``shearstudy report`` (each a process of its own), and the
tests that need them run last (:func:`pytest_collection_modifyitems`), so on a machine with two cores the study
runs beside the rest of the suite instead of before it.  The fixtures wait for the thread and fail, with the
command's output, if a command failed.

``SHEARSTUDY_TEST_STUDY=DIR`` reuses a quick study folder made earlier with
``shearstudy study --quick --out DIR --sensitivity analysis/sensitivity`` instead of running one (for iterating
on the report and figure tests locally; CI leaves it unset and runs the study).
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest
from repo_paths import ANALYSIS

SHEARSTUDY = str(Path(sys.executable).parent / "shearstudy")


class Background:
    """The session's quick study, then its report, made by commands run one after the other in a thread."""

    def __init__(self, report: bool):
        given = os.environ.get("SHEARSTUDY_TEST_STUDY")
        self.tmp = Path(tempfile.mkdtemp(prefix="shearstudy-e2e-"))
        self.study = Path(given) if given else self.tmp / "study"
        self.html = self.tmp / "report" / "report.html"
        self.commands = [] if given else [("study", [SHEARSTUDY, "study", "--quick", "--out", str(self.study),
                                                     "--sensitivity", str(ANALYSIS / "sensitivity")])]
        if report:
            self.html.parent.mkdir()
            self.commands.append(("report", [SHEARSTUDY, "report", "--from", str(self.study), "--out", str(self.html),
                                             "--band2d", str(ANALYSIS / "band2d")]))
        self.done = {name: threading.Event() for name, _ in self.commands}
        self.result: dict[str, subprocess.CompletedProcess] = {}
        self.proc: subprocess.Popen | None = None
        self.stopped = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        for name, cmd in self.commands:
            if self.stopped:
                break
            self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            try:
                out, err = self.proc.communicate(timeout=900)
            except subprocess.TimeoutExpired:
                self.proc.kill()  # its DEM workers stop by themselves when their parent dies
                out, err = self.proc.communicate()
            self.result[name] = subprocess.CompletedProcess(cmd, self.proc.returncode, out, err)
            self.done[name].set()
            if self.proc.returncode != 0:
                break
        for event in self.done.values():  # a step that never ran: its waiter sees no result
            event.set()

    def wait(self, name: str) -> subprocess.CompletedProcess | None:
        """The finished command ``name``, or None for a study given by the environment."""
        if name == "study" and name not in self.done:
            return None
        assert name in self.done, f"{name} was not started: no collected test asked for it"
        self.done[name].wait()
        p = self.result.get(name)
        assert p is not None, f"{name} did not run: the study before it failed"
        assert p.returncode == 0, f"shearstudy {name} failed:\n" + p.stderr[-3000:] + p.stdout[-2000:]
        return p

    def stop(self):
        """End a command still running (an interrupted session) and remove the temporary folder."""
        self.stopped = True
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
        self.thread.join(timeout=60)
        shutil.rmtree(self.tmp, ignore_errors=True)


_BACKGROUND: dict[str, Background] = {}


def _background(report: bool = True) -> Background:
    """The session's background study (started here if collection did not start it)."""
    if "quick" not in _BACKGROUND:
        _BACKGROUND["quick"] = Background(report)
    return _BACKGROUND["quick"]


def _needs(item, name: str) -> bool:
    return name in getattr(item, "fixturenames", ())


def pytest_collection_modifyitems(config, items):
    """The tests that need the quick study run after every other test (in their own order)."""
    items.sort(key=lambda item: _needs(item, "quick_study"))  # a stable sort: False (the others) first


def pytest_collection_finish(session):
    if not session.config.option.collectonly and any(_needs(i, "quick_study") for i in session.items):
        _background(report=any(_needs(i, "quick_report") for i in session.items))


def pytest_sessionfinish(session):
    bg = _BACKGROUND.pop("quick", None)
    if bg is not None:
        bg.stop()


@pytest.fixture(scope="session")
def quick_study():
    """(folder, results) of `shearstudy study --quick`, with the committed sensitivity study asked for."""
    bg = _background()
    bg.wait("study")
    return bg.study, json.loads((bg.study / "results.json").read_text())


@pytest.fixture(scope="session")
def quick_report(quick_study):
    """(html path, the finished `shearstudy report` process) for the quick study."""
    bg = _background()
    return bg.html, bg.wait("report")
