"""Running a scene: prepare a run folder, launch the worker, collect the summary.

The run folder's files and statuses are owned by :mod:`shearstudy.runfolder`.  The worker runs in a subprocess
(``python -m shearstudy.dem.worker``), under the environment's own ``mpiexec -n N`` when ``np > 1``.

SIGINT and SIGTERM to this process are forwarded to the worker, which stops at the next chunk boundary with
status ``interrupted`` (everything sampled is kept); then :class:`~shearstudy.errors.RunInterrupted` says
what was kept and how to resume.  The worker also stops by itself if this process dies (even by SIGKILL).
"""

from __future__ import annotations

import math
import os
import platform
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

from shearstudy import __version__
from shearstudy.dem.decks import shear_deck
from shearstudy.dem.engine import mpiexec, usable_cores, worker_env
from shearstudy.errors import RunAborted, RunInterrupted, ShearstudyError
from shearstudy.runfolder import DECK, INITIAL, RUN_INFO, SAMPLED, RunFolder, write_json
from shearstudy.scene import Scene

#: names of the run summary that scripts and other commands rely on
SUMMARY_KEYS = ["run_dir", "steps", "t_end", "wall_s", "steps_per_s", "n_samples", "nubar", "mean_nu", "E_final",
                "status", "theory"]

#: the environment variable that tells a worker which process to outlive no longer
PARENT_PID_ENV = "SHEARSTUDY_PARENT_PID"


def default_run_dir(scene: Scene, root: str | Path = "runs") -> Path:
    return Path(root) / f"{scene.name}-{time.strftime('%Y%m%d-%H%M%S')}"


def check_out_folder(path: Path, force: bool = False) -> RunFolder:
    """The run folder to write, or a one-line error: never a file, never someone else's folder.

    Without ``force``: a finished run is not overwritten, and a non-empty folder that is not a run folder
    is refused (so ``--out`` cannot scatter run files among unrelated ones).
    """
    folder = RunFolder(path)
    p = folder.path
    if p.exists() and not p.is_dir():
        raise ShearstudyError(f"--out {p} is a file; give a folder for the run")
    if force or not p.exists():
        return folder
    if folder.finished:
        raise ShearstudyError(f"{p} already holds a finished run; choose another --out or pass --force")
    if any(p.iterdir()) and not folder.is_run:
        raise ShearstudyError(f"{p} is not empty and is not a run folder; choose another --out or pass --force")
    return folder


