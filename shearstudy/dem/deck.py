"""Scene -> LAMMPS input deck.

The deck is plain LAMMPS text with comments citing the paper (Saitoh &
Hayakawa 2007).  It holds only the blocks the scene needs: no rotation
integration when tangential forces are off, no contact computes unless
contacts are measured, no dump unless one is asked for.

Everything runs in ``units lj`` with σ = m = U₀ = 1 (see ``scene.py``).
The contact law of Eqs. (3)–(4),
    F_n = m k_n Δ − m η_n v_n,   h_t = −m k_t w_t − m η_t c_t,
maps onto ``pair_style gran/hooke/history Kn Kt γn γt μ 1``, whose force is
    F_n = K_n δ − m_eff γ_n v_n,  F_t = −(K_t ξ + m_eff γ_t v_t)  (capped at μ|F_n|),
with m_eff = m_i m_j/(m_i + m_j) = m/2 for two disks of mass m (wall disks
are given the mobile mass and moved, not frozen, so every pair has m_eff =
m/2).  Hence K_n = m k_n, K_t = m k_t, γ_n = 2η_n, γ_t = 2η_t (docs/physics.md §6).

The Python driver (``worker.py``) executes :attr:`Deck.setup` and then
drives ``run`` in chunks; the written file ends with the equivalent single
``run`` so it also runs standalone under ``lmp -in``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from shearstudy import __version__
from shearstudy.contact import LammpsParams
from shearstudy.dem import native
from shearstudy.errors import ShearstudyError
from shearstudy.runfolder import INITIAL
from shearstudy.scene import Scene

MOBILE, WALL = 1, 2  # atom types


def _style(law: LammpsParams, mu: float) -> str:
    if law.history:
        return (f"gran/hooke/history {law.Kn:.10g} {law.Kt:.10g} "
                f"{law.gamma_n:.10g} {law.gamma_t:.10g} {mu:.10g} 1")
    # no tangential interaction: gran/hooke with zero tangential damping and friction
    return f"gran/hooke {law.Kn:.10g} 0 {law.gamma_n:.10g} 0 0 0"


def pair_lines(law: LammpsParams) -> list[str]:
    """``pair_style`` and ``pair_coeff`` lines for atom types MOBILE (1) and WALL (2).

    With ``walls.friction = false`` the mobile–wall pairs get their own gran/hooke/history with μ = 0
    (``pair_style hybrid``), so the tangential force F_t, capped at μ|F_n|, vanishes there.
    """
    if not law.wall_frictionless:
        return [f"pair_style      {_style(law, law.mu)}", "pair_coeff      * *"]
    return [f"pair_style      hybrid {_style(law, law.mu)} {_style(law, law.wall_mu)}",
            f"pair_coeff      {MOBILE} {MOBILE} gran/hooke/history 1   # mobile-mobile: mu",
            f"pair_coeff      {MOBILE} {WALL} gran/hooke/history 2   # mobile-wall: mu = 0 (walls.friction = false)",
            f"pair_coeff      {WALL} {WALL} gran/hooke/history 2   # never used (wall-wall pairs excluded)"]


def restored_pair_lines(law: LammpsParams) -> list[str]:
    """The pair settings again, right after ``read_restart`` (docs/lammps.md).

    LAMMPS's granular Hooke styles write their constants to a restart but not their ``limit_damping`` flag, and
    do not initialise it when they are rebuilt from one: a resumed or branched run then zeroes the attractive
    damping force at the end of a contact, or not, by chance (measured: a resumed run's contact forces differ
    from the contact law's in some runs and not in others).  Issuing the same style again only re-reads its
    settings and keeps the contact history; a ``hybrid`` style is rebuilt instead, so there the tangential
    history of the contacts open at the restart starts again from zero."""
    return ["# pair settings again: a restart does not keep the limit_damping flag (docs/lammps.md)",
            *pair_lines(law)]


def lammps_contact(scene: Scene) -> LammpsParams:
    """Eqs. (3)–(4) -> LAMMPS parameters through m_eff = m/2 (:mod:`shearstudy.contact`)."""
    return scene.contact_law.lammps


@dataclass(frozen=True)
class Deck:
    """A generated deck: ``setup`` (everything before the run) and the run length in steps."""

    scene: Scene
    setup: str
    n_steps: int

    @property
    def text(self) -> str:
        return (self.setup +
                "\n# ---- run: shearstudy drives this in chunks of measure.sample_every steps ----\n"
                f"run             {self.n_steps}\n")

    def write(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(self.text)
        return path


def y_bounds(scene: Scene) -> tuple[float, float]:
    """Box bounds along y (LAMMPS units): one wall-disk diameter beyond the wall-disk centres."""
    ybox = scene.wall_y + scene.walls.diameter
    return -ybox, ybox


#: characters that end or change a word of a LAMMPS input line unless the word is quoted: white space splits it,
#: ``#`` starts a comment, ``$`` a variable, quotes open a quoted word
_LAMMPS_SPECIAL = re.compile(r"[\s#$'\"&]")


def lammps_path(path) -> str:
    """A file path as one word of a LAMMPS command: as it is when LAMMPS reads it as one, else in triple quotes,
    inside which LAMMPS keeps spaces, quotes, ``#`` and ``$`` as they are (so the shipped decks keep their plain
    paths, and a run folder such as ``~/my runs/`` works)."""
    text = str(path)
    if not _LAMMPS_SPECIAL.search(text):
        return text
    if '"""' in text:
        raise ShearstudyError(f"path {text!r}: LAMMPS cannot read a file name holding three double quotes in a row")
    return f'"""{text}"""'


