"""``shearstudy check SCENE.toml``: validate a scene; ``--keys`` lists every scene key."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("check", help="validate a scene file (exit 2 with one message per bad field)",
                       description="Validate a scene and print what it implies (box length, wall disks, steps, "
                                   "contact duration, restitution); a bad scene exits 2 naming every bad field "
                                   "and its allowed range. --keys lists every scene key.")
    p.add_argument("scene", nargs="?", help="scene TOML file (default: the embedded quick scene)")
    p.add_argument("--keys", action="store_true", help="list every scene key with default, range and unit")
    p.set_defaults(func=main)


def main(args) -> int:
    from shearstudy import scene as scene_mod
    from shearstudy.cli import load_scene
    from shearstudy.errors import ShearstudyError

    if args.keys and args.scene:
        raise ShearstudyError("--keys lists the scene keys and takes no SCENE; give one or the other")
    if args.keys:
        for key, default, allowed, doc in scene_mod.keys_table():
            print(f"{key:<22} {default:<12} {allowed:<28} {doc}")
        return 0
    s = load_scene(args.scene)
    rows = [
        ("scene", s.name),
        ("mobile disks N", s.particles.n),
        ("channel height Δ [σ]", s.box.height),
        ("mean area fraction ν̄", s.box.nubar),
        ("box length L [σ]", f"{s.length:.6g}"),
        ("wall disks per wall", f"{s.n_wall} (spacing {s.wall_spacing:.6g} σ)"),
        ("time steps", f"{s.n_steps} (δt = {s.time.dt:g}, t_end = {s.time.t_end:g} in 2σ/U)"),
        ("contact duration t_c [2σ/U]", f"{s.contact_time / s.time_unit:.5g} ({s.contact_time / s.dt_lammps:.1f} steps)"),
        ("ē particle-particle (closed form)", f"{s.e_pp_closed_form():.5f} (η_n = {s.eta_n:.6g})"),
        ("profile windows", f"{s.n_steps // s.window_steps} of {s.measure.window:g}, {s.n_bins} slabs"),
    ]
    width = max(len(r[0]) for r in rows)
    print("scene is valid")
    for k, v in rows:
        print(f"  {k:<{width}}  {v}")
    return 0