def git_commit() -> str | None:
    """The git commit of the package's checkout, when it runs from one (None from an installed wheel)."""
    here = Path(__file__).resolve().parents[2]
    if not (here / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def git_dirty() -> bool | None:
    """Whether the checkout has uncommitted changes to tracked files (None outside a checkout)."""
    here = Path(__file__).resolve().parents[2]
    if not (here / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return bool(out.stdout.strip()) if out.returncode == 0 else None


def library_versions() -> dict:
    """Versions of the numerical libraries a result depends on (None for one not installed)."""
    from importlib import metadata

    out = {}
    for name in ("numpy", "scipy", "fipy", "matplotlib", "lammps"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def provenance(command: list[str] | None, np: int = 1, threads: int = 1) -> dict:
    """What made a result: exact command, package, LAMMPS and Python versions, git commit, host, start time."""
    from shearstudy.dem.engine import version as lammps_version

    cmd = command if command is not None else sys.argv
    try:
        lmp_v = lammps_version()
    except ShearstudyError:
        lmp_v = None
    return {"command": cmd, "command_line": shlex.join(cmd), "shearstudy_version": __version__,
            "lammps_version": lmp_v, "git_commit": git_commit(), "git_dirty": git_dirty(),
            "libraries": library_versions(), "python": sys.version.split()[0],
            "host": platform.node(), "np": np, "threads": threads, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}


def prepare(scene: Scene, run_dir: str | Path, force: bool = False, np: int = 1, threads: int = 1,
            command: list[str] | None = None) -> Path:
    """Create ``run_dir`` with the scene, deck and provenance (see :func:`check_out_folder`)."""
    folder = check_out_folder(Path(run_dir), force)
    created = not folder.path.exists()
    try:
        folder.path.mkdir(parents=True, exist_ok=True)
        for stale in SAMPLED:
            folder.file(stale).unlink(missing_ok=True)
        for stale in folder.restarts().values():
            stale.unlink()
        folder.scene_file.write_text(scene.to_toml())
        folder.file(INITIAL).unlink(missing_ok=True)
        if scene.initial.warm:  # a warm start: its disks, which the deck reads
            from shearstudy.dem.initial import write_data

            write_data(folder.file(INITIAL), scene)
        shear_deck(scene, dump_path=str(folder.dump_file), omp=threads > 1).write(folder.file(DECK))
        write_json(folder.file(RUN_INFO), provenance(command, np, threads))
    except BaseException:
        if created:  # a command that fails early leaves nothing half-made behind
            import shutil

            shutil.rmtree(folder.path, ignore_errors=True)
        raise
    return folder.path


def worker_command(run_dir: Path, np: int = 1, threads: int = 1, progress: bool = True,
                   resume: bool = False, branch: str | None = None, fresh: int | None = None) -> list[str]:
    cmd = [sys.executable, "-m", "shearstudy.dem.worker", str(run_dir), "--threads", str(threads)]
    if not progress:
        cmd.append("--no-progress")
    if resume:
        cmd.append("--resume")
    if branch:
        cmd += ["--branch", str(branch)]
    if fresh is not None:
        cmd += ["--fresh", str(int(fresh))]
    if np > 1:
        cmd = [mpiexec(), "-n", str(np)] + cmd
    return cmd


def run_scene(scene: Scene, run_dir: str | Path | None = None, np: int = 1, threads: int = 1,
              force: bool = False, progress: bool = True, command: list[str] | None = None) -> dict:
    """Run ``scene`` to its end in ``run_dir``; return the summary dict.

    Raises :class:`RunAborted` (the folder keeps every sample taken) when the
    run stops early, with the reason and the tail of the LAMMPS log.
    """
    if np < 1 or threads < 1:
        raise ShearstudyError(f"--np and --threads must be >= 1 (got np={np}, threads={threads})")
    if np > 1 and scene.time.stop == "steady":
        raise ShearstudyError("time.stop = 'steady' is judged on one process: run it with --np 1 (or --threads)")
    run_dir = prepare(scene, run_dir or default_run_dir(scene), force=force, np=np, threads=threads,
                      command=command)
    return _launch(run_dir, np, threads, progress, resume=False)


def branch_run(scene: Scene, restart_file: str | Path, run_dir: str | Path, np: int = 1, force: bool = False,
               progress: bool = True, command: list[str] | None = None, fresh: int | None = None) -> dict:
    """A new run of ``scene`` that starts from another run's restart file (its state, not its samples).

    For changing what a steady state is run with (the time step, the measurements) without repeating the
    transient, or, with ``fresh`` (a seed), for another sample of the same steady state: the velocity
    fluctuations are drawn anew within slabs (:mod:`shearstudy.dem.refresh`).  The branch's own time starts
    at 0; ``run.json`` records the restart it came from and the fresh seed.
    """
    restart_file = Path(restart_file).resolve()
    if not restart_file.is_file():
        raise ShearstudyError(f"restart file not found: {restart_file}")
    run_dir = prepare(scene, run_dir, force=force, np=np, command=command)
    info = RunFolder(run_dir).run_info()
    info["branched_from"] = str(restart_file)
    info["fresh_velocities_seed"] = fresh
    write_json(RunFolder(run_dir).file(RUN_INFO), info)
    return _launch(Path(run_dir), np, 1, progress, resume=False, branch=str(restart_file), fresh=fresh)


def resume_run(run_dir: str | Path, np: int = 1, threads: int = 1, progress: bool = True,
               reopen: bool = False, t_end: float | None = None) -> dict:
    """Continue an interrupted run from its last checkpoint to its planned end; return the summary.

    ``reopen``: also continue a run that finished early because it was judged steady (``time.stop =
    "steady"``, stopped before ``time.t_end``), from its newest checkpoint: for when the steadiness verdict
    of the present criterion wants more averaging than the run got (the trajectory is the one an unbroken run
    would have had: the checkpoints hold the whole state).

    ``t_end`` (scene time units): raise the run's cap ``time.t_end`` to this and continue it from its newest
    checkpoint, also when it finished at its old cap (a run steady only shortly before its cap, with less than
    ``time.average`` averaged).  The folder's scene records the new cap and ``run.json`` the old one.
    """
    folder = RunFolder(run_dir).require()
    if t_end is not None:  # the new cap lies beyond what was sampled: there is always more to run
        _raise_cap(folder, t_end)
    elif folder.finished:
        s, summ = folder.scene(), folder.summary() or {}
        early = s.time.stop == "steady" and float(summ.get("t_end", s.time.t_end)) < s.time.t_end - 1e-9
        if not (reopen and early):
            raise ShearstudyError(f"{folder.path} is already finished; nothing to resume")
    return _launch(folder.path, np, threads, progress, resume=True)


def _raise_cap(folder: RunFolder, t_end: float) -> None:
    """Write ``time.t_end`` = ``t_end`` into the run folder's scene (it must exceed the sampled end and the old
    cap), keeping the old caps in ``run.json`` under ``caps``."""
    from shearstudy.checks import number

    s, summ = folder.scene(), folder.summary() or {}
    sampled = float(summ.get("t_end", 0.0))
    t_end = number(t_end, "--t-end", max(s.time.t_end, sampled), math.inf, lo_open=True)
    if not folder.restarts():
        raise ShearstudyError(f"{folder.path} keeps no checkpoint: it cannot be continued to t = {t_end:g}")
    folder.scene_file.write_text(s.with_values({"time.t_end": t_end}).to_toml())
    info = folder.run_info()
    info["caps"] = [*info.get("caps", []), s.time.t_end]
    write_json(folder.file(RUN_INFO), info)


def _check_resources(np: int, threads: int) -> None:
    """Warn when ranks × threads exceed the cores this process may use (the run slows to a crawl)."""
    cores = usable_cores()
    if np * threads > cores:
        print(f"shearstudy: warning: --np {np} x --threads {threads} = {np * threads} exceeds the {cores} usable "
              f"core(s); the run will oversubscribe them and run far slower than on {cores}", file=sys.stderr)


class SignalForwarding:
    """SIGINT/SIGTERM to this process go to every live worker (a run, a sweep's or a study's pool).

    Installed by the main thread (``with SignalForwarding():``, re-entrant); workers started from pool
    threads register with :meth:`track`.  ``received`` lists the signals seen, so callers can stop
    starting new runs and exit with the shell's code for that signal.
    """

    _active: "SignalForwarding | None" = None

    def __init__(self):
        self.procs: set = set()
        self.received: list[int] = []
        self._old: dict = {}
        self._outer = None

    def __enter__(self):
        import threading

        if threading.current_thread() is not threading.main_thread():
            return SignalForwarding._active or self
        self._outer = SignalForwarding._active
        if self._outer is not None:
            return self._outer
        SignalForwarding._active = self
        self._old = {sig: signal.signal(sig, self._forward) for sig in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        if SignalForwarding._active is self:
            for sig, handler in self._old.items():
                signal.signal(sig, handler)
            SignalForwarding._active = None
        return False

    def _forward(self, signum, _frame):
        self.received.append(signum)
        for proc in list(self.procs):
            try:
                proc.send_signal(signum)
            except ProcessLookupError:
                pass

    @classmethod
    def track(cls, proc) -> "SignalForwarding | None":
        if cls._active is not None:
            cls._active.procs.add(proc)
        return cls._active

    @classmethod
    def interrupted(cls) -> int | None:
        """The first signal received by the active forwarding, if any."""
        return cls._active.received[0] if cls._active is not None and cls._active.received else None


def _launch(run_dir: Path, np: int, threads: int, progress: bool, resume: bool, branch: str | None = None,
            fresh: int | None = None) -> dict:
    """Run the worker subprocess and return its summary, or raise RunAborted / RunInterrupted."""
    folder = RunFolder(run_dir)
    _check_resources(np, threads)
    before = folder.summary_file.stat().st_mtime_ns if folder.summary_file.exists() else None
    env = worker_env(threads)
    env[PARENT_PID_ENV] = str(os.getpid())
    with SignalForwarding() as fwd:
        if fwd.received:
            raise RunInterrupted(f"not started: interrupted before {run_dir} began", signum=fwd.received[0])
        proc = subprocess.Popen(worker_command(run_dir, np, threads, progress, resume, branch, fresh), env=env)
        fwd.track(proc)
        try:
            while True:
                try:
                    proc.wait()
                    break
                except KeyboardInterrupt:  # forwarded already: wait for the clean stop
                    continue
        finally:
            fwd.procs.discard(proc)
        received = list(fwd.received)
    summary = folder.summary() if folder.summary_file.exists() and folder.summary_file.stat().st_mtime_ns != before else None
    if summary is None:
        raise RunAborted(f"the LAMMPS worker died (exit code {proc.returncode}) without a summary; "
                         f"samples so far are in {run_dir} (continue with `shearstudy run --resume {run_dir}`)"
                         f"\n{_log_tail(run_dir)}")
    status = summary.get("status")
    if status == "interrupted" or received:
        sig = received[0] if received else signal.SIGTERM
        raise RunInterrupted(interrupted_message(folder, summary), signum=sig)
    if status != "finished":
        raise RunAborted(f"run stopped at step {summary.get('steps')} (t = {summary.get('t_end')}): "
                         f"{summary.get('reason')}; samples so far are kept in {run_dir}\n{_log_tail(run_dir)}")
    return summary


def interrupted_message(folder: RunFolder, summary: dict) -> str:
    """One line: what stopped the run, what is kept, the exact command that resumes it."""
    restarts = folder.restarts()
    kept = (f"kept every sample; the newest checkpoint is at step {max(restarts)}" if restarts
            else "kept every sample but no checkpoint was written yet, so a resume starts over")
    return (f"run interrupted ({summary.get('reason')}): {kept}; continue with: "
            f"shearstudy run --resume {shlex.quote(str(folder.path))}")


def _log_tail(run_dir: Path, n: int = 8) -> str:
    log = run_dir / "log.lammps"
    if not log.exists():
        return ""
    lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    return "last lines of log.lammps:\n  " + "\n  ".join(lines[-n:])