def _f(x: float) -> str:
    return f"{x:.10g}"


def shear_deck(scene: Scene, dump_path: str = "dump.lammpstrj", restart_path: str | None = None,
               omp: bool = False, initial_path: str = INITIAL) -> Deck:
    """The plane-shear deck of Sec. II B for ``scene``.

    ``restart_path`` (a LAMMPS file pattern with ``*``) adds periodic restart
    files every ``scene.checkpoint_steps`` steps (the driver passes it; a
    standalone deck has none).  ``omp``: the deck will run under ``-sf omp``
    (OpenMP threads); see :func:`_integrator`.  ``initial_path``: the data file of
    a warm start (``initial.profile``; :func:`shearstudy.dem.initial.write_data`).
    """
    rows = (_header(scene) + _system(scene, initial_path) + _interactions(scene) + _initial_velocities(scene)
            + _fixes(scene, dump_path, omp=omp) + _checkpoints(scene, restart_path))
    return Deck(scene=scene, setup="\n".join(rows), n_steps=scene.n_steps)


def resume_setup(scene: Scene, restart_file: str, dump_path: str = "dump.lammpstrj",
                 restart_path: str | None = None, wall_v: tuple[float, float] | None = None,
                 omp: bool = False) -> str:
    """Setup text that continues ``scene`` from a restart file.

    The restart holds box, atoms, groups, velocities, the pair style with its
    contact history (read in a fresh process, docs/lammps.md) and fix move's
    reference state; neighbour settings, fixes and computes are re-issued
    with the same IDs, and no velocities are created.  ``wall_v`` gives the
    Eq. (8) wall velocities at the checkpoint.
    """
    rows = (["atom_modify     map array", f"read_restart    {lammps_path(restart_file)}", "comm_modify     vel yes"]
            + restored_pair_lines(lammps_contact(scene)) + _neighbours(scene) + _fixes(scene, dump_path, append_dump=True, wall_v=wall_v, omp=omp)
            + _checkpoints(scene, restart_path))
    return "\n".join(rows)


def branch_setup(scene: Scene, restart_file: str, dump_path: str = "dump.lammpstrj",
                 restart_path: str | None = None, omp: bool = False) -> str:
    """Setup text that starts a new run of ``scene`` from another run's restart file (a branch).

    As :func:`resume_setup`, but the step counter restarts at 0, the scene's own time step applies, and the
    wall motion is re-issued under new fix IDs: fix move would otherwise restore its reference state from
    the restart and, with a new step counter or time step, put the walls back where they started.
    """
    rows = (["atom_modify     map array", f"read_restart    {lammps_path(restart_file)}", "comm_modify     vel yes",
             "reset_timestep  0   # a branch counts its own steps"]
            + restored_pair_lines(lammps_contact(scene)) + _neighbours(scene) + _fixes(scene, dump_path, omp=omp, wall_ids=("branchtop", "branchbot"))
            + _checkpoints(scene, restart_path))
    return "\n".join(rows)


