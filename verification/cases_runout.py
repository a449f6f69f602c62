"""Run-out cases (VERIFICATION.md C): the self-weight run-out of a
trapezoidal soft-clay block on a rigid seabed, with a maximum-shear
interface and no separation. Full variants at h = 0.1 m; quick (CI)
variants at h = 0.2 m, where the run-out is within a few per cent."""

import json
import os

from cases import case, g
from cases_penetration import result
from vlib import REPORT, RESULTS_DIR, between

RUNOUT_FE = 22.53        # m (FE, VERIFICATION.md C)
FRONT_V_FE = 4.2         # m/s, at ~3.2 s
RUNOUT_SOFTENING = 32.7  # m (ref MPM)


def rotated_grid(h):
    """runout_rotated overrides for cell size h: x in [-2, 80], y in
    [-h, 5.6] (the seabed is one cell of rigid points)."""
    return {"Grid/Cell size": g(h),
            "Grid/Origin": "-2, %s" % g(-h),
            "Grid/Number of cells": "%d, %d" % (round(82 / h), round(5.6 / h) + 1),
            "Bodies/seabed/Rectangle": "-2, %s, 80, 0" % g(-h)}


def physical_grid(h):
    """runout_physical overrides for cell size h (the band is three cells)."""
    return {"Grid/Cell size": g(h),
            "Grid/Number of cells": "%d, %d" % (round(82.5 / h), round(13.6 / h)),
            "Bodies/seabed/Band": "-1.99239, 0.17431, 79.69558, -6.97246, %s" % g(3 * h)}


def pictures(ctx, run, name, direction, h, reference, field=None):
    """Front curves and snapshot contours into verification/results/."""
    import plot_runout
    tag = name + ("_quick" if ctx.quick else "")
    try:
        png = os.path.join(RESULTS_DIR, tag + "_front.png")
        plot_runout.plot_front(os.path.join(run.outdir, "series.csv"), "slide", png,
                               "%s: front toe (h = %g m)" % (name, h), reference)
        ctx.detail("front_plot", os.path.relpath(png, RESULTS_DIR))
        png = os.path.join(RESULTS_DIR, tag + "_velocity.png")
        times = plot_runout.plot_velocity_snapshots(
            run.outdir, direction, h, png,
            "%s: speed of the slide (cell means), normal x 3" % name,
            times=[2.0, 4.0, 8.0, 1e30])
        ctx.detail("velocity_plot", os.path.relpath(png, RESULTS_DIR))
        ctx.detail("velocity_plot_times", times)
        if field is not None:
            png = os.path.join(RESULTS_DIR, tag + "_softening.png")
            plot_runout.plot_velocity_snapshots(
                run.outdir, direction, h, png,
                "%s: %s at the end, normal x 3" % (name, field[0]),
                times=[1e30], field=field)
            ctx.detail("softening_plot", os.path.relpath(png, RESULTS_DIR))
        final = os.path.join(run.outdir, "points_final.csv")
        if os.path.isfile(final):
            s, t = plot_runout.thickness_profile(final, direction, h)
            ctx.detail("final_thickness_max", float(t.max()))
            ctx.detail("final_length", float(s.max() - s.min()))
    except Exception as e:  # noqa: BLE001 - a picture never fails a case
        ctx.detail("plot_error", str(e))


def snapshots(interval):
    return {"Output/Snapshot interval": g(interval), "Output/Snapshot CSV": "true",
            "Output/Write final points": "true"}


def rotated_runout_on_record(ctx, h):
    path = os.path.join(RESULTS_DIR, "runout_rotated%s.json" % ("_quick" if ctx.quick else ""))
    try:
        with open(path) as f:
            rec = json.load(f)
    except (OSError, ValueError):
        return None
    if rec.get("resolution") != "h = %g m" % h or "runout" not in rec.get("measured", {}):
        return None
    ctx.detail("runout_rotated_from", os.path.basename(path))
    return float(rec["measured"]["runout"])


@case("runout_rotated", "slide run-out on a 5 degree slope by rotated gravity (FE 22.53 m)")
def runout_rotated(ctx):
    h = 0.2 if ctx.quick else 0.1
    ctx.resolution = "h = %g m" % h
    o = rotated_grid(h)
    o.update(snapshots(2.0))
    r = ctx.run("runout_rotated.prm", "h%g" % h, o, primary=True)
    tol_run, tol_v = (0.05, 0.15) if ctx.quick else (0.03, 0.07)
    ctx.measure("runout", result(r, "runout"),
                between(RUNOUT_FE * (1 - tol_run), RUNOUT_FE * (1 + tol_run)), RUNOUT_FE)
    ctx.measure("front_velocity_peak", result(r, "front_velocity_peak"),
                between(FRONT_V_FE * (1 - tol_v), FRONT_V_FE * (1 + tol_v)), FRONT_V_FE)
    ctx.measure("front_velocity_peak_time", result(r, "front_velocity_peak_time"),
                REPORT, 3.2)
    ctx.measure("stop_time", result(r, "stop_time"), REPORT)
    ctx.measure("energy_balance_error",
                abs(float(r.summary["results"]["final_energy_balance_error"])),
                between(0, 0.02))
    pictures(ctx, r, "runout_rotated", (1, 0), h,
             {"runout": RUNOUT_FE, "front_velocity_peak": FRONT_V_FE})


@case("runout_physical", "slide run-out on a physical 5 degree slope of rigid points "
      "(FE 22.53 m, and within 2 % of runout_rotated)")
def runout_physical(ctx):
    h = 0.2 if ctx.quick else 0.1
    ctx.resolution = "h = %g m" % h
    o = physical_grid(h)
    o.update(snapshots(2.0))
    r = ctx.run("runout_physical.prm", "h%g" % h, o, primary=True)
    tol_run, tol_v = (0.05, 0.15) if ctx.quick else (0.03, 0.07)
    runout = result(r, "runout")
    ctx.measure("runout", runout,
                between(RUNOUT_FE * (1 - tol_run), RUNOUT_FE * (1 + tol_run)), RUNOUT_FE)
    ctx.measure("front_velocity_peak", result(r, "front_velocity_peak"),
                between(FRONT_V_FE * (1 - tol_v), FRONT_V_FE * (1 + tol_v)), FRONT_V_FE)
    ctx.measure("stop_time", result(r, "stop_time"), REPORT)
    # the same slide by rotated gravity at the same resolution: from the
    # runout_rotated result file when it holds that run, else run it here
    rot = rotated_runout_on_record(ctx, h)
    if rot is None:
        with ctx.section("rotated"):
            rr = ctx.run("runout_rotated.prm", "rotated_h%g" % h, rotated_grid(h))
            rot = result(rr, "runout")
    ctx.measure("runout_rotated", rot, REPORT)
    ctx.measure("difference_to_rotated", abs(runout - rot) / rot, between(0, 0.02))
    pictures(ctx, r, "runout_physical", (0.996195, -0.087156), h, {"runout": RUNOUT_FE})
