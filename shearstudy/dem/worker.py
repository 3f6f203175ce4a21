"""The in-process driver of one run: ``python -m shearstudy.dem.worker RUN_DIR``.

It is started by :func:`shearstudy.dem.run.run_scene` as a subprocess (under ``mpiexec -n N`` for MPI
runs), so that a LAMMPS crash cannot take down the caller (a notebook kernel, a sweep).  It builds the deck
from the run folder's ``scene.toml``, executes its setup, then runs ``run S pre no post no`` chunks of
S = ``measure.sample_every`` steps.  After each chunk it gathers one frame and hands it to every
measurement of the scene (:mod:`shearstudy.dem.measurements`: time series, profiles, snapshots, dissipation,
stress, band frame); every ``measure.window`` it closes a window in all of them, checks the overlap monitor
and, with ``time.stop = "steady"``, the steadiness criterion (:mod:`shearstudy.dem.steadiness`).
``restart.<step>`` LAMMPS checkpoints are written every ``scene.checkpoint_steps`` (the two newest kept), and
with each the measurements write their closed windows' files (``Measurement.save``; again when the run ends).

Stopping: SIGINT or SIGTERM (to this process or its group) and the death of the parent process (even by
SIGKILL: noticed at the next chunk) end the run at the next chunk boundary with status ``interrupted``;
everything sampled is kept and ``shearstudy run --resume RUN_DIR`` continues from the newest checkpoint.
``--resume`` drops the samples after that checkpoint (``checkpoints.py``).  Only rank 0 writes.
"""

from __future__ import annotations

import argparse
import gc
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from shearstudy import __version__, scene as scene_mod
from shearstudy.contact import theory_restitution
from shearstudy.dem import checkpoints, lees_edwards, monitors
from shearstudy.dem.deck import lammps_path
from shearstudy.dem.decks import branch_setup, resume_setup, shear_deck
from shearstudy.dem.refresh import SLAB as FRESH_SLAB, refresh_velocities
from shearstudy.dem.engine import close_lammps, new_lammps
from shearstudy.dem.measurements import Frame, RunContext, measurements_for
from shearstudy.dem.measurements.profiles import XProfiles, json_safe
from shearstudy.dem.order import final_values, order_parameters
from shearstudy.dem.sampling import TimeSeries, gather
from shearstudy.errors import RunAborted
from shearstudy.runfolder import INITIAL, LOG, RunFolder, write_json

MOBILE = 1


class Interrupted(Exception):
    """A signal or the parent's death asked the run to stop."""


class StopFlags:
    """Signals received and the parent process watched, checked at every chunk boundary."""

    def __init__(self):
        self.signal: int | None = None
        self.parent = os.getppid()
        # under mpiexec the direct parent is mpiexec: the launching process names itself
        watched = os.environ.get("SHEARSTUDY_PARENT_PID")
        self.watched = int(watched) if watched and watched.isdigit() else None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handler)

    def _handler(self, signum, _frame):
        self.signal = signum

    def check(self, step: int, scene) -> None:
        if self.signal is not None:
            name = signal.Signals(self.signal).name
            raise Interrupted(f"{name} received; stopped at step {step} (t = {step * scene.time.dt:g})")
        if os.getppid() != self.parent or (self.watched is not None and not _alive(self.watched)):
            raise Interrupted(f"the parent process ended; stopped at step {step} (t = {step * scene.time.dt:g})")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _eq8_wall_update(lmp, scene, vel: list[float], forces: list[float]) -> list[float]:
    """Advance the Eq. (8) wall velocities over one chunk (explicit Euler, LAMMPS units).

    M_w dc/dt = −m γ_w (c − (±U/2)) + F_ex, with γ_w given in units U/(2σ).
    """
    w, S = scene.walls, scene.measure.sample_every
    m = scene.particles.mass
    M = w.mass_ratio * m
    rate = w.gamma / scene.time_unit  # γ_w in 1/(LAMMPS time)
    dt = S * scene.dt_lammps
    out = []
    for c, target, F, name in ((vel[0], w.U / 2, forces[0], "vtop"), (vel[1], -w.U / 2, forces[2], "vbot")):
        c = c + dt / M * (-m * rate * (c - target) + F)
        lmp.set_internal_variable(name, c)
        out.append(c)
    return out


