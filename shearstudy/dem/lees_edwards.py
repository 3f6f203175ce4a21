"""The LAMMPS deck of a Lees–Edwards scene (``box.kind = "lees-edwards"``, :mod:`shearstudy.lees_edwards`).

A periodic triclinic 2D box, y from −L_y/2 to L_y/2, whose xy tilt grows at γ̇ L_y (``fix deform 1 xy erate γ̇``):
the periodic images above and below move at ±γ̇ L_y, and ``remap v`` adds ±γ̇ L_y to the x velocity of a disk that
crosses the y boundary, so the mean flow is u_x = γ̇ y with no walls.  Ghost velocities cross the boundary with
that shift (``comm_modify vel yes``), and with them the contact history of the granular pair style.  The contact
law is the channel's (:func:`shearstudy.dem.deck.pair_lines`, Eqs. 3–4, both laws of the paper scenes); there
is one atom type, the mobile disks.

Start: the disks are placed at random, at full size when ν ≤ 0.35 and otherwise with a smaller diameter that
is grown to σ in stages of at most 0.5 % (:func:`shearstudy.lees_edwards.growth_diameters`), each followed by
a short run that lets the soft contacts push the disks apart; then velocities are drawn afresh at
``initial.theta`` about the imposed profile γ̇ y (a centred ramp, so the total momentum is zero) and the box
starts to deform.

Chunks: ``fix deform`` computes the tilt from the box at its initialisation and the time since the run began.
A ``run N pre no`` does not initialise the fix again but does start a new run, so each chunk of the worker
would put the tilt back to where the previous initialisation left it (a jump of the images, which heats the gas:
a 200-disk box heated by a factor ~10⁴ within a strain of 30).  The chunks of this kind therefore run as
``run N start s0 stop s1 pre no post no`` (:func:`run_keywords`): ``start`` and ``stop`` tell the fix that every
chunk is part of one run that began at s0, the step at which this process initialised it.
"""

from __future__ import annotations

from shearstudy import __version__
from shearstudy.dem import deck as deck_mod
from shearstudy.lees_edwards import GROWTH_RUN, RELAX_RUN, growth_diameters, placement_diameter, shear_rate_lammps

MOBILE = deck_mod.MOBILE
#: fix ID of the box deformation
DEFORM = "shear"
#: fix ID of the collisional stress averaged between samples, and its compute
VIRIAL_FIX, VIRIAL_COMPUTE = "levirial", "lepvir"
#: the pair distribution near contact: bin width and cutoff (σ), fix and compute IDs
RDF_BIN, RDF_CUT = 0.01, 1.2
RDF_FIX, RDF_COMPUTE = "lerdf", "lepairs"
#: ghost atom range (σ): the rdf cutoff plus the neighbour skin 0.2, with room
GHOST_CUT = 1.5


def is_lees_edwards(scene) -> bool:
    return scene.box.kind == "lees-edwards"


def wall_atoms(scene) -> int:
    """Atoms that are not mobile disks: none in a Lees–Edwards box."""
    return 0


def run_keywords(scene, first_step: int) -> str:
    """What every chunk's ``run`` command adds so ``fix deform`` sees one run from ``first_step`` (module docstring)."""
    return f" start {first_step} stop {scene.n_steps}"


def _f(x: float) -> str:
    return f"{x:.10g}"


def y_bounds(scene) -> tuple[float, float]:
    """The box's y bounds (σ): ±L_y/2."""
    return -scene.box.height / 2, scene.box.height / 2


def _header(s) -> list[str]:
    p = s.particles
    return [
        f"# shearstudy {__version__} deck for scene '{s.name}' (generated: edit the scene, not this file)",
        "# homogeneous simple shear (Lees-Edwards): a periodic triclinic 2D box whose tilt grows at shear_rate * L_y",
        f"# units lj, sigma = m = U0 = 1; one scene time unit 2 sigma/U = {_f(s.time_unit)} LAMMPS time units",
        f"# N = {p.n}, L_y = {_f(s.box.height)}, nu = {_f(s.box.nubar)}, L_x = N pi d^2/4/(nu L_y) = {_f(s.length)}, "
        f"du_x/dy = {_f(s.box.shear_rate)} (U/(2 sigma)) = {_f(shear_rate_lammps(s))} (1/LAMMPS time)",
        "",
        "units           lj",
        "dimension       2",
        "atom_style      sphere",
        "atom_modify     map array          # the sampler gathers atoms by ID",
        "boundary        p p p              # periodic in x and y: Lees-Edwards images",
        f"comm_modify     vel yes cutoff {_f(GHOST_CUT)}   # ghost velocities, shifted across the sheared boundary "
        "(remap v); ghosts as far as the g(r) of rdf_lines needs",
        "",
    ]


def _system(s) -> list[str]:
    p = s.particles
    ylo, yhi = y_bounds(s)
    d0 = placement_diameter(s)
    return [
        f"region          box prism 0 {_f(s.length)} {_f(ylo)} {_f(yhi)} -0.5 0.5 0 0 0 units box",
        f"create_box      1 box",
        "# disks at random non-overlapping positions" + (f", {_f(d0)} sigma apart, grown below" if d0 < p.diameter else ""),
        f"create_atoms    {MOBILE} random {p.n} {s.time.seed} NULL overlap {_f(d0)} maxtry 1000 units box",
        f"set             type {MOBILE} diameter {_f(d0)}",
        f"set             type {MOBILE} mass {_f(p.mass)}   # explicit: set density would give sphere masses",
        f"group           mobile type {MOBILE}",
        "",
    ]