def _header(s: Scene) -> list[str]:
    p, H = s.particles, s.box.height
    return [
        f"# shearstudy {__version__} deck for scene '{s.name}' (generated: edit the scene, not this file)",
        "# Saitoh & Hayakawa, PRE 75, 021302 (2007): 2D disks sheared between bumpy walls at +-U/2.",
        f"# units lj, sigma = m = U0 = 1; one scene time unit 2 sigma/U = {_f(s.time_unit)} LAMMPS time units",
        f"# N = {p.n}, Delta = {_f(H)}, nubar = {_f(s.box.nubar)}, L = N pi d^2/4/(nubar Delta) = {_f(s.length)}",
        "",
        "units           lj",
        "dimension       2",
        "atom_style      sphere",
        "atom_modify     map array          # the sampler gathers atoms by ID",
        "boundary        p f p              # periodic in x (Sec. II B), walls in y",
        "comm_modify     vel yes            # granular pair styles need ghost velocities",
        "",
    ]


def _mobile_disks(s: Scene, inner: float, initial_path: str) -> list[str]:
    """The mobile disks: at random non-overlapping positions (the paper's cold start, Sec. II C), or, with
    ``initial.profile`` or ``initial.state``, the warm start of :mod:`shearstudy.dem.initial` read from
    ``initial_path``."""
    p, L = s.particles, s.length
    if s.initial.warm:
        kept = s.initial.velocities == "kept"
        said = (f"placed and moving as the steady profile {s.initial.profile!r} says" if s.initial.profile else
                f"where the steady configuration {s.initial.state!r} has them, "
                + ("each with its stored velocity" if kept else "with fresh velocity fluctuations"))
        return [f"# mobile disks of a warm start: {said}",
                f"read_data       {lammps_path(initial_path)} add append   # positions, velocities, spins (shearstudy.dem.initial)"]
    return ["# mobile disks at random non-overlapping positions (Sec. II C)",
            f"region          inner block 0 {_f(L)} {_f(-inner)} {_f(inner)} -0.5 0.5 units box",
            f"create_atoms    {MOBILE} random {p.n} {s.time.seed} inner overlap {_f(p.diameter)} maxtry 1000 units box"
            "   # units box: the overlap distance is sigma, not the wall lattice's unit"]


def _system(s: Scene, initial_path: str = INITIAL) -> list[str]:
    """Box, wall disks, mobile disks, their sizes and masses, groups."""
    p, w, H, L = s.particles, s.walls, s.box.height, s.length
    yw = s.wall_y
    ylo, yhi = y_bounds(s)
    inner = H / 2 - p.diameter / 2  # mobile centres start inside the wall crests
    # lattice constant 1 (scale 1/spacing is the lj reduced density), rows one unit apart in y
    lattice = f"lattice         custom {_f(1 / s.wall_spacing)} a1 {_f(s.wall_spacing)} 0 0 a2 0 1 0 a3 0 0 1 basis 0 0 0"
    return [
        f"region          box block 0 {_f(L)} {_f(ylo)} {_f(yhi)} -0.5 0.5 units box",
        "create_box      2 box",
        "",
        f"# bumpy walls (Sec. II B): {s.n_wall} disks of diameter {_f(w.diameter)} per wall, spacing "
        f"{_f(s.wall_spacing)}, centres at y = +-{_f(yw)} so the crests are at +-Delta/2",
        f"{lattice} origin 0.5 {_f(yw % 1.0)} 0",
        f"region          wtop block INF INF {_f(yw - 0.25)} {_f(yw + 0.25)} INF INF units box",
        f"region          wbot block INF INF {_f(-yw - 0.25)} {_f(-yw + 0.25)} INF INF units box",
        f"create_atoms    {WALL} region wtop",
        f"{lattice} origin 0.5 {_f((-yw) % 1.0)} 0",
        f"create_atoms    {WALL} region wbot",
        "",
        *_mobile_disks(s, inner, initial_path),
        "",
        f"set             type {MOBILE} diameter {_f(p.diameter)}",
        f"set             type {MOBILE} mass {_f(p.mass)}   # explicit: set density would give sphere masses",
        f"set             type {WALL} diameter {_f(w.diameter)}",
        f"set             type {WALL} mass {_f(p.mass)}   # wall disks as heavy as mobile ones: m_eff = m/2 for every pair",
        f"group           mobile type {MOBILE}",
        "group           wtop region wtop",
        "group           wbot region wbot",
        "",
    ]


