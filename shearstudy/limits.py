"""Limits the programs the package drives put on its inputs, in one place that imports nothing (the command
line's argument types need them before numpy is loaded)."""

#: the largest count or seed that LAMMPS, MPI and OpenMP take (a C int): disks, seeds, steps of a run, every-N
INT_MAX = 2**31 - 1