def _growth(s) -> list[str]:
    """Grow the disks to full size in stages (module docstring); nothing when they were placed at full size."""
    stages = growth_diameters(s)[1:]
    if not stages:
        return []
    rows = [f"# grow the disks to {_f(s.particles.diameter)} sigma in {len(stages)} stages of "
            f"{GROWTH_RUN} steps (the contacts push them apart; velocities are drawn afresh after)",
            f"velocity        mobile create {_f(s.initial.theta * s.units.temperature)} {s.time.seed} "
            "dist gaussian mom yes rot no loop geom",
            "fix             2d all enforce2d"]
    for d in stages:
        rows += [f"set             type {MOBILE} diameter {_f(d)}",
                 f"set             type {MOBILE} mass {_f(s.particles.mass)}",
                 f"run             {GROWTH_RUN} post no"]
    return rows + [f"run             {RELAX_RUN} post no   # at full size: the last stages' overlaps relax",
                   "unfix           2d", "reset_timestep  0   # the run's own steps start after the growth", ""]


def _velocities(s) -> list[str]:
    T0 = s.initial.theta * s.units.temperature
    half = shear_rate_lammps(s) * s.box.height / 2
    return [f"# Maxwellian velocities at theta = {_f(s.initial.theta)} (T = theta U^2/8) about the imposed shear u_x = "
            "du_x/dy y, no net momentum",
            f"velocity        mobile create {_f(T0)} {s.time.seed + 1} dist gaussian mom yes rot no loop geom",
            f"velocity        mobile ramp vx {_f(-half)} {_f(half)} y {_f(-s.box.height / 2)} {_f(s.box.height / 2)} "
            "sum yes units box",
            ""]


def rdf_lines(s) -> list[str]:
    """The pair distribution g(r) near contact, evaluated at the samples (``measure.sample_every``)."""
    n, S = round(RDF_CUT / RDF_BIN), s.measure.sample_every
    return [f"compute         {RDF_COMPUTE} all rdf {n} cutoff {RDF_CUT:g}   # g(r) near contact, sheared images included",
            f"fix             {RDF_FIX} all ave/time {S} 1 {S} c_{RDF_COMPUTE}[*] mode vector"]


def _fixes(s, dump_path: str) -> list[str]:
    S = s.measure.sample_every
    E = deck_mod.stress_every(s)
    rows = deck_mod._integrator(s, omp=False)
    rows += [f"fix             {DEFORM} all deform 1 xy erate {_f(shear_rate_lammps(s))} remap v flip yes"
             "   # simple shear: tilt rate shear_rate * L_y",
             "",
             f"# collisional (virial) pressure tensor, every {E} steps (about half a contact) and averaged over the "
             f"{S} steps between samples",
             f"compute         {VIRIAL_COMPUTE} all pressure NULL virial",
             f"fix             {VIRIAL_FIX} all ave/time {E} {S // E} {S} c_{VIRIAL_COMPUTE}[1] c_{VIRIAL_COMPUTE}[2] "
             f"c_{VIRIAL_COMPUTE}[4]"]
    rows += [""] + rdf_lines(s)
    if s.measure.contacts:
        rows += [""] + deck_mod.contact_lines()
    if s.measure.dissipation:
        rows += [""] + deck_mod.dissipation_lines(s)
    if s.measure.dump_every:
        rows += ["", f"dump            frames mobile custom {s.measure.dump_every} {deck_mod.lammps_path(dump_path)} id type x y z vx vy vz",
                 "dump_modify     frames sort id"]
    rows += ["",
             "thermo_style    custom step atoms xy",
             "thermo_modify   lost error",
             f"thermo          {max(s.n_steps // 10, S)}",
             "fix             2d all enforce2d   # last fix: zero z motion and in-plane spin axes",
             ""]
    return rows


def _neighbours(s) -> list[str]:
    return ["neighbor        0.2 bin",
            "neigh_modify    delay 0 every 1 check yes",
            f"timestep        {_f(s.dt_lammps)}   # = {_f(s.time.dt)} (2 sigma/U)", ""]


def _interactions(s) -> list[str]:
    return (["# contact law, Eqs. (3)-(4): K = m k, gamma = 2 eta because LAMMPS damps with m_eff = m/2",
             *deck_mod.pair_lines(deck_mod.lammps_contact(s))] + _neighbours(s))


def setup(scene, dump_path: str = "dump.lammpstrj", restart_path: str | None = None) -> str:
    """Everything before the run (the worker runs it, then drives the chunks)."""
    rows = (_header(scene) + _system(scene) + _interactions(scene) + _growth(scene) + _velocities(scene)
            + _fixes(scene, dump_path) + deck_mod._checkpoints(scene, restart_path))
    return "\n".join(rows)


def resume_setup(scene, restart_file: str, dump_path: str = "dump.lammpstrj", restart_path: str | None = None,
                 new_run: bool = False) -> str:
    """Continue from a restart file: box (with its tilt), atoms, velocities, the pair style and its contact
    history come from it (read in a fresh process); the pair settings (a restart drops limit_damping,
    :func:`shearstudy.dem.deck.restored_pair_lines`) and the fixes are issued again.  ``new_run``: a branch, counting
    its own steps from 0."""
    rows = (["atom_modify     map array", f"read_restart    {deck_mod.lammps_path(restart_file)}", f"comm_modify     vel yes cutoff {_f(GHOST_CUT)}"]
            + (["reset_timestep  0   # a branch counts its own steps"] if new_run else [])
            + deck_mod.restored_pair_lines(deck_mod.lammps_contact(scene))
            + _neighbours(scene) + _fixes(scene, dump_path) + deck_mod._checkpoints(scene, restart_path))
    return "\n".join(rows)