def _neighbours(s: Scene) -> list[str]:
    return ["neighbor        0.2 bin",
            f"neigh_modify    delay 0 every 1 check yes exclude type {WALL} {WALL}   # wall-wall pairs never interact",
            f"timestep        {_f(s.dt_lammps)}   # = {_f(s.time.dt)} (2 sigma/U)"]


def _interactions(s: Scene) -> list[str]:
    return (["# contact law, Eqs. (3)-(4): K = m k, gamma = 2 eta because LAMMPS damps with m_eff = m/2",
             *pair_lines(lammps_contact(s))] + _neighbours(s) + [""])


def _initial_velocities(s: Scene) -> list[str]:
    v_wall = s.walls.U / 2
    T0 = s.initial.theta * s.walls.U * s.walls.U / 8  # θ = 8T/U² (Eq. 19); LAMMPS 2D temperature = ½⟨|c|²⟩ m = T
    mobile = ([f"# Maxwellian initial velocities at theta = {_f(s.initial.theta)} (T = theta U^2/8), no net momentum",
               f"velocity        mobile create {_f(T0)} {s.time.seed} dist gaussian mom yes rot no loop geom"]
              if not s.initial.warm else ["# the warm start's velocities and spins came with its data file"])
    return [
        *mobile,
        f"velocity        wtop set {_f(v_wall)} 0 0",
        f"velocity        wbot set {_f(-v_wall)} 0 0",
        "",
    ]


def _integrator(s: Scene, omp: bool) -> list[str]:
    """The time integration of the mobile disks.

    With rotation, ``fix nve/sphere disc`` gives the disc inertia I = mσ²/8 of Eq. (6).  Its
    OpenMP variant ``nve/sphere/omp`` accepts ``disc`` but integrates with the sphere inertia
    0.4 m r² (checked: an oblique collision spins differently), so under ``-sf omp`` the plain
    fix is kept by switching the suffix off around it.
    """
    if not s.contact.tangential:
        return ["fix             integrate mobile nve               # no tangential force: no rotation"]
    line = "fix             integrate mobile nve/sphere disc   # rotation with I = m sigma^2/8 (Eq. 6)"
    if omp:
        return ["suffix          off   # nve/sphere/omp ignores 'disc': keep the plain fix", line,
                "suffix          on"]
    return [line]