class StopAtSteady:
    """``time.stop = "steady"``: the criterion of :mod:`shearstudy.dem.steadiness` at every window end, from
    the run's own samples in memory; says when the steady state has lasted ``time.average``."""

    def __init__(self, scene, folder: RunFolder):
        from shearstudy.dem import steadiness

        self.scene, self.folder, self.mod = scene, folder, steadiness
        self.tracker = steadiness.tracker_for(scene)
        self.rows: list[tuple[float, float, float]] = []  # t, E, P per sample
        self.t_steady: float | None = None
        self.verdict = None
        self.seconds = 0.0

    def resume(self, step: int) -> None:
        """Pick up the samples a resumed run keeps (up to its checkpoint)."""
        if self.folder.series_file.exists():
            ts = self.folder.timeseries()
            keep = ts["step"] <= step
            P = self.mod.wall_power(ts, self.scene)
            E = self.mod.criterion_energy(self.folder, ts)
            self.rows = list(zip(ts["t"][keep], E[keep], P[keep]))

    def sample(self, row: dict) -> None:
        """One sample's t, E (with the contacts' elastic energy when measured: the study's E,
        :func:`shearstudy.dem.steadiness.criterion_energy`) and wall power."""
        P = self.mod.wall_power({k: np.atleast_1d(row.get(k, np.nan)) for k in
                                 ("fx_top", "fx_bot", "vwall_top", "vwall_bot")}, self.scene)[0]
        self.rows.append((row["t"], row["E"] + row.get("E_el", 0.0), P))

    def done(self, profiles_measure, t: float, band_measure=None) -> bool:
        prof, op = profiles_measure.current()
        if prof is None or len(self.rows) < 3:
            return False
        t0 = time.perf_counter()
        a = np.array(self.rows)
        order = {k: np.asarray(op[k], float) for k in self.mod.ORDER_NAMES}
        band = band_measure.current_order() if band_measure is not None else None
        if band is not None:  # the band's own peak, width and height: undulation decay is not the band changing
            order = band
        order = {**order, **self.mod.momentum_order(prof)}  # the momentum the state still moves
        if set(order) != getattr(self, "_names", set(order)):  # switched to the band's parameters: start afresh
            self.tracker = self.mod.tracker_for(self.scene)
        self._names = set(order)
        self.verdict = self.tracker.update(a[:, 0], a[:, 1], a[:, 2], window_end=prof.t_end, order=order,
                                           profiles=prof, window_start=prof.t_start)
        self.seconds += time.perf_counter() - t0
        self.t_steady = self.verdict.t_steady
        return self.t_steady is not None and t - self.t_steady >= self.scene.time.average - 1e-9


def _check_history(lmp, folder: RunFolder, log_offset: int) -> None:
    """Stop a resume or branch whose restart's contact history LAMMPS did not restore (a second LAMMPS instance
    in this process: :func:`shearstudy.dem.checkpoints.history_left_behind`), rather than run on from relaxed
    tangential springs."""
    lmp.flush_buffers()
    with open(folder.file(LOG), "rb") as fh:  # what this instance wrote (a resume appends to the log)
        fh.seek(log_offset)
        text = fh.read().decode(errors="replace")
    if checkpoints.history_left_behind(text):
        raise RunAborted("the restart's contact history was not restored: LAMMPS names it by a count of the pair "
                         "styles made in this process, so only a process's first LAMMPS instance reads it back; "
                         "run each resume or branch in a process of its own, as shearstudy run does")


