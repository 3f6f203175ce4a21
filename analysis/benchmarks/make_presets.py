"""Write the ``-fast`` and ``-full`` presets of the paper scenes.

    python analysis/benchmarks/make_presets.py

Reads ``analysis/benchmarks/full/dem/timestep_steady.json`` (written by ``timestep_steady.py summarize``) and
writes ``shearstudy/data/paper-{rotational,nonrotational}-{fast,full}.toml``, their user copies in ``inputs/``
and their decks in ``inputs/decks/``.  A ``-fast`` preset is the literal scene with the chosen δt; a ``-full``
preset (the full-precision design) keeps the literal δt.  A ``-full`` preset samples every
``shearstudy.study.pipeline.SAMPLE_TIME`` (the literal study's interval), a ``-fast`` one every
``FAST_SAMPLE_TIME`` with the collisional sums every ``FAST_STRESS_CONTACTS`` of a contact (both defined there,
with why); both have every measurement on, and a run that stops
at the steady state (energy balance, band, profiles; the band judged by ``time.steady_rule`` = "settled") after
averaging ``time.average``, capped at ``time.t_end``.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

# 2σ/U between samples: the literal study's and the -fast presets' design, with why
from shearstudy.study.pipeline import FAST_SAMPLE_TIME, FAST_STRESS_CONTACTS, SAMPLE_TIME

REPO = Path(__file__).resolve().parents[2]
RESULT = REPO / "analysis" / "benchmarks" / "full" / "dem" / "timestep_steady.json"
CAP = 8000.0  # 2σ/U: the longest a preset run goes when it has not become steady
SNAPSHOTS = "20, 60, 380, 1000"
#: how the presets' criterion judges the band (time.steady_rule): re-judged on longer and longer stretches of two
#: cold N = 5000 seeds, the trend rule's onset stayed a few blocks behind the data's end while the settled rule's
#: held where the band had formed (analysis/warm/onset_stability.json)
STEADY_RULE = "settled"


def preset_text(literal: str, case: str, factor: float, dt: float, preset: str = "fast") -> str:
    """The literal scene's TOML with the preset's [time] and [measure] (comments say where each came from);
    ``preset`` the name's suffix ("fast": δt = ``factor`` × 4e-4, the benchmark's choice; "full": the literal δt)."""
    sample_time = FAST_SAMPLE_TIME if preset == "fast" else SAMPLE_TIME
    every = round(sample_time / dt)
    head = literal.split("[particles]")[0]
    body = "[particles]" + literal.split("[particles]")[1]
    name = f"paper-{case}-{preset}"
    why = ("the full-precision design: the paper's own δt" if preset == "full" else
           "the largest δt the benchmark accepted" if factor > 1 else
           "the literal δt: β(10°) of a binary collision moves by more than its error at 2δt")
    head = re.sub(r'^name = ".*"$', f'name = "{name}"', head, flags=re.M)
    head = re.sub(r'^description = "(.*)"$', lambda m: f'description = "{m.group(1)}; δt = {dt:g}, stops at the '
                  'steady state"', head, flags=re.M)
    head = (f"# Preset written by analysis/benchmarks/make_presets.py from analysis/benchmarks/full/dem/\n"
            f"# timestep_steady.json: δt = {factor:g} × 4e-4 ({why}); what it costs in accuracy\n"
            f"# and buys in time is in the README.  The literal scene is paper-{case}.\n" + head)
    time_sec = (f"[time]\ndt = {dt:g}\nt_end = {CAP:g}          # a cap: the run stops once steady and averaged\n"
                "seed = 1\ncheckpoint = 100.0\nstop = \"steady\"        # energy balance, band and profiles "
                "(shearstudy.dem.steadiness)\naverage = 1000.0\nsteady_block = 100.0\n"
                f'steady_rule = "{STEADY_RULE}"   # the band judged against its own wander (docs/physics.md §9)\n')
    cadence = ""
    if preset == "fast":
        from shearstudy import scene as scene_mod
        from shearstudy.dem.deck import stress_every

        s = scene_mod.shipped(f"paper-{case}").with_values({"time.dt": dt, "measure.sample_every": every,
                                                           "measure.window": 10.0, "time.t_end": CAP})
        sums = int(FAST_STRESS_CONTACTS * s.contact_time / s.dt_lammps)
        losses = stress_every(s)  # the default cadence: about half a contact
        cadence = (f"stress_every = {sums}        # {FAST_STRESS_CONTACTS:g} of a contact duration\n"
                   f"dissipation_every = {losses}   # about half a contact, the default of the sums\n")
    meas_sec = (f"[measure]\nbin = 1.0\nsample_every = {every}      # {sample_time:g} time units\nwindow = 10.0\n"
                "blocks = 5\ncontacts = true\nwall_forces = true\ndump_every = 0\n"
                f'snapshots = "{SNAPSHOTS}"\ndissipation = true\nstress = true\nband = true\n' + cadence)
    body = re.sub(r"\[time\].*?(?=\n\[)", time_sec, body, flags=re.S)
    body = re.sub(r"\[measure\].*\Z", meas_sec, body, flags=re.S)
    return head + body


def main() -> int:
    from shearstudy import scene as scene_mod
    from shearstudy.dem.deck import shear_deck

    res = json.loads(RESULT.read_text())
    for case, factor in res["chosen_factor"].items():
        literal = (REPO / "shearstudy" / "data" / f"paper-{case}.toml").read_text()
        dt_literal = scene_mod.shipped(f"paper-{case}").time.dt
        for preset, f, dt in (("fast", factor, res["chosen_dt"][case]), ("full", 1.0, dt_literal)):
            text = preset_text(literal, case, f, dt, preset)
            name = f"paper-{case}-{preset}"
            for path in (REPO / "shearstudy" / "data" / f"{name}.toml", REPO / "inputs" / f"{name}.toml"):
                path.write_text(text)
            s = scene_mod.load(REPO / "inputs" / f"{name}.toml")
            shear_deck(s).write(REPO / "inputs" / "decks" / f"{name}.lmp")
            print(f"{name}: δt = {dt:g}, sample every {s.measure.sample_every} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
