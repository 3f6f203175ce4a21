"""The homogeneous-shear scene kind (``[box] kind = "lees-edwards"``): what such a scene means and the rules it obeys.

A Lees–Edwards scene is a periodic box of ``particles.n`` disks, height L_y = ``box.height`` and length
L_x = N π d²/4 / (ν L_y) (the channel's formula, with ν = ``box.nubar``), sheared at the uniform rate
γ̇ = ``box.shear_rate`` by tilting it (``fix deform ... xy erate``), so that the images above and below move at
±γ̇ L_y: simple shear with no walls, the homogeneous state whose constitutive functions a closure is made of
(docs/physics.md §10).  The LAMMPS deck is :mod:`shearstudy.dem.lees_edwards`; this module holds what the scene
validation needs and imports nothing of the package above the base modules.

Units: the scene's (:mod:`shearstudy.scene`): lengths σ, times 2σ/U, γ̇ in U/(2σ) — the paper's ∂_y u_x (velocity
U/2 per σ).  ``walls.U`` keeps its role as the velocity unit; the wall keys themselves mean nothing here.
"""

from __future__ import annotations

import math

import numpy as np

#: the densest area fraction random sequential placement with diameter d0 is asked to reach: above it the disks
#: are placed with the smaller diameter d0 = d √(NU_PLACE / ν) and grown to d (:func:`growth_diameters`)
NU_PLACE = 0.35
#: the largest relative growth of the diameter per growth stage: the overlaps it makes, at most this fraction of σ,
#: cost ½ k_n δ² ≈ 0.04 m U₀² each at k_n = 3000 (docs/physics.md §10)
GROWTH_STEP = 0.005
#: steps run after each growth stage (about a contact duration at the paper's δt, ~50 steps per contact)
GROWTH_RUN = 50
#: steps run at full size after the growth, before the velocities are drawn (~20 contact durations)
RELAX_RUN = 1000
#: the smallest box side, in disk diameters (the neighbour cutoff and LAMMPS's tilted-box limits need room)
MIN_SIDE = 5.0
#: measurements of the channel that have no meaning in the homogeneous box (no walls, no band frame)
CHANNEL_ONLY = ("band", "stress", "stress_pairs")


def shear_rate_lammps(scene) -> float:
    """γ̇ in LAMMPS units (1/time, time σ/U₀): the scene's ∂_y u_x, in (U/2)/σ, over one scene time unit 2σ/U."""
    return scene.box.shear_rate / scene.time_unit


def growth_diameters(scene) -> list[float]:
    """Diameters of the growth stages after random placement (σ), ending with ``particles.diameter``; empty when
    the disks are placed at full size (ν ≤ :data:`NU_PLACE`)."""
    d, nu = scene.particles.diameter, scene.box.nubar
    if nu <= NU_PLACE:
        return []
    d0 = d * math.sqrt(NU_PLACE / nu)
    n = math.ceil(math.log(d / d0) / math.log1p(GROWTH_STEP))
    return [d0 * (d / d0) ** (k / n) for k in range(n + 1)]


def placement_diameter(scene) -> float:
    """Diameter (σ) the random placement keeps apart: d, or the first growth stage's."""
    stages = growth_diameters(scene)
    return stages[0] if stages else scene.particles.diameter


def scene_problems(s, raw: dict) -> list[str]:
    """The rules a Lees–Edwards scene obeys, as one-line messages naming the field and its allowed range."""
    out = []
    d = s.particles.diameter
    if not s.box.shear_rate > 0:
        out.append(f"box.shear_rate = {s.box.shear_rate!r}: must be > 0 U/(2σ) with box.kind = 'lees-edwards' "
                   "(the imposed ∂_y u_x)")
    L = s.length
    if not (s.box.height >= MIN_SIDE * d and MIN_SIDE * d <= L < math.inf):
        out.append(f"box.height = {s.box.height:g}: with particles.n = {s.particles.n} and box.nubar = "
                   f"{s.box.nubar:g} the box is {L:.4g} x {s.box.height:g} σ; both sides must be at least "
                   f"{MIN_SIDE:g} particles.diameter = {MIN_SIDE * d:g} σ with box.kind = 'lees-edwards'")
    for key in CHANNEL_ONLY:
        if getattr(s.measure, key):
            out.append(f"measure.{key} = true: a channel measurement (walls or a band frame); must be false with "
                       "box.kind = 'lees-edwards'")
    if s.walls.dynamics != "constant":
        out.append(f"walls.dynamics = {s.walls.dynamics!r}: must be 'constant' with box.kind = 'lees-edwards' "
                   "(there are no walls)")
    if s.time.stop != "end":
        out.append(f"time.stop = {s.time.stop!r}: must be 'end' with box.kind = 'lees-edwards' (its steadiness is "
                   "judged after the run, from the shear power: shearstudy.study.homogeneous)")
    if s.initial.profile:
        out.append(f"initial.profile = {s.initial.profile!r}: must be empty with box.kind = 'lees-edwards' "
                   "(the box starts uniform, at initial.theta about the imposed shear)")
    if s.initial.state:
        out.append(f"initial.state = {s.initial.state!r}: must be empty with box.kind = 'lees-edwards' "
                   "(the box starts uniform, at initial.theta about the imposed shear)")
    return out


def image_separation(dx, dy, dvx, length: float, height: float, tilt: float, rate: float):
    """The Lees–Edwards image convention (docs/physics.md §10), the one place it is written: the branch and the
    relative x velocity of disk i to the nearest image of disk j, from the raw differences of their coordinates
    ``dx`` = x_i − x_j, ``dy`` = y_i − y_j [σ] and x velocities ``dvx`` = v_xi − v_xj (any unit), in a box
    ``length`` × ``height`` [σ] whose tilt is ``tilt`` [σ] (the xy of the deformed box, ≡ γ̇L_y t modulo the
    flips by L_x) and whose shear rate is ``rate`` [the velocity unit of ``dvx`` per σ].

    The image of j n boxes up (n = round(dy/L_y)) sits at (x_j + n·tilt, y_j + n·L_y) and moves at v_xj + n·γ̇L_y
    (``remap v``), so the branch is (dx − n·tilt, dy − n·L_y) with x then folded into ±L_x/2, and the relative x
    velocity dvx − n·γ̇L_y; the y velocity needs no shift.  Returns (dx, dy, dvx) of the image pair (arrays)."""
    dx, dy, dvx = (np.array(a, dtype=float, copy=True) for a in (dx, dy, dvx))
    n = np.round(dy / height)
    dx -= n * tilt
    dy -= n * height
    dvx -= n * rate * height
    dx -= length * np.round(dx / length)
    return dx, dy, dvx