def drive(run_dir: Path, threads: int = 1, progress: bool = True, resume: bool = False,
          branch: str | None = None, fresh: int | None = None) -> dict:
    """Run the scene in ``run_dir`` to its end (or on from its last checkpoint, or, with ``branch``, from
    another run's restart file as a new run of this scene, with ``fresh`` a seed for fresh velocity
    fluctuations: :mod:`shearstudy.dem.refresh`); return the summary."""
    folder = RunFolder(run_dir)
    scene = scene_mod.load(folder.scene_file, recorded=True)
    flags = StopFlags()
    args = ["-log", "none"]
    if threads > 1:
        args += ["-sf", "omp", "-pk", "omp", str(threads)]
    lmp = new_lammps(args)
    root = lmp.extract_setting("world_rank") == 0
    S, W = scene.measure.sample_every, scene.window_steps
    n_steps = scene.n_steps
    t0 = time.perf_counter()
    status, reason, step = "finished", "", 0
    resumed_from = None
    log_offset = 0
    wall_v = list(scene.units.wall_velocity)
    if resume:
        ck = checkpoints.latest(folder.path, scene)
        step = resumed_from = ck.step
        wall_v = ck.wall_v or wall_v
        if root:
            checkpoints.truncate_dump(folder.dump_file, step)
        log_offset = folder.file(LOG).stat().st_size if folder.file(LOG).exists() else 0
        lmp.command(f"log {lammps_path(folder.file(LOG))} append")
        setup = resume_setup(scene, str(ck.restart), str(folder.dump_file), folder.restart_pattern,
                             wall_v=ck.wall_v, omp=threads > 1)
    elif branch:
        lmp.command(f"log {lammps_path(folder.file(LOG))}")
        setup = branch_setup(scene, branch, str(folder.dump_file), folder.restart_pattern, omp=threads > 1)
    else:
        lmp.command(f"log {lammps_path(folder.file(LOG))}")
        setup = shear_deck(scene, str(folder.dump_file), folder.restart_pattern, omp=threads > 1,
                           initial_path=str(folder.file(INITIAL))).setup
    series = TimeSeries(folder.series_file, keep_until=step if resume else None) if root else None
    steadiness = StopAtSteady(scene, folder) if scene.time.stop == "steady" and root else None
    if steadiness is not None and resume:
        steadiness.resume(step)
    bar, row, measures, refreshed = None, {}, [], None
    loop_from, loop_t0, loop_s = step, None, None  # where and when the sampling loop began, how long it took
    homogeneous = lees_edwards.is_lees_edwards(scene)
    try:
        lmp.commands_string(setup)
        placed = lmp.get_natoms() - (lees_edwards.wall_atoms(scene) if homogeneous else 2 * scene.n_wall)
        if placed != scene.particles.n:
            raise RunAborted(f"random placement fitted only {placed} of particles.n = {scene.particles.n} disks "
                             f"at box.nubar = {scene.box.nubar:g}; lower box.nubar (placement reliably reaches "
                             f"{scene_mod.NU_PLACEMENT_MAX:g})")
        mobile = gather(lmp, "type", 0, 1) == MOBILE
        if branch and fresh is not None and not resume:
            refreshed = refresh_velocities(lmp, fresh, FRESH_SLAB, scene.contact.tangential, MOBILE)
        ctx = RunContext(lmp=lmp, scene=scene, folder=folder, root=root)
        measures = measurements_for(ctx)
        for m in measures:
            m.prepare(step if resume else None)
        wall_measure = next((m for m in measures if hasattr(m, "forces")), None)
        profiles_m = next(m for m in measures if hasattr(m, "current"))
        snaps_m = next((m for m in measures if hasattr(m, "record")), None)
        band_m = next((m for m in measures if hasattr(m, "current_order")), None)
        if root and progress:
            from tqdm import tqdm
            bar = tqdm(total=n_steps, initial=step, unit="step", unit_scale=True,
                       desc=f"shearstudy {scene.name}", file=sys.stderr, mininterval=1.0, dynamic_ncols=True)
        first = True
        # Everything made so far (modules, scene, deck) lives as long as the run.  Frozen, Python's cyclic
        # collector stops walking it at every full collection: that walk cost 0.5 % of the worker's CPU time at
        # the fast preset's cadences (perf, N = 5000), and the samples' arrays are freed by reference counts.
        gc.freeze()
        loop_t0 = time.perf_counter()
        # a sheared periodic box: every chunk is part of one run for fix deform (shearstudy.dem.lees_edwards)
        keywords = lees_edwards.run_keywords(scene, step) if homogeneous else ""
        while step < n_steps:
            flags.check(step, scene)
            try:
                lmp.command(f"run {S}{keywords} pre {'yes' if first else 'no'} post no")
            except Exception as exc:  # LAMMPS errors (lost atoms, ...) arrive as plain Exceptions
                raise RunAborted(f"LAMMPS stopped during steps {step}-{step + S} "
                                 f"(t = {step * scene.time.dt:g}-{(step + S) * scene.time.dt:g}, units 2σ/U): "
                                 f"{str(exc).strip()}") from exc
            if first and (resume or branch) and root:
                _check_history(lmp, folder, log_offset)
            first = False
            step += S
            frame = Frame(step=step, t=step * scene.time.dt, x=gather(lmp, "x", 1, 3), v=gather(lmp, "v", 1, 3),
                          omega=gather(lmp, "omega", 1, 3) if scene.contact.tangential else None, mobile=mobile)
            row = {}
            for m in measures:
                row.update(m.sample(frame))
            if scene.walls.dynamics == "eq8":
                wall_v = _eq8_wall_update(lmp, scene, wall_v, wall_measure.forces())
                row.update(vwall_top=wall_v[0], vwall_bot=wall_v[1])
            positions = frame.mobile_xy
            overlap = monitors.max_overlap(scene, positions) if step % W == 0 else None
            if overlap is not None:
                row["max_overlap"] = overlap[0]
            if root:
                series.write(row)
                if steadiness is not None:
                    steadiness.sample(row)
            monitors.check_sample(scene, row, positions, overlap)
            if step % W == 0:
                for m in measures:
                    m.close_window((step - W) * scene.time.dt, step * scene.time.dt)
                if root:
                    checkpoints.prune(folder.path, step)
                if scene.checkpoint_steps and step % scene.checkpoint_steps == 0:
                    for m in saving_order(measures):  # the restart of this step is written: its windows with it
                        m.save()
                found_before = steadiness is not None and steadiness.t_steady is not None
                # judged at the last window too, so that the run's own verdict covers all it sampled, as the
                # study's judgement of its files does
                if steadiness is not None and steadiness.done(profiles_m, step * scene.time.dt, band_m):
                    reason = (f"steady from t = {steadiness.t_steady:g}; averaged {scene.time.average:g} "
                              "(time.average) after the onset" if steadiness is not None else "steady")
                    break
                if steadiness is not None and steadiness.t_steady is not None and not found_before and snaps_m:
                    snaps_m.record(frame, "steady found")
            if bar is not None:
                bar.update(S)
    except Interrupted as exc:
        status, reason = "interrupted", str(exc)
    except Exception as exc:
        status, reason = "stopped", (str(exc) if isinstance(exc, RunAborted)
                                     else f"{type(exc).__name__}: {exc}".strip())
    finally:
        if loop_t0 is not None:
            loop_s = time.perf_counter() - loop_t0
        if bar is not None:
            bar.close()
        if series is not None:
            series.close()
        extra = save_all(measures)
        for m in measures:
            try:
                extra.update(m.conclude())
            except Exception as exc:  # a measurement that cannot finish must not hide the run's own status
                extra.setdefault("conclude_errors", []).append(f"{type(m).__name__}: {exc}")
    wall_s = time.perf_counter() - t0
    close_lammps(lmp)
    if not root:
        return {}
    summary = _summary(folder, scene, step, wall_s, row, extra, first_step=resumed_from or 0)
    # the sampling loop alone (its chunks of steps, the samples, the checkpoints; not the deck's setup, the
    # measurements' preparation or their files at the end): the rate a long run goes at
    summary.update(loop_s=loop_s, loop_steps_per_s=(step - loop_from) / loop_s if loop_s else None)
    if steadiness is not None:
        summary.update(t_steady=steadiness.t_steady, steadiness_check_s=steadiness.seconds)
        if steadiness.verdict is not None:
            v = steadiness.verdict
            # each block's tests as the stop rule last judged them: why a run is, or is not yet, steady
            blocks = [{"t0": b.t0, "t1": b.t1, "dEdt": b.dEdt, "loss": b.loss, "energy_ok": b.energy_ok,
                       "trend_ok": b.trend_ok, "chi2": b.chi2} for b in v.blocks]
            summary["steadiness"] = {"t_steady": v.t_steady, "energy_ratio": v.energy_ratio,
                                     "energy_ratio_err": v.energy_ratio_err, "criterion": v.criterion,
                                     "blocks": blocks}
        if status == "finished" and not reason:
            reason = ("not steady by t_end" if steadiness.t_steady is None else
                      f"steady from t = {steadiness.t_steady:g}, but t_end came before time.average had passed")
    summary.update(status=status, reason=reason, threads=threads, resumed=resume, resumed_from_step=resumed_from)
    if branch:
        summary["branched_from"] = str(branch)
    if fresh is not None:
        summary["fresh_velocities"] = {"seed": fresh, "slab": FRESH_SLAB, **(refreshed or {})}
    old = folder.summary() if resume else None
    if old is not None:
        summary["wall_s_before_resume"] = old.get("wall_s")
    write_json(folder.summary_file, summary)
    return summary