def _fixes(s: Scene, dump_path: str, append_dump: bool = False,
           wall_v: tuple[float, float] | None = None, omp: bool = False,
           wall_ids: tuple[str, str] = ("movetop", "movebot")) -> list[str]:
    """Integration, wall motion, measurements, thermo and enforce2d (last)."""
    w, S = s.walls, s.measure.sample_every
    v_wall = w.U / 2
    v_top, v_bot = wall_v or (v_wall, -v_wall)
    rows = _integrator(s, omp)
    if w.dynamics == "constant":
        rows += [f"fix             {wall_ids[0]} wtop move linear {_f(v_wall)} 0 0   # walls at +-U/2",
                 f"fix             {wall_ids[1]} wbot move linear {_f(-v_wall)} 0 0"]
    else:
        rows += ["# Eq. (8) walls: the driver integrates M_w dc/dt = -m gamma_w (c - U/2) + F_ex between chunks",
                 f"variable        vtop internal {v_top!r}",
                 f"variable        vbot internal {v_bot!r}",
                 "variable        vzero equal 0.0   # y must be held: NULL/NULL would integrate it freely",
                 "fix             movetop wtop move variable NULL NULL NULL v_vtop v_vzero NULL",
                 "fix             movebot wbot move variable NULL NULL NULL v_vbot v_vzero NULL"]
    if s.measure.wall_forces or w.dynamics == "eq8":
        k = wall_every(s)
        rows += ["",
                 f"# forces on the walls, averaged between samples ({S} steps), evaluated every "
                 + ("step" if k == 1 else f"{k} steps (about a tenth of a contact)"),
                 "compute         ftop wtop reduce sum fx fy",
                 "compute         fbot wbot reduce sum fx fy",
                 f"fix             wallforce all ave/time {k} {S // k} {S} c_ftop[1] c_ftop[2] c_fbot[1] c_fbot[2]"]
    if s.measure.contacts:
        rows += [""] + contact_lines()
    if s.measure.dissipation and not compiled_dissipation(s):
        rows += [""] + dissipation_lines(s)
    if s.measure.stress:
        rows += [""] + _stress_lines(s)
        if s.measure.band:
            rows += [""] + _stress_band_lines(s)
    if compiled_dissipation(s):
        rows += [""] + _dissipation_sums_lines(s)
    if s.measure.stress_pairs:
        rows += [""] + stress_pairs_lines(s)
    if s.measure.dump_every:
        rows += ["",
                 f"dump            frames mobile custom {s.measure.dump_every} {lammps_path(dump_path)} id type x y z vx vy vz",
                 "dump_modify     frames sort id" + (" append yes" if append_dump else "")]
    rows += ["",
             "thermo_style    custom step atoms",
             "thermo_modify   lost error   # a disk leaving the box stops the run",
             f"thermo          {max(s.n_steps // 10, S)}",
             "fix             2d all enforce2d   # last fix: zero z motion and in-plane spin axes",
             ""]
    return rows


def contact_lines() -> list[str]:
    """The contact fractions among mobile disks (measure.contacts), read by ``series.Contacts``."""
    return ["# contacts among mobile disks (Sec. V: fraction in contact, multibody)",
            "compute         ncontact mobile contact/atom mobile",
            "variable        incontact atom c_ncontact>0",
            "variable        multibody atom c_ncontact>1",
            "compute         contacts mobile reduce sum v_incontact v_multibody c_ncontact"]


def stress_bins(s: Scene) -> dict:
    """Bins of the stress measurement: the profile slabs (``measure.bin``) extended by whole bins to the box
    bounds, so every atom, wall disks included, falls in one (units σ)."""
    H, h = s.box.height, s.measure.bin
    ylo, yhi = y_bounds(s)
    pad = int(math.ceil((yhi - H / 2) / h - 1e-9))
    return {"y0": -H / 2 - pad * h, "y1": H / 2 + pad * h, "h": h, "pad": pad, "n": s.n_bins,
            "bins": s.n_bins + 2 * pad}


def _every(s: Scene, asked: int, per_contact: int) -> int:
    """Steps between evaluations of an in-LAMMPS average: ``asked``, or (0) a ``per_contact``-th of the contact
    duration t_c; lowered to a divisor of ``sample_every`` so every sample interval holds whole evaluations."""
    S = s.measure.sample_every
    every = min(S, asked or max(1, int(s.contact_time / s.dt_lammps / per_contact)))  # counting down from more hung
    while S % every:
        every -= 1
    return max(1, every)


def wall_every(s: Scene) -> int:
    """Steps between evaluations of the wall forces averaged between samples: ``measure.wall_every``, or (0)
    a tenth of a contact duration t_c; always a divisor of ``sample_every``.  Evaluating the two group sums
    every step costs a third of the LAMMPS loop of the paper scene (analysis/benchmarks/full/dem/
    worker_overhead.md); a contact's force pulse lasts t_c, so sampling it ten times per contact leaves the
    average unbiased and its error set by the number of collisions, not by the sampling."""
    return _every(s, s.measure.wall_every, 10)


def _cadence_words(s: Scene) -> str:
    """How the deck's comments name the stress sums' cadence: the default's reason, or the scene's own choice."""
    if not s.measure.stress_every:
        return "about half a contact"
    return f"measure.stress_every, {stress_every(s) * s.dt_lammps / s.contact_time:.2g} of a contact"


