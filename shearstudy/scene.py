"""Scenes: what to simulate, read from TOML, validated and converted to LAMMPS units in one place.

A scene is a TOML file with the sections below; every key, its default, its
allowed range and its unit is declared once, in the section dataclasses, and
validation, documentation (``shearstudy check --keys``) and dotted-key
overrides (``walls.spacing = 1.5``) all read that declaration.

Units of the scene file
-----------------------
The paper's (Saitoh & Hayakawa 2007, Eq. 19): lengths in σ (the diameter of a
mobile disk), masses in m, times in 2σ/U, temperatures in U²/8.  The contact
constants k_n, k_t, η_n, η_t of Eqs. (3)–(4) are in units of U₀/σ (η) and
(U₀/σ)² (k), with U₀ = 1 the LAMMPS velocity unit; they equal the paper's
(U/σ)² and U/σ units when ``walls.U = 1`` (the default).  LAMMPS runs in
``units lj`` with σ = m = U₀ = 1, so its time unit is σ/U₀ and a scene time
t (units 2σ/U) is 2t/U LAMMPS time units.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from shearstudy import contact as contact_mod
from shearstudy.errors import InputError, SceneError
from shearstudy.limits import INT_MAX
from shearstudy.profiles import MAX_SLABS
from shearstudy.units import Units

REQUIRED = object()  # sentinel default: the key must be given

#: densest mean area fraction the random sequential placement of LAMMPS
#: ``create_atoms random ... overlap ... maxtry 1000`` reliably reaches in a channel: measured,
#: all disks placed at ν̄ = 0.40 for N = 300, Δ = 30 and N = 5000, Δ = 180, but only 298 of 300 at
#: 0.45 (random sequential adsorption jams at 0.547 in 2D); the worker also checks the count
NU_PLACEMENT_MAX = 0.40

#: densest area fraction of a Lees–Edwards box: its disks are placed at random with a smaller diameter and grown
#: (shearstudy.dem.lees_edwards), which reaches beyond the channel's placement but not hexagonal packing 0.9069
NU_LEES_EDWARDS_MAX = 0.85

#: the largest time step allowed, as a fraction of the binary contact duration t_c
MAX_DT_FRACTION_OF_CONTACT = 0.25



def spec(default=REQUIRED, lo=None, hi=None, *, lo_open=False, hi_open=False, choices=None,
         units="", doc=""):
    """A declared scene key: default, allowed range (open or closed ends) or choices, unit, meaning."""
    return field(default=default, metadata=dict(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                                                choices=choices, units=units, doc=doc))


@dataclass(frozen=True)
class Particles:
    n: int = spec(lo=1, hi=INT_MAX, doc="number of mobile disks N")
    diameter: float = spec(1.0, lo=0, lo_open=True, units="σ", doc="disk diameter")
    mass: float = spec(1.0, lo=0, lo_open=True, units="m", doc="disk mass")


@dataclass(frozen=True)
class Box:
    height: float = spec(lo=0, lo_open=True, units="σ", doc="channel height Δ between the wall crests "
                                                             "(lees-edwards: the periodic box height L_y)")
    nubar: float = spec(lo=0, hi=NU_PLACEMENT_MAX, lo_open=True, units="1",
                        doc="mean area fraction ν̄ = N π d²/4 / (L Δ); sets the box length L "
                            f"(with kind = 'lees-edwards' allowed up to {NU_LEES_EDWARDS_MAX})")
    kind: str = spec("channel", choices=("channel", "lees-edwards"),
                     doc="'channel': disks between bumpy walls at ±U/2 (the paper's plane shear); 'lees-edwards': "
                         "homogeneous simple shear of a periodic triclinic box at box.shear_rate, no walls "
                         "(shearstudy.dem.lees_edwards)")
    shear_rate: float = spec(0.0, lo=0, units="U/(2σ)",
                             doc="with kind = 'lees-edwards': the imposed shear rate ∂_y u_x (paper units, "
                                 "velocity U/2 per σ); required there, ignored in a channel")


@dataclass(frozen=True)
class Walls:
    diameter: float = spec(1.0, lo=0, lo_open=True, units="σ", doc="diameter of the wall disks")
    spacing: float = spec(1.0, lo=0, lo_open=True, units="σ",
                          doc="centre-to-centre distance of wall disks (rounded so L/spacing is whole)")
    U: float = spec(1.0, lo=0, lo_open=True, units="U₀",
                    doc="relative wall speed U: the top wall moves at +U/2, the bottom at −U/2")
    friction: bool = spec(True, doc="tangential force (spring, dashpot, Coulomb μ) between mobile and wall disks; "
                               "false: wall contacts are frictionless (only matters with contact.tangential)")
    dynamics: str = spec("constant", choices=("constant", "eq8"),
                         doc="'constant': walls at ±U/2; 'eq8': the paper's Eq. (8) relaxing wall")
    mass_ratio: float = spec(5.0e6, lo=0, lo_open=True, units="m", doc="Eq. (8) wall mass M_w / m")
    gamma: float = spec(10.0, lo=0, units="U/(2σ)", doc="Eq. (8) relaxation rate γ_w")


@dataclass(frozen=True)
class Contact:
    kn: float = spec(3.0e3, lo=0, lo_open=True, units="(U₀/σ)²", doc="normal stiffness k_n, Eq. (3)")
    kt: float = spec(7.5e2, lo=0, lo_open=True, units="(U₀/σ)²", doc="tangential stiffness k_t, Eq. (4)")
    eta_n: float = spec(3.0, lo=0, units="U₀/σ", doc="normal damping η_n, Eq. (3)")
    eta_t: float = spec(1.5, lo=0, units="U₀/σ", doc="tangential damping η_t, Eq. (4)")
    mu: float = spec(0.2, lo=0, hi=1, units="1", doc="Coulomb friction μ, Eq. (4)")
    tangential: bool = spec(True, doc="tangential forces and disk rotation on (false: frictionless, no rotation)")
    target_e: float | None = spec(None, lo=0, hi=1, lo_open=True, hi_open=True, units="1",
                                  doc="if set, η_n is chosen so the particle-particle ē equals it "
                                      "(see contact.calibrate); then eta_n must not be given")
    calibrate: str = spec("closed-form", choices=("closed-form", "measured"),
                          doc="how target_e sets η_n: 'closed-form' of the linear spring-dashpot "
                              "(docs/physics.md), or 'measured': the ē LAMMPS binary collisions give at this δt "
                              "(phase-averaged velocity Verlet, shearstudy.contact). "
                              "Ignored without target_e")


#: the rules the steadiness criterion can judge the band's order parameters by (``time.steady_rule``;
#: shearstudy.dem.steadiness)
STEADY_RULES = ("trend", "settled")


@dataclass(frozen=True)
class Time:
    dt: float = spec(4.0e-4, lo=0, lo_open=True, units="2σ/U", doc="time step δt")
    t_end: float = spec(lo=0, lo_open=True, units="2σ/U", doc="run length")
    seed: int = spec(1, lo=1, hi=INT_MAX, doc="random seed (positions and velocities)")
    checkpoint: float = spec(0.0, lo=0, units="2σ/U",
                             doc="interval of restart checkpoints, a whole number of measure.window "
                                 "(0: about a tenth of the run)")
    stop: str = spec("end", choices=("end", "steady"),
                     doc="'end': run to t_end; 'steady': stop once the steady state (energy balance, order "
                         "parameters, profiles; shearstudy.dem.steadiness) has lasted time.average, with t_end "
                         "as the cap")
    average: float = spec(1000.0, lo=0, lo_open=True, units="2σ/U",
                          doc="with time.stop = 'steady': averaging time after the steady onset, a whole number "
                              "of measure.window")
    steady_block: float = spec(100.0, lo=0, lo_open=True, units="2σ/U",
                               doc="length of the blocks the steadiness criterion compares, a whole number of "
                                   "measure.window")
    steady_rule: str = spec("trend", choices=STEADY_RULES,
                            doc="how the steadiness criterion judges the band's order parameters: 'trend', no "
                                "straight-line change over the steady stretch beyond two errors; 'settled', every "
                                "block within three times the stretch's own scatter (errors and wander) of its mean, "
                                "no straight-line change beyond four times the block means' scatter about it, and the "
                                "profiles' χ² judged against its own median (docs/physics.md §9)")


@dataclass(frozen=True)
class Initial:
    theta: float = spec(1.0, lo=0, lo_open=True, units="U²/8",
                        doc="temperature of the initial Maxwellian (unstated in the paper)")
    profile: str = spec("", doc="warm start: the disks placed and moving as a steady profile nu, u_x, theta(y) "
                                "says ('paper-nonrotational', 'paper-rotational': the committed study's; a "
                                "profiles .npz file; a run folder), instead of at random at initial.theta "
                                "('': the paper's cold start; shearstudy.dem.initial)")
    state: str = spec("", doc="warm start from a steady configuration: the disks where a steady state had them, "
                              "with that state's velocity fluctuations handed out anew within 1σ slabs (seeded "
                              "by time.seed), so every seed is a new microstate of the same state (a shipped "
                              "name, see shearstudy.profiles.SHIPPED_STATES; a snapshots .npz, its last frame; "
                              "a run folder, its last snapshot; '': no)")
    velocities: str = spec("fresh", choices=("fresh", "kept"),
                           doc="with initial.state: 'fresh' hands each 1σ slab's velocity and spin fluctuations out "
                               "anew (a new microstate; the band relaxes from it, docs/physics.md §9); 'kept' "
                               "starts every disk with the velocity and spin the configuration stored, continuing "
                               "its trajectory (to the file's float32 precision; contacts start without their "
                               "tangential history)")

    @property
    def warm(self) -> bool:
        """Whether the run starts warm (from a profile or a configuration), its disks read from a data file."""
        return bool(self.profile or self.state)


@dataclass(frozen=True)
class Measure:
    bin: float = spec(1.0, lo=0, lo_open=True, units="σ", doc="slab width of the profiles")
    sample_every: int = spec(100, lo=1, units="steps", doc="steps between profile samples")
    window: float = spec(10.0, lo=0, lo_open=True, units="2σ/U", doc="length of each averaging window")
    blocks: int = spec(5, lo=2, doc="blocks per window for the standard errors")
    contacts: bool = spec(True, doc="sample the fraction of disks in contact and in multibody contact")
    wall_forces: bool = spec(True, doc="sample the time-averaged forces on both walls")
    wall_every: int = spec(0, lo=0, units="steps",
                           doc="steps between evaluations of the wall forces that are averaged between samples "
                               "(0: a tenth of a contact duration, so each contact's force pulse is seen about "
                               "ten times; 1: every step); a divisor of sample_every")
    dump_every: int = spec(0, lo=0, units="steps", doc="steps between dump frames (0: no dump)")
    snapshots: str = spec("", units="2σ/U",
                          doc="comma-separated times, e.g. \"20, 60, 380\", at which the mobile positions, "
                              "velocities and spins are written to snapshots.npz (each at the first sample at or "
                              "after it; a string because scene values are scalars; empty: none)")
    dissipation: bool = spec(False, doc="measure at every sample the power lost by every contact: normal "
                                        "dashpot and, with friction, the tangential loss (dissipation.csv; "
                                        "per-slab profile in dissipation.npz); with compiled, in the channel, "
                                        "evaluated every stress_every steps and averaged between samples")
    stress: bool = spec(False, doc="measure the pressure tensor and heat flux per slab, kinetic and "
                                   "collisional parts, the collisional ones summed inside LAMMPS (stress.npz; "
                                   "with band also in the band's frame, stress-band.npz)")
    stress_every: int = spec(0, lo=0, units="steps",
                             doc="steps between evaluations of the collisional stress (0: about half a contact "
                                 "duration, so each contact is seen about twice); a divisor of sample_every")
    dissipation_every: int = spec(0, lo=0, units="steps",
                                  doc="steps between evaluations of the contacts' losses summed inside LAMMPS "
                                      "(measure.dissipation with measure.compiled; 0: every stress_every steps); "
                                      "a contact's loss is a pulse of one contact duration, so it needs about two "
                                      "evaluations per contact where the stress's force sums need fewer; a divisor "
                                      "of sample_every")
    compiled: bool = spec(False, doc="sum measure.stress per slab with shearstudy's compiled LAMMPS plugin, one "
                                     "pass over the atoms per evaluation, instead of atom-style variables: the "
                                     "same numbers, faster; with measure.dissipation the plugin also sums the "
                                     "contacts' losses every dissipation_every steps, so they are averaged between "
                                     "samples instead of read at them; built on first use with the machine's C++ "
                                     "compiler (shearstudy.dem.native); needs measure.stress")
    stress_pairs: bool = spec(False, doc="check measure.stress by a second route: at every sample, every contact's "
                                         "force and branch vector from LAMMPS's pair list, shared among the slabs "
                                         "its branch crosses (collisional P_xy, P_yx, P_yy, P_xx and the energy flux "
                                         "with the couple part; stress-pairs.npz; needs measure.stress and --np 1)")
    band: bool = spec(False, doc="measure the dense band's centreline y_c(x) and the profiles against the "
                                 "distance from it, the band's own frame (band.npz, band_line.npz; with "
                                 "dissipation, dissipation-band.npz)")
    band_frame_time: float = spec(10.0, lo=0, units="2σ/U",
                                  doc="time over which the band-frame stress and dissipation average the fitted "
                                      "centreline (an exponential moving average, so that the frame follows the "
                                      "band and not the noise of one sample's fit; 0: each sample's own fit)")

    def __post_init__(self):
        self.snapshot_times  # parse now, so a bad list is a scene error

    @property
    def snapshot_times(self) -> tuple[float, ...]:
        """The times of ``snapshots`` (units 2σ/U), sorted; raises :class:`SceneError` if unparsable."""
        parts = [x.strip() for x in self.snapshots.replace(";", ",").split(",") if x.strip()]
        try:
            times = sorted(float(x) for x in parts)
        except ValueError:
            times = None
        if times is None or not all(math.isfinite(t) and t > 0 for t in times):
            raise SceneError([f"measure.snapshots = {self.snapshots!r}: must be comma-separated positive times "
                              "(units 2σ/U), e.g. \"20, 60, 380\""], "scene")
        return tuple(times)


@dataclass(frozen=True)
class Monitor:
    max_overlap: float = spec(0.1, lo=0, hi=1, lo_open=True, units="σ",
                              doc="largest allowed overlap of two mobile disks (checked every window)")
    max_energy: float = spec(100.0, lo=0, lo_open=True, units="m U²/2 per disk",
                             doc="largest allowed kinetic energy per mobile disk (checked every sample)")


SECTIONS = {"particles": Particles, "box": Box, "walls": Walls, "contact": Contact,
            "time": Time, "initial": Initial, "measure": Measure, "monitor": Monitor}
TOP_KEYS = ("name", "description")  # strings


@dataclass(frozen=True)
class Scene:
    """A validated scene.  Derived geometry and LAMMPS parameters are properties."""

    particles: Particles
    box: Box
    walls: Walls
    contact: Contact
    time: Time
    initial: Initial = Initial()
    measure: Measure = Measure()
    monitor: Monitor = Monitor()
    name: str = "scene"
    description: str = ""

    # -- geometry (units σ) ---------------------------------------------------
    @property
    def length(self) -> float:
        """Box length L along x from N, Δ and ν̄: L = N π d²/4 / (ν̄ Δ), units σ."""
        d = self.particles.diameter
        return self.particles.n * math.pi / 4 * d * d / self.box.nubar / self.box.height  # inf, not an error, if huge

    @property
    def n_wall(self) -> int:
        """Wall disks per wall: L / spacing rounded, so the periodic wall has no seam."""
        return max(1, round(self.length / self.walls.spacing))

    @property
    def wall_spacing(self) -> float:
        """Actual wall-disk spacing L / n_wall, units σ."""
        return self.length / self.n_wall

    @property
    def wall_y(self) -> float:
        """y of the top wall-disk centres: the crests of the bumpy wall are at ±Δ/2."""
        return self.box.height / 2 + self.walls.diameter / 2

    @property
    def n_bins(self) -> int:
        return round(self.box.height / self.measure.bin)

    # -- units and time (LAMMPS units: σ/U₀) -----------------------------------
    @property
    def units(self) -> Units:
        """Conversions to the paper's units for this scene's wall speed (:mod:`shearstudy.units`)."""
        return Units(self.walls.U)

    @property
    def time_unit(self) -> float:
        """One scene time unit 2σ/U in LAMMPS time units."""
        return self.units.time

    @property
    def dt_lammps(self) -> float:
        return self.time.dt * self.time_unit

    @property
    def n_steps(self) -> int:
        return round(self.time.t_end / self.time.dt)

    @property
    def window_steps(self) -> int:
        return round(self.measure.window / self.time.dt)

    @property
    def checkpoint_steps(self) -> int:
        """Steps between restart checkpoints: whole windows (``time.checkpoint``, or ~ a tenth of the run)."""
        W = self.window_steps
        if self.time.checkpoint > 0:
            return round(self.time.checkpoint / self.time.dt)
        return max(1, round(self.n_steps / W / 10)) * W

    # -- contact law (:mod:`shearstudy.contact`) ---------------------------------
    @property
    def eta_n(self) -> float:
        """η_n, from the scene or solved from ``contact.target_e`` (``contact.calibrate``: the closed form,
        or the ē LAMMPS's integrator gives at this δt)."""
        c = self.contact
        if c.target_e is None:
            return c.eta_n
        if c.calibrate == "measured":
            return contact_mod.eta_n_for_verlet_e(c.kn, c.target_e, self.dt_lammps)
        return contact_mod.eta_n_for_e(c.kn, c.target_e)

    @property
    def contact_law(self) -> contact_mod.ContactLaw:
        """Eqs. (3)–(4) with this scene's constants, masses and sizes."""
        c = self.contact
        return contact_mod.ContactLaw(kn=c.kn, kt=c.kt, eta_n=self.eta_n, eta_t=c.eta_t, mu=c.mu,
                                      tangential=c.tangential, mass=self.particles.mass,
                                      diameter=self.particles.diameter, wall_diameter=self.walls.diameter,
                                      wall_friction=self.walls.friction)

    @property
    def contact_time(self) -> float:
        """Binary contact duration t_c = π/√(2k_n − η_n²) (docs/physics.md, "Contact law"), LAMMPS time units."""
        return contact_mod.contact_time_pp(self.contact.kn, self.eta_n)

    def e_pp_closed_form(self) -> float:
        """Particle-particle normal restitution of the linear spring-dashpot (docs/physics.md, "Contact law")."""
        return contact_mod.e_pp(self.contact.kn, self.eta_n)

    # -- overrides and serialisation -----------------------------------------
    def to_dict(self) -> dict:
        out = {"name": self.name}
        if self.description:
            out["description"] = self.description
        for sec in SECTIONS:
            out[sec] = {k: v for k, v in dataclasses.asdict(getattr(self, sec)).items() if v is not None}
        if self.contact.target_e is not None:  # η_n is then derived from target_e, not given
            del out["contact"]["eta_n"]
        return out

    def identity(self) -> dict:
        """What makes this scene what it is: every value that differs from its key's default (plus name).

        Sweep points are named by a hash of this, so adding a scene key with a default (which every
        existing scene then takes) changes no existing point's name.
        """
        out = {"name": self.name}
        for sec, cls in SECTIONS.items():
            values = dataclasses.asdict(getattr(self, sec))
            given = {f.name: values[f.name] for f in fields(cls)
                     if values[f.name] is not None and (f.default is REQUIRED or values[f.name] != f.default)}
            if self.contact.target_e is not None and sec == "contact":
                given.pop("eta_n", None)  # derived from target_e
            if given:
                out[sec] = given
        return out

    def with_values(self, overrides: dict) -> "Scene":
        """A new validated scene with dotted keys replaced, e.g. ``{"walls.spacing": 1.5}``."""
        raw, source = self.to_dict(), f"scene {self.name!r} with {overrides}"
        keys = [k for k in overrides if not isinstance(k, str) or isinstance(raw.get(k.partition(".")[0]), str)
                and k.partition(".")[2]]
        if keys:  # a number as a key, or name.x: the key has no table to go in
            raise SceneError([f"{k!r}: not a scene key (give SECTION.KEY, e.g. 'walls.spacing'; "
                              f"sections: {', '.join(SECTIONS)})" for k in keys], source)
        for key, value in overrides.items():
            sec, _, k = key.partition(".")
            # target_e and eta_n are alternatives: giving one replaces the other
            rival = {("contact", "target_e"): "eta_n", ("contact", "eta_n"): "target_e"}.get((sec, k))
            if rival and key.replace(k, rival) not in overrides:
                raw.get(sec, {}).pop(rival, None)
            if not k:
                raw[sec] = value
            else:
                raw.setdefault(sec, {})[k] = value
        return from_dict(raw, source=source)

    def to_toml(self) -> str:
        return to_toml(self.to_dict())


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------

def _describe_range(meta) -> str:
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    right = ")" if meta["hi_open"] else "]"
    if lo is not None and hi is not None:
        return f"{left}{lo}, {hi}{right}"
    if lo is not None:
        return f"{'>' if meta['lo_open'] else '>='} {lo}"
    if hi is not None:
        return f"{'<' if meta['hi_open'] else '<='} {hi}"
    return "any finite value"


def _check_value(key: str, value, f: dataclasses.Field, problems: list[str]):
    """Type- and range-check one value; append a message and return None on failure."""
    meta = f.metadata
    kind = f.type if isinstance(f.type, str) else f.type.__name__
    want_bool = kind.startswith("bool")
    want_int = kind.startswith("int")
    want_str = kind.startswith("str")
    if want_bool:
        if not isinstance(value, bool):
            problems.append(f"{key} = {value!r}: must be true or false")
            return None
        return value
    if want_str:
        if meta["choices"] and not (_is_text(value) and value in meta["choices"]):
            problems.append(f"{key} = {value!r}: must be one of {', '.join(map(repr, meta['choices']))}")
            return None
        if not _is_text(value):
            problems.append(f"{key} = {value!r}: must be a string")
            return None
        return value
    unit = f" {meta['units']}" if meta["units"] else ""
    allowed = f"{_describe_range(meta)}{unit}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        problems.append(f"{key} = {value!r}: must be a {'whole number' if want_int else 'number'}, allowed range {allowed}")
        return None
    if want_int and not (isinstance(value, int) or float(value).is_integer()):
        problems.append(f"{key} = {value!r}: must be a whole number, allowed range {allowed}")
        return None
    if not math.isfinite(value):
        problems.append(f"{key} = {value!r}: must be finite, allowed range {allowed}")
        return None
    lo, hi = meta["lo"], meta["hi"]
    bad = ((lo is not None and (value < lo or (meta["lo_open"] and value == lo))) or
           (hi is not None and (value > hi or (meta["hi_open"] and value == hi))))
    if bad:
        problems.append(f"{key} = {value!r}: allowed range is {allowed} ({meta['doc']})")
        return None
    return int(value) if want_int else float(value)


def _cross_checks(s: Scene, raw: dict, problems: list[str]) -> None:
    """Rules that involve more than one key; each message names the keys it involves."""
    d = s.particles.diameter
    if s.box.kind == "lees-edwards":
        from shearstudy.lees_edwards import scene_problems

        problems.extend(scene_problems(s, raw))
    if s.initial.velocities == "kept" and not s.initial.state:
        problems.append("initial.velocities = 'kept': only a start from a configuration (initial.state) has "
                        "velocities to keep; give initial.state, or leave initial.velocities = 'fresh'")
    if s.initial.profile and s.initial.state:
        problems.append(f"initial.profile = {s.initial.profile!r} and initial.state = {s.initial.state!r}: a warm "
                        "start takes one source; give one of them and leave the other ''")
    if s.walls.spacing - s.walls.diameter >= d:
        problems.append(f"walls.spacing = {s.walls.spacing}: the gap between wall disks must be smaller than "
                        f"a disk, i.e. spacing < walls.diameter + particles.diameter = {s.walls.diameter + d}")
    if s.box.height < 2 * d:
        problems.append(f"box.height = {s.box.height}: must be at least two disk diameters, "
                        f"2 particles.diameter = {2 * d} σ")
    if s.measure.bin > s.box.height:
        problems.append(f"measure.bin = {s.measure.bin}: must not exceed the channel height box.height = {s.box.height}")
    elif s.box.height / s.measure.bin > MAX_SLABS:
        problems.append(f"measure.bin = {s.measure.bin:g}: box.height = {s.box.height:g} would hold "
                        f"{s.box.height / s.measure.bin:.3g} slabs, at most {MAX_SLABS}")
    elif abs(s.box.height / s.measure.bin - s.n_bins) > 1e-9 * s.n_bins:
        problems.append(f"measure.bin = {s.measure.bin}: must divide box.height = {s.box.height} into whole slabs")
    L = s.length
    if not 0 < L / s.walls.spacing <= INT_MAX:
        problems.append(f"box.nubar = {s.box.nubar:g}: with particles.n = {s.particles.n}, particles.diameter = {d:g} "
                        f"and box.height = {s.box.height:g} the box length L = {L:.3g} σ would hold "
                        f"{L / s.walls.spacing:.3g} wall disks of walls.spacing = {s.walls.spacing:g}, at most {INT_MAX}")
    if s.contact.calibrate != "closed-form" and s.contact.target_e is None:
        problems.append(f"contact.calibrate = {s.contact.calibrate!r}: only applies with contact.target_e, "
                        "which is not given")
    if "target_e" in raw.get("contact", {}) and "eta_n" in raw.get("contact", {}):
        problems.append("contact.target_e and contact.eta_n are both given: give one (target_e sets eta_n)")
    # (fast walls are allowed: monitor.max_overlap stops a run whose disks overlap too much, with where and when)
    T0 = s.initial.theta * s.walls.U * s.walls.U / 8  # the deck's initial temperature, LAMMPS units
    if not 0 < T0 < math.inf:
        problems.append(f"initial.theta = {s.initial.theta:g}: with walls.U = {s.walls.U:g} the initial temperature "
                        f"θU²/8 = {T0:g} (LAMMPS units) is not a finite positive number")
    if problems:
        return  # the contact and the step counts below need a sound geometry and contact law
    try:
        s.eta_n  # solved from contact.target_e, by the measured calibration a simulation of LAMMPS's integrator
    except InputError as exc:
        problems.append(f"contact.target_e = {s.contact.target_e:g}: with contact.calibrate = "
                        f"{s.contact.calibrate!r} and time.dt = {s.time.dt:g}: {exc}")
        return
    if s.eta_n >= math.sqrt(2 * s.contact.kn):
        problems.append(f"contact.eta_n = {s.eta_n:g}: must satisfy η_n² < 2 k_n (contact.kn = {s.contact.kn:g}), "
                        f"i.e. η_n < {math.sqrt(2 * s.contact.kn):.6g} (an overdamped contact never separates)")
    elif not s.dt_lammps <= MAX_DT_FRACTION_OF_CONTACT * s.contact_time:
        tc = s.contact_time / s.time_unit
        problems.append(f"time.dt = {s.time.dt:g}: must be at most {MAX_DT_FRACTION_OF_CONTACT} of the contact "
                        f"duration t_c = {tc:.4g} (2σ/U, from contact.kn, contact.eta_n and walls.U), "
                        f"i.e. dt <= {MAX_DT_FRACTION_OF_CONTACT * tc:.4g}")
    if not _step_counts(s, problems):
        return
    n_steps, S = s.n_steps, s.measure.sample_every
    if abs(s.time.t_end / s.time.dt - n_steps) > 1e-6 * max(1, n_steps):
        problems.append(f"time.t_end = {s.time.t_end:g}: must be a whole number of time steps time.dt = {s.time.dt:g}")
    if abs(s.measure.window / s.time.dt - s.window_steps) > 1e-6 * max(1, s.window_steps):
        problems.append(f"measure.window = {s.measure.window:g}: must be a whole number of time steps time.dt = {s.time.dt:g}")
    if s.window_steps % S:
        problems.append(f"measure.sample_every = {S}: must divide the window of {s.window_steps} steps "
                        f"(measure.window = {s.measure.window:g} of time.dt = {s.time.dt:g})")
    if s.window_steps > n_steps:
        problems.append(f"measure.window = {s.measure.window:g}: must not exceed time.t_end = {s.time.t_end:g}")
    elif n_steps % s.window_steps:
        problems.append(f"measure.window = {s.measure.window:g}: must divide time.t_end = {s.time.t_end:g} "
                        "into whole windows")
    if s.window_steps // S < s.measure.blocks:
        problems.append(f"measure.blocks = {s.measure.blocks}: a window (measure.window = {s.measure.window:g}) holds "
                        f"only {s.window_steps // S} samples of measure.sample_every = {S} steps of time.dt = {s.time.dt:g}")
    if s.time.checkpoint > 0 and (abs(s.time.checkpoint / s.time.dt - s.checkpoint_steps) > 1e-6 * s.checkpoint_steps
                                  or s.checkpoint_steps % s.window_steps):
        problems.append(f"time.checkpoint = {s.time.checkpoint:g}: must be a whole number of windows "
                        f"(measure.window = {s.measure.window:g})")
    if s.time.stop == "steady":
        for key, value in (("time.average", s.time.average), ("time.steady_block", s.time.steady_block)):
            steps = value / s.time.dt
            if abs(steps - round(steps)) > 1e-6 * max(1, steps) or round(steps) % max(1, s.window_steps):
                problems.append(f"{key} = {value:g}: must be a whole number of windows "
                                f"(measure.window = {s.measure.window:g}) with time.stop = 'steady'")
    if s.measure.compiled and not s.measure.stress:
        problems.append("measure.compiled = true: needs measure.stress = true (it is how that measurement is summed)")
    if s.measure.stress_pairs and not s.measure.stress:
        problems.append("measure.stress_pairs = true: needs measure.stress = true (it checks that measurement)")
    for key, every in (("measure.dump_every", s.measure.dump_every), ("measure.wall_every", s.measure.wall_every),
                       ("measure.stress_every", s.measure.stress_every),
                       ("measure.dissipation_every", s.measure.dissipation_every)):
        if every > INT_MAX:
            problems.append(f"{key} = {every}: at most {INT_MAX} steps (LAMMPS counts steps in a C int)")
    if s.measure.dump_every and s.measure.dump_every % S:
        problems.append(f"measure.dump_every = {s.measure.dump_every}: must be a multiple of "
                        f"measure.sample_every = {S}, so dump frames are sample frames")


def _step_counts(s: Scene, problems: list[str]) -> bool:
    """Every time given in the scene is between one and :data:`INT_MAX` time steps (LAMMPS's ``run N`` and
    ``restart N`` take a C int); False, with the problems added, otherwise."""
    times = [("time.t_end", s.time.t_end, 1), ("measure.window", s.measure.window, 1),
             ("time.checkpoint", s.time.checkpoint, 0)]
    if s.time.stop == "steady":
        times += [("time.average", s.time.average, 1), ("time.steady_block", s.time.steady_block, 1)]
    ok = True
    for key, value, least in times:
        steps = value / s.time.dt
        if not least - 0.5 <= steps <= INT_MAX:
            ok = False
            problems.append(f"{key} = {value:g}: is {steps:.3g} time steps of time.dt = {s.time.dt:g}; allowed "
                            f"{least} to {INT_MAX} steps (LAMMPS counts steps in a C int)")
    return ok


#: the longest scene name (in UTF-8 bytes): a run folder adds "-YYYYmmdd-HHMMSS" and a file name holds 255 bytes
NAME_MAX = 200


def _is_text(value) -> bool:
    """A string that a UTF-8 scene file can hold (not one with a lone surrogate, as a bad argv byte gives)."""
    if not isinstance(value, str):
        return False
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _good_name(name: str) -> bool:
    """A scene name fit for a folder name and a deck comment: one printable line, no path separator."""
    return 0 < len(name.encode("utf-8")) <= NAME_MAX and name.isprintable() and not set("/\\") & set(name) and not name.startswith(".")


def _kind_range(raw: dict, key: str, f):
    """The declared key ``f``, with the range a Lees–Edwards box allows where it differs from the channel's: its
    area fraction goes up to :data:`NU_LEES_EDWARDS_MAX` (its disks are grown, not only placed)."""
    box = raw.get("box")
    if key == "box.nubar" and isinstance(box, dict) and box.get("kind") == "lees-edwards":
        from types import SimpleNamespace

        return SimpleNamespace(type=f.type, default=f.default, metadata={**f.metadata, "hi": NU_LEES_EDWARDS_MAX})
    return f


def from_dict(raw: dict, source: str = "scene", recorded: bool = False) -> Scene:
    """Validate a raw (TOML-shaped) dict; raise :class:`SceneError` listing every problem.

    ``recorded``: the scene a run folder recorded when it was made; the files it named then (a warm start's
    ``initial.profile``) are not looked for again, since the run holds what it read from them."""
    problems: list[str] = []
    for key in raw:
        if key not in SECTIONS and key not in TOP_KEYS:
            allowed = ", ".join(list(SECTIONS) + list(TOP_KEYS))
            problems.append(f"{key}: unknown key or section (allowed: {allowed})")
    built = {}
    for sec, cls in SECTIONS.items():
        given = raw.get(sec, {})
        if not isinstance(given, dict):
            problems.append(f"[{sec}] must be a table of keys")
            given = {}
        names = {f.name: f for f in fields(cls)}
        for key in given:
            if key not in names:
                problems.append(f"{sec}.{key}: unknown key (allowed in [{sec}]: {', '.join(names)})")
        values = {}
        for name, f in names.items():
            key = f"{sec}.{name}"
            f = _kind_range(raw, key, f)
            if name in given:
                v = _check_value(key, given[name], f, problems)
                if v is not None:
                    values[name] = v
                elif f.default is not REQUIRED:
                    values[name] = f.default
            elif f.default is REQUIRED:
                problems.append(f"{key}: missing (required; {f.metadata['doc']}"
                                f"{', units ' + f.metadata['units'] if f.metadata['units'] else ''})")
            else:
                values[name] = f.default
        built[sec] = values
    for key in TOP_KEYS:
        if key in raw and not _is_text(raw[key]):
            problems.append(f"{key} = {raw[key]!r}: must be a string")
    name = raw.get("name", "scene")
    if _is_text(name) and not _good_name(name):
        problems.append(f"name = {name[:80]!r}{'...' if len(name) > 80 else ''}: must be printable text of 1 to {NAME_MAX} "
                        "bytes without '/' or '\\' and not starting with '.' (it names run folders and "
                        "is written into the LAMMPS deck)")
    if problems:
        raise SceneError(problems, source)
    try:
        scene = Scene(**{sec: cls(**built[sec]) for sec, cls in SECTIONS.items()},
                      name=str(raw.get("name", "scene")), description=str(raw.get("description", "")))
    except SceneError as exc:  # a section's own parse (measure.snapshots) knows no source: name the file
        raise SceneError(exc.problems, source) from None
    _cross_checks(scene, raw, problems)
    if not recorded:
        problems.extend(_source_problems(scene))
    if problems:
        raise SceneError(problems, source)
    return scene


def _source_problems(s: Scene) -> list[str]:
    """The files a scene names that are not there to run it from: the source of a warm start."""
    from shearstudy.profiles import check_source

    from shearstudy.states import check_state_source

    problems = []
    problem = check_source(s.initial.profile)
    if problem:
        problems.append(f"initial.profile = {s.initial.profile!r}: {problem}")
    problem = check_state_source(s.initial.state, s)
    if problem:
        problems.append(f"initial.state = {s.initial.state!r}: {problem}")
    return problems


#: scenes shipped inside the package (``shearstudy/data/<name>.toml``); ``inputs/`` holds editable copies
SHIPPED = ("quick", "paper-rotational", "paper-nonrotational", "paper-rotational-fast", "paper-nonrotational-fast",
           "paper-rotational-full", "paper-nonrotational-full")


def shipped_text(name: str) -> str:
    """The TOML text of a shipped scene (see :data:`SHIPPED`)."""
    if name not in SHIPPED:
        raise SceneError([f"no shipped scene named {name!r} (shipped: {', '.join(SHIPPED)})"], name)
    return resources.files("shearstudy").joinpath(f"data/{name}.toml").read_text()


def shipped(name: str) -> Scene:
    """A shipped scene by name, e.g. ``shipped("paper-rotational")``."""
    return load(name)


def load(path: str | Path | None = None, recorded: bool = False) -> Scene:
    """Load and validate a scene file.

    ``None`` gives the embedded default scene (``quick``); a bare name of :data:`SHIPPED` that is not
    an existing file gives that shipped scene (so ``shearstudy run paper-rotational`` works anywhere).
    ``recorded``: a run folder's own ``scene.toml`` (:func:`from_dict`).
    """
    if path is None or (str(path) in SHIPPED and not Path(path).exists()):
        default_name = "quick" if path is None else str(path)
        text = shipped_text(default_name)
        source = f"shipped scene {default_name!r} ({default_name}.toml in the package)"
    else:
        path = Path(path)
        if not path.exists():
            raise SceneError([f"file not found: {path}"], str(path))
        if path.is_dir():
            raise SceneError([f"{path} is a folder; give a scene TOML file (or one of {', '.join(SHIPPED)})"],
                             str(path))
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            raise SceneError([f"{path} is not a text file; a scene is a TOML file"], str(path)) from None
        source = str(path)
        default_name = path.stem
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError([f"not valid TOML: {exc}"], source) from exc
    raw.setdefault("name", default_name)
    return from_dict(raw, source, recorded=recorded)


def keys_table() -> list[tuple[str, str, str, str]]:
    """(dotted key, default, allowed, meaning) for every scene key, for documentation."""
    rows = []
    for sec, cls in SECTIONS.items():
        for f in fields(cls):
            m = f.metadata
            default = "required" if f.default is REQUIRED else repr(f.default)
            allowed = (", ".join(map(repr, m["choices"])) if m["choices"] else
                       "true/false" if str(f.type).startswith("bool") else
                       "text" if str(f.type).startswith("str") else _describe_range(m))
            unit = f" [{m['units']}]" if m["units"] else ""
            rows.append((f"{sec}.{f.name}", default, allowed + unit, m["doc"]))
    return rows


_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):  # a TOML basic string: quote, backslash and control characters escaped
        return '"' + "".join(_TOML_ESCAPES.get(c) or (f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else c)
                             for c in v) + '"'
    raise TypeError(f"cannot write {v!r} to TOML")


def to_toml(d: dict) -> str:
    """Write a scene dict (top keys plus one level of tables) as TOML."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items() if vv is not None]
    return "\n".join(lines) + "\n"
