#!/bin/bash
# A seed ensemble of the paper's rotational scene as a Slurm job array: array task N runs seed N.
#
#   sbatch analysis/benchmarks/ensemble.sbatch                # from the checkout (where .venv is): seeds 1-64
#   sbatch --array=65-96 analysis/benchmarks/ensemble.sbatch  # more seeds (options given to sbatch win)
#   shearstudy sweep-summary runs/ensemble                    # means and standard errors over the seeds
#
# Every task writes its point into the one sweep folder runs/ensemble: a point's folder is named by a hash of
# its scene, so tasks never collide, and a point is claimed while it runs, so two tasks never run it twice.
# Resubmit the same command to finish what a time limit cut short: finished points are skipped in seconds,
# interrupted ones resume from their newest checkpoint (written about every tenth of the run, time.checkpoint).
#
# Stopping in time: --signal=B:TERM@120 has Slurm send SIGTERM to the batch shell about two minutes (up to
# a minute more) before the time limit.  `exec` makes the sweep that shell, so the sweep receives it and
# passes it to its LAMMPS worker, which stops at its next sample keeping everything sampled; the sweep then
# releases its claim on the point and exits 143 naming the command that resumes it.  (Without B: Slurm
# signals only srun steps, of which there are none here.  Without exec the shell dies at once and the
# sweep, never told, is killed with the job where Slurm tracks processes by cgroup, or runs on outside the
# job where it tracks them by parentage, as seen on the test cluster.)  Should the warning not come, the
# time limit itself sends SIGTERM to every process of the task, and SIGKILL KillWait (30 s by default)
# later: time enough for the same stop.
# tests/e2e/test_slurm.py runs this file on a real Slurm.
#SBATCH --job-name=ensemble
#SBATCH --array=1-64
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --signal=B:TERM@120
cd "$SLURM_SUBMIT_DIR" || exit 1
exec .venv/bin/shearstudy sweep inputs/paper-rotational.toml --vary time.seed=$SLURM_ARRAY_TASK_ID --jobs 1 --out runs/ensemble