def stress_every(s: Scene) -> int:
    """Steps between evaluations of the collisional stress: ``measure.stress_every``, or (0) about half a
    contact duration t_c, so every contact is seen twice on average; always a divisor of ``sample_every``."""
    return _every(s, s.measure.stress_every, 2)


def dissipation_every(s: Scene) -> int:
    """Steps between evaluations of the contacts' losses summed inside LAMMPS (:func:`compiled_dissipation`):
    ``measure.dissipation_every``, or (0) :func:`stress_every`; always a divisor of ``sample_every``.  A loss
    is a pulse that lasts one contact duration t_c and is zero outside it, so it needs about two evaluations per
    contact; the stress's force sums across a slab edge vary more smoothly in time and tolerate fewer
    (analysis/benchmarks/full/dem/sample_cadence_<case>.md)."""
    return _every(s, s.measure.dissipation_every, 2) if s.measure.dissipation_every else stress_every(s)


#: the stress measurement's per-bin columns, in the order of the deck's ``fix ave/chunk stress``
STRESS_COLUMNS = ("fx", "fy", "fxy", "fyy", "sxx", "syy", "sxy", "qc")


def _stress_lines(s: Scene) -> list[str]:
    """Per-bin sums of f, f·y, the per-atom virial and its energy flux, averaged between samples (measure.stress):
    by LAMMPS atom-style variables and ``fix ave/chunk``, or with ``measure.compiled`` by the plugin's fix
    (:mod:`shearstudy.dem.native`), which also sums the band frame's ỹ bins in the same pass when the band is
    measured.  Either way the deck's ``stcol*`` vector variables hold the sums (:data:`STRESS_COLUMNS`)."""
    g = stress_bins(s)
    y0, h, S, E = _f(g["y0"]), _f(g["h"]), s.measure.sample_every, stress_every(s)
    rows = [
        "# local stress and heat flux (measure.stress): per-bin sums of the per-atom forces f, f*y, the per-atom",
        f"# virial and its energy flux, every {E} steps ({_cadence_words(s)}) and averaged over the {S} steps",
        f"# between samples; bins of {h} sigma spanning the whole box, wall disks included",
    ]
    if s.measure.compiled:
        band = ""
        if s.measure.band:  # the band frame's ỹ bins, summed in the same pass (read by _stress_band_lines' fix)
            gb = band_stress_bins(s)
            band = f" band {_f(gb['y0'])} {_f(gb['h'])} {gb['bins']}"
        return rows + [
            f"# (measure.compiled: summed in one pass by shearstudy's plugin, {native.SOURCE.name})",
            f"plugin          load {lammps_path(native.plugin_path())}",
            "compute         stsa all stress/atom NULL virial",
            f"fix             stress all {native.FIX_STYLE} {E} {S // E} {S} stsa channel {y0} {h} {g['bins']}{band}",
        ] + _stress_columns("stress", "stcol", first_column=3)
    rows += [
        f"compute         stbin all chunk/atom bin/1d y {y0} {h} bound y {y0} {_f(g['y1'])} units box",
        "variable        stfxy atom fx*y",
        "variable        stfyy atom fy*y",
        "compute         stsa all stress/atom NULL virial",
        "variable        stqc atom -(c_stsa[4]*vx+c_stsa[2]*vy)   # collisional energy flux, half of each contact",
    ]
    return rows + _stress_sums(s, "stress", "stbin", "st", "stcol", first_column=3)


def _stress_sums(s: Scene, fix: str, chunk: str, var: str, column_prefix: str, first_column: int) -> list[str]:
    """The fix averaging the per-bin sums of :data:`STRESS_COLUMNS` between samples, and one vector-style
    variable per column (:func:`_stress_columns`).  ``var`` prefixes the f·y (or f·ỹ) atom variables;
    ``first_column`` is the fix's column of the first sum (after the chunk's coordinate and count columns)."""
    E, S = stress_every(s), s.measure.sample_every
    rows = [f"fix             {fix} all ave/chunk {E} {S // E} {S} {chunk} fx fy v_{var}fxy v_{var}fyy "
            "c_stsa[1] c_stsa[2] c_stsa[4] v_stqc norm none"]
    return rows + _stress_columns(fix, column_prefix, first_column)


