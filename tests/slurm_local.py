"""A real single-node Slurm for the tests: Debian's slurm-wlm (22.05) and munge, run as root without systemd.

:func:`unavailable` says why none can be had here (not root, or Slurm missing and no apt-get); :func:`install`
installs the two packages with apt-get when a binary is missing.  :class:`LocalSlurm` starts a private munged,
slurmctld and slurmd in the foreground as children of the test process, every file of theirs (munge key and
socket, ``slurm.conf``, state, spool, logs) in one folder and their ports picked free, so nothing of the
machine's own configuration is read or changed; :meth:`LocalSlurm.stop` cancels what is still queued and ends
the three daemons by their own process ids.  The checked recipe this follows is in ``shared/slurm-notes.md``.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

PACKAGES = ["slurm-wlm", "munge"]
BINARIES = ["sbatch", "squeue", "scontrol", "scancel", "sinfo", "slurmctld", "slurmd", "munged", "munge", "unmunge"]


def _missing() -> list[str]:
    return [b for b in BINARIES if shutil.which(b) is None and not Path("/usr/sbin", b).exists()]


def _which(name: str) -> str:
    return shutil.which(name) or str(Path("/usr/sbin", name))


def unavailable() -> str | None:
    """Why no local Slurm can be run here, or None when it can (installing it first if need be)."""
    if os.geteuid() != 0:
        return "needs root (slurmctld and slurmd run as root here, and apt-get installs them)"
    if _missing() and shutil.which("apt-get") is None:
        return f"{', '.join(_missing())} missing and no apt-get to install {' and '.join(PACKAGES)}"
    return None


def install(timeout: float = 1200) -> None:
    """``apt-get update`` and ``apt-get install -y slurm-wlm munge`` when a binary is missing; raises with
    apt's own message when either fails."""
    if not _missing():
        return
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    wait_lock = ["-o", "DPkg::Lock::Timeout=300"]  # another apt on the machine: wait for it, do not fail
    for cmd in (["apt-get", *wait_lock, "update", "-q"], ["apt-get", *wait_lock, "install", "-y", "-q", *PACKAGES]):
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
        if p.returncode != 0:
            raise RuntimeError(f"`{' '.join(cmd)}` failed ({p.returncode}):\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    if _missing():
        raise RuntimeError(f"apt-get installed {PACKAGES} but {_missing()} are still missing")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalSlurm:
    """munged, slurmctld and slurmd for one node of ``cpus`` CPUs, all files under ``root``."""

    def __init__(self, root: Path, cpus: int | None = None):
        self.root = Path(root)
        self.node = socket.gethostname().split(".")[0]
        self.cpus = cpus or os.cpu_count() or 1
        self.procs: dict[str, subprocess.Popen] = {}
        self.conf = self.root / "slurm.conf"
        self.munge_socket = self.root / "munge" / "munge.socket"

    @property
    def env(self) -> dict:
        """The environment for the Slurm commands (and so for the jobs, which inherit sbatch's)."""
        return {**os.environ, "SLURM_CONF": str(self.conf)}

    def log(self, name: str) -> str:
        path = self.root / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    # -- start and stop -------------------------------------------------------------------------------------
    def _spawn(self, name: str, cmd: list[str], env: dict | None = None) -> None:
        out = open(self.root / f"{name}.out", "w")
        self.procs[name] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                            stdin=subprocess.DEVNULL)
        out.close()

    def _until(self, what: str, ok, timeout: float, logs: tuple[str, ...]) -> None:
        t0 = time.time()
        while time.time() - t0 < timeout:
            if ok():
                return
            dead = [n for n, p in self.procs.items() if p.poll() is not None]
            if dead:
                break
            time.sleep(0.3)
        tails = "\n".join(f"--- {n}.log / {n}.out:\n{self.log(n)[-1500:]}{(self.root / f'{n}.out').read_text()[-1500:]}"
                          for n in logs if (self.root / f"{n}.out").exists())
        raise RuntimeError(f"local Slurm: {what} not reached in {timeout:g} s\n{tails}")

    def start(self, timeout: float = 60) -> "LocalSlurm":
        self.root.mkdir(parents=True, exist_ok=True)
        self.root.chmod(0o755)  # munged wants the socket's folders searchable by all
        mdir = self.munge_socket.parent
        mdir.mkdir(mode=0o755, exist_ok=True)
        key = mdir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        self._spawn("munged", [_which("munged"), "--foreground", "--force", f"--socket={self.munge_socket}",
                               f"--key-file={key}", f"--pid-file={mdir / 'munged.pid'}",
                               f"--log-file={self.root / 'munged.log'}", f"--seed-file={mdir / 'munged.seed'}"])

        def munge_works() -> bool:
            if not self.munge_socket.exists():
                return False
            cred = subprocess.run([_which("munge"), "-S", str(self.munge_socket), "-n"], capture_output=True)
            back = subprocess.run([_which("unmunge"), "-S", str(self.munge_socket)], input=cred.stdout,
                                  capture_output=True)
            return b"Success" in back.stdout

        self._until("munge -n | unmunge: Success", munge_works, timeout, ("munged",))
        for d in ("state", "spool"):
            (self.root / d).mkdir(exist_ok=True)
        self.conf.write_text(self.slurm_conf())
        self._spawn("slurmctld", [_which("slurmctld"), "-D", "-f", str(self.conf)], self.env)
        self._spawn("slurmd", [_which("slurmd"), "-D", "-N", self.node, "-f", str(self.conf)], self.env)
        self._until(f"node {self.node} idle", lambda: self.node_state() == "idle", timeout, ("slurmctld", "slurmd"))
        return self

    def slurm_conf(self) -> str:
        r, n = self.root, self.node
        return "\n".join([
            "ClusterName=shearstudytest",
            f"SlurmctldHost={n}(127.0.0.1)",
            f"SlurmctldPort={_free_port()}",
            f"SlurmdPort={_free_port()}",
            "SlurmUser=root",
            "SlurmdUser=root",
            "AuthType=auth/munge",
            "CredType=cred/munge",
            f"AuthInfo=socket={self.munge_socket}",
            "ProctrackType=proctrack/linuxproc",
            "TaskPlugin=task/none",
            "SelectType=select/cons_tres",
            "SelectTypeParameters=CR_Core",
            "SchedulerType=sched/backfill",
            "ReturnToService=2",
            "MpiDefault=none",
            "JobAcctGatherType=jobacct_gather/none",
            "KillWait=30",  # Slurm's default, stated: the grace between the time limit's SIGTERM and SIGKILL
            "MinJobAge=600",  # finished jobs stay visible to `scontrol show job` for the test's checks
            f"StateSaveLocation={r / 'state'}",
            f"SlurmdSpoolDir={r / 'spool'}",
            f"SlurmctldPidFile={r / 'slurmctld.pid'}",
            f"SlurmdPidFile={r / 'slurmd.pid'}",
            f"SlurmctldLogFile={r / 'slurmctld.log'}",
            f"SlurmdLogFile={r / 'slurmd.log'}",
            f"NodeName={n} NodeAddr=127.0.0.1 CPUs={self.cpus} State=UNKNOWN",
            f"PartitionName=debug Nodes={n} Default=YES MaxTime=INFINITE State=UP",
            "",
        ])

    def stop(self) -> None:
        """Cancel every job still there, then end slurmd, slurmctld and munged (TERM, then KILL after 15 s)."""
        if self.procs.get("slurmctld") is not None and self.procs["slurmctld"].poll() is None:
            subprocess.run(["scancel", "--full", "--user", "root"], env=self.env, capture_output=True, timeout=30)
            t0 = time.time()
            while time.time() - t0 < 45 and self.jobs_left():
                time.sleep(0.5)
        for name in ("slurmd", "slurmctld", "munged"):
            proc = self.procs.get(name)
            if proc is None or proc.poll() is not None:
                continue
            proc.terminate()
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=15)

    # -- commands ---------------------------------------------------------------------------------------------
    def run(self, *cmd: str, check: bool = True, cwd: Path | None = None) -> subprocess.CompletedProcess:
        p = subprocess.run(list(cmd), capture_output=True, text=True, env=self.env, cwd=cwd, timeout=60)
        if check and p.returncode != 0:
            raise RuntimeError(f"`{' '.join(cmd)}` failed ({p.returncode}): {p.stderr.strip()}")
        return p

    def node_state(self) -> str:
        p = self.run("sinfo", "-h", "-n", self.node, "-o", "%T", check=False)
        return p.stdout.strip() if p.returncode == 0 else ""

    def sbatch(self, script: Path, *options: str, cwd: Path) -> str:
        """Submit ``script`` from ``cwd`` (its SLURM_SUBMIT_DIR); returns the job id."""
        return self.run("sbatch", "--parsable", *options, str(script), cwd=cwd).stdout.strip().split(";")[0]

    def job(self, job_id: str) -> dict:
        """``scontrol show job -o`` of one job (an array task as ``ID_TASK``) as a dict."""
        text = self.run("scontrol", "show", "job", "-o", job_id).stdout.strip()
        return dict(word.split("=", 1) for word in text.split() if "=" in word)

    def jobs_left(self, job_id: str | None = None) -> list[str]:
        """Ids of the jobs (array tasks) still pending, running or completing."""
        args = ["squeue", "-h", "-r", "-o", "%i"] + (["-j", job_id] if job_id else [])
        p = self.run(*args, check=False)
        return p.stdout.split() if p.returncode == 0 else []

    def wait(self, job_id: str, timeout: float) -> None:
        t0 = time.time()
        while self.jobs_left(job_id):
            if time.time() - t0 > timeout:
                raise AssertionError(f"job {job_id} still queued after {timeout:g} s: {self.jobs_left(job_id)}")
            time.sleep(1.0)
