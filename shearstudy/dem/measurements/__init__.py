"""What a DEM run measures: the list of measurements the worker loops over, one module per measurement.

Every measurement follows one protocol (:mod:`shearstudy.dem.measurements.protocol`: :class:`Frame`,
:class:`RunContext`, :class:`Measurement`, re-exported here).  A new measurement is one class in a module of
its own, listed in :func:`measurements_for` — nothing in the worker, the checkpoints or resume changes.
"""

from __future__ import annotations

from shearstudy.dem.measurements.protocol import Frame, Measurement, RunContext

__all__ = ["Frame", "Measurement", "RunContext", "measurements_for"]


def measurements_for(ctx: RunContext) -> list[Measurement]:
    """The measurements a scene switches on, in the order the worker calls them."""
    from shearstudy.dem.measurements import dissipation, profiles, series, snapshots, stress

    s = ctx.scene
    if s.box.kind == "lees-edwards":
        return _homogeneous(ctx)
    out: list[Measurement] = [series.Energy(ctx)]
    if s.measure.wall_forces or s.walls.dynamics == "eq8":
        out.append(series.WallForces(ctx))
    if s.measure.contacts:
        out.append(series.Contacts(ctx))
    out.append(profiles.XProfiles(ctx))
    if s.measure.snapshot_times or s.time.stop == "steady":
        out.append(snapshots.Snapshots(ctx))
    if s.measure.dissipation:
        out.append(dissipation.Dissipation(ctx))
    if s.measure.stress:
        out.append(stress.Stress(ctx))
        if s.measure.band:
            out.append(stress.StressBand(ctx))
    if s.measure.stress_pairs:
        from shearstudy.dem.measurements import stress_pairs

        out.append(stress_pairs.StressPairs(ctx))
    if s.measure.band:
        from shearstudy.dem.measurements import band

        out.append(band.BandFrame(ctx))
    return out


def _homogeneous(ctx: RunContext) -> list[Measurement]:
    """A Lees–Edwards box (no walls, no band frame): the energy, contacts, the profiles across the box (its
    uniformity), snapshots, the box's stress and shear power, and the contact losses on its sheared images."""
    from shearstudy.dem.measurements import homogeneous, profiles, series, snapshots

    s = ctx.scene
    out: list[Measurement] = [series.Energy(ctx)]
    if s.measure.contacts:
        out.append(series.Contacts(ctx))
    out.append(profiles.XProfiles(ctx))
    if s.measure.snapshot_times:
        out.append(snapshots.Snapshots(ctx))
    out.append(homogeneous.HomogeneousShear(ctx))
    if s.measure.dissipation:
        out.append(homogeneous.HomogeneousDissipation(ctx))
    return out