def _stress_columns(fix: str, column_prefix: str, first_column: int) -> list[str]:
    """One vector-style variable per column of :data:`STRESS_COLUMNS` (``column_prefix`` + name), so the sampler
    reads each in one call; ``first_column`` is the fix's column of the first sum."""
    return [f"variable        {column_prefix}{name} vector f_{fix}[{k + first_column}]"
            for k, name in enumerate(STRESS_COLUMNS)]


def dissipation_lines(s: Scene) -> list[str]:
    """The pairs in contact, read by the dissipation measurement at every sample (measure.dissipation)."""
    tangential = " p1 p2 p8 p9" if s.contact.tangential else " dx"  # (two columns: a local array)
    return ["# the pairs in contact (measure.dissipation): distance" + (", the tangential force (p1 p2) and "
            "sliding velocity (p8 p9) of gran/hooke/history" if s.contact.tangential else "") + ", and their atom IDs",
            f"compute         dispair all pair/local dist{tangential} cutoff radius",
            "compute         disids all property/local patom1 patom2 cutoff radius"]


def compiled_dissipation(s: Scene) -> bool:
    """Whether the channel's dissipation is summed inside LAMMPS by the plugin (``measure.dissipation`` with
    ``measure.compiled``): every contact's losses every :func:`dissipation_every` steps, averaged between samples,
    instead of read by Python at the sample instants (:func:`dissipation_lines`)."""
    return s.measure.dissipation and s.measure.compiled and s.box.kind == "channel"


#: the plugin fix of the compiled dissipation measurement (:func:`_dissipation_sums_lines`)
DISSIPATION_FIX = "dissip"


def dissipation_band_bins(s: Scene) -> dict:
    """ỹ bins of the band-frame dissipation (units σ): the band profiles' slabs
    (:class:`shearstudy.dem.band.BandFrameAccumulator`), ``measure.bin`` wide."""
    from shearstudy.dem.band import BandFrameAccumulator

    edges = BandFrameAccumulator(s.box.height, s.length, bin=s.measure.bin, diameter=s.particles.diameter).y_edges
    return {"y0": float(edges[0]), "h": s.measure.bin, "bins": int(edges.size - 1)}


def _dissipation_sums_lines(s: Scene) -> list[str]:
    """The plugin's fix summing every contact's losses per slab (and with the band, per ỹ slab of the band frame
    the stress stores in the atoms), every :func:`dissipation_every` steps and averaged between samples; the deck's
    ``ds*`` vector variables hold its two columns (bulk power, its tangential part; channel slabs, then band
    slabs).  It follows the stress measurement's lines, which load the plugin."""
    E, S = dissipation_every(s), s.measure.sample_every
    lc = lammps_contact(s)
    H = s.box.height
    band = ""
    if s.measure.band:
        gb = dissipation_band_bins(s)
        band = f" band {_f(gb['y0'])} {_f(gb['h'])} {gb['bins']}"
    return ["# every contact's losses (measure.dissipation, measure.compiled): the normal dashpot and, with friction,",
            f"# the tangential loss, every {E} steps and averaged over the {S} steps between samples, per slab of the",
            "# pair midpoint (channel, then the band frame's slabs), mobile-mobile pairs; totals with the wall pairs",
            f"fix             {DISSIPATION_FIX} mobile {native.DISSIPATION_STYLE} {E} {S // E} {S} {lc.gamma_n!r} "
            f"{lc.Kn!r} {int(s.contact.tangential)} channel {_f(-H / 2)} {_f(H / s.n_bins)} {s.n_bins}{band}",
            f"variable        dsD vector f_{DISSIPATION_FIX}[1]",
            f"variable        dsDt vector f_{DISSIPATION_FIX}[2]"]


def stress_pairs_lines(s: Scene) -> list[str]:
    """Every contact's branch, force (with friction also the tangential force p1 p2 of ``gran/hooke/history``)
    and atom IDs, read by the second route to the collisional stress at every sample (measure.stress_pairs)."""
    tangential = " p1 p2" if s.contact.tangential else ""
    return ["# every contact's branch and force (measure.stress_pairs): the second route to the collisional stress",
            f"compute         stpair all pair/local dx dy fx fy{tangential} cutoff radius",
            "compute         stpids all property/local patom1 patom2 cutoff radius"]