def saving_order(measures) -> list:
    """The measurements in the order their files are written: the x-profiles last.  Their last window decides
    the checkpoint a resume starts from (:func:`shearstudy.dem.checkpoints.latest`), so a run killed between two
    saves resumes from the checkpoint before, whose windows every file holds, and drops the later ones."""
    return sorted(measures, key=lambda m: isinstance(m, XProfiles))


def save_all(measures) -> dict:
    """Every measurement's closed windows written (:meth:`Measurement.save`, in :func:`saving_order`); a
    measurement that cannot save does not stop the others, and is named in the returned ``conclude_errors``."""
    errors = []
    for m in saving_order(measures):
        try:
            m.save()
        except Exception as exc:
            errors.append(f"{type(m).__name__}: {exc}")
    return {"conclude_errors": errors} if errors else {}


def _summary(folder: RunFolder, scene, step: int, wall_s: float, row: dict, extra: dict, first_step: int = 0) -> dict:
    """The run's summary at ``step``; ``wall_s`` is this session's time, which ran from ``first_step`` (a resumed run's
    checkpoint), so ``steps_per_s`` counts this session's steps only."""
    mean_nu, order = None, None
    if folder.profiles_file.exists():
        prof = folder.profiles()
        mean_nu = prof.mean_nu(-1)
        order = json_safe(final_values(order_parameters(prof, nubar=scene.box.nubar)))
    return {
        "run_dir": str(folder.path),
        "scene": scene.name,
        "steps": step,
        "t_end": step * scene.time.dt,
        "wall_s": wall_s,
        "steps_per_s": (step - first_step) / wall_s if wall_s > 0 else None,
        "n_samples": extra.pop("n_samples", 0),
        "nubar": scene.box.nubar,
        "mean_nu": mean_nu,
        "E_final": row.get("E") if row else None,
        "order": order,
        "N": scene.particles.n,
        "L": scene.length,
        "height": scene.box.height,
        "theory": theory_restitution(scene.contact_law),
        "version": __version__,
        **extra,
    }


def build_parser() -> argparse.ArgumentParser:
    """The worker's command line (``shearstudy run`` builds it; docs/ and the README show it)."""
    ap = argparse.ArgumentParser(prog="python -m shearstudy.dem.worker")
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    ap.add_argument("--branch", metavar="RESTART", help="start from another run's restart file")
    ap.add_argument("--fresh", type=int, metavar="SEED", help="with --branch: fresh velocity fluctuations")
    return ap


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    summary = drive(a.run_dir, threads=a.threads, progress=not a.no_progress, resume=a.resume, branch=a.branch,
                    fresh=a.fresh)
    status = summary.get("status", "finished")
    return {"finished": 0, "interrupted": 130}.get(status, 3)


if __name__ == "__main__":
    sys.exit(main())