def band_stress_bins(s: Scene) -> dict:
    """ỹ bins of the band-frame stress (units σ): ``measure.bin`` wide, edges at whole multiples of it (the band
    profiles' lattice), wide enough that every atom's ỹ = (y − y_c)/√(1 + y_c′²), wall disks included, falls
    inside for any centreline in the channel: |ỹ| ≤ y_hi − y_lo."""
    h = s.measure.bin
    ylo, yhi = y_bounds(s)
    n = int(math.ceil((yhi - ylo) / h - 1e-9))
    return {"y0": -n * h, "y1": n * h, "h": h, "bins": 2 * n}


#: the fix that holds the band centreline in every atom: a deck measures the band-frame stress iff it defines it
BAND_FRAME_FIX = "sbframe"


def measures_band_stress(deck_text: str) -> bool:
    """Whether a deck (its text) measures the stress in the band's frame (:func:`_stress_band_lines`)."""
    return f"fix             {BAND_FRAME_FIX} " in deck_text


def _stress_band_lines(s: Scene) -> list[str]:
    """The stress sums of :func:`_stress_lines` again, binned by the distance ỹ from the band centreline.

    At every sample shearstudy stores in each atom (``fix property/atom``) the centreline's height ``d_sbyc``
    and slope ``d_sbsl`` at the atom's x, 1/√(1 + slope²) ``d_sbis`` and its unwrapped x ``d_sbx0``.  Until the
    next sample ỹ = (y − y_c − y_c′ (x_u − x_0)) / √(1 + y_c′²): the centreline continued along its tangent, as
    the atom moves a fraction of σ in x between samples (docs/physics.md §8).  ỹ is evaluated once per stress
    evaluation (``fix store/state``) and shared by the bin index and the f·ỹ sums; evaluating the Fourier
    series itself in an atom-style variable made the run seven times slower (measured).  With
    ``measure.compiled`` the channel's plugin fix (:func:`_stress_lines`, :mod:`shearstudy.dem.native`) computes
    ỹ, its bin and the sums in its own pass, from the same stored centreline, and ``fix stressband`` here shows
    them as an array of their own."""
    g = band_stress_bins(s)
    E = stress_every(s)
    rows = [
        "# the same sums in the band's frame (measure.stress with measure.band): binned by the distance from the",
        "# band centreline, which shearstudy stores in every atom at every sample (height, slope, 1/sqrt(1+slope^2),",
        f"# unwrapped x), continued along its tangent until the next; bins of {_f(g['h'])} sigma",
        f"fix             {BAND_FRAME_FIX} all property/atom d_sbyc d_sbsl d_sbis d_sbx0 ghost no",
        "compute         sbxu all property/atom xu",
    ]
    if s.measure.compiled:
        # the channel's fix sums the ỹ bins in the same pass (_stress_lines); this fix shows them
        return rows + [f"fix             stressband all {native.BAND_STYLE} stress"] + _stress_columns("stressband",
                                                                                                   "sbcol", 2)
    rows += [
        "variable        sbytv atom (y-d_sbyc-d_sbsl*(c_sbxu-d_sbx0))*d_sbis",
        f"fix             sbyt all store/state {E} v_sbytv",
        f"variable        sbbin atom floor((f_sbyt-({_f(g['y0'])}))/{_f(g['h'])})+1",
        f"compute         sbchunk all chunk/atom v_sbbin nchunk once limit {g['bins']} exact compress no",
        "variable        sbfxy atom fx*f_sbyt",
        "variable        sbfyy atom fy*f_sbyt",
    ]
    # chunks of an atom-style variable carry no coordinate column: the count is column 1, the sums follow
    return rows + _stress_sums(s, "stressband", "sbchunk", "sb", "sbcol", first_column=2)


def _checkpoints(s: Scene, restart_path: str | None) -> list[str]:
    if not restart_path:
        return []
    return [f"restart         {s.checkpoint_steps} {lammps_path(restart_path)}   # checkpoints with contact history", ""]
