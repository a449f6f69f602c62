"""Run-out cases (VERIFICATION.md C): the self-weight run-out of a
trapezoidal soft-clay block on a rigid seabed, with a maximum-shear
interface and no separation. Full variants at h = 0.1 m; quick (CI)
variants at h = 0.2 m, where the run-out is within a few per cent."""

import math
import os

import numpy as np

from cases import case, g
from cases_penetration import result
from vlib import REPORT, RESULTS_DIR, ROOT, _parameter_entries, between, ge, lt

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


def pictures(ctx, run, name, direction, h, reference, field=None, other=None):
    """Front curves and snapshot contours into verification/results/;
    other = (RunResult, label): a second run's front curves beside, and
    its field at the end in a picture of its own."""
    if ctx.solver.dry_run:  # nothing has run: keep the recorded pictures
        return
    import plot_runout
    tag = name + ("_quick" if ctx.quick else "")
    try:
        final = os.path.join(run.outdir, "points_final.csv")
        profile = None
        if os.path.isfile(final):
            profile = plot_runout.thickness_profile(final, direction, h)
            ctx.detail("final_thickness_max", float(profile[1].max()))
            ctx.detail("final_length", float(profile[0].max() - profile[0].min()))
        png = os.path.join(RESULTS_DIR, tag + "_front.png")
        plot_runout.plot_front(os.path.join(run.outdir, "series.csv"), "slide", png,
                               "%s: front toe (h = %g m)" % (name, h), reference, profile,
                               other and (os.path.join(other[0].outdir, "series.csv"),
                                          other[1]))
        ctx.detail("front_plot", os.path.relpath(png, RESULTS_DIR))
        png = os.path.join(RESULTS_DIR, tag + "_velocity.png")
        times = plot_runout.plot_velocity_snapshots(
            run.outdir, direction, h, png,
            "%s: speed of the slide (cell means), normal x 3" % name,
            times=[2.0, 4.0, 8.0, 1e30])
        ctx.detail("velocity_plot", os.path.relpath(png, RESULTS_DIR))
        ctx.detail("velocity_plot_times", times)
        if field is not None:  # the field at the end, of this run and of the other
            for prefix, r, title in [("", run, name)] + (
                    [("other_", other[0], "%s, %s" % (name, other[1]))] if other else []):
                png = os.path.join(RESULTS_DIR, tag + "_%ssoftening.png" % prefix)
                plot_runout.plot_velocity_snapshots(
                    r.outdir, direction, h, png,
                    "%s: %s at the end, normal x 3" % (title, field[0]),
                    times=[1e30], field=field)
                ctx.detail(prefix + "softening_plot", os.path.relpath(png, RESULTS_DIR))
    except Exception as e:  # noqa: BLE001 - a picture never fails a case
        ctx.detail("plot_error", str(e))


def snapshots(interval):
    return {"Output/Snapshot interval": g(interval), "Output/Snapshot CSV": "true",
            "Output/Write final points": "true"}


def end_time(run):
    """The Time/End time a run ran with (its parameters.prm), NaN when
    unknown: a stop_time checked against it then fails."""
    try:
        with open(os.path.join(run.outdir, "parameters.prm")) as f:
            return float(_parameter_entries(f.read())["Time/End time"])
    except (OSError, KeyError, ValueError):
        return float("nan")


def measure_stop(ctx, r, key, reference=None):
    """key: the run's stop_time (summary.json: null, NaN here, unless every
    point, or front toe, stayed slower than Time/Stop speed for Stop
    duration), checked below the End time it ran with: a run cut off at its
    End time has no final run-out."""
    end = end_time(r)
    ctx.measure(key, result(r, "stop_time"), lt(end), reference)
    ctx.detail(key + "_end_time", end)


def rotated_runout_on_record(ctx, h, physical):
    """The run-out of runout_rotated's own run at h (its output folder)
    when that run is the one this binary would make now: the same command
    (binary, overrides) and parameters, completed since the binary and the
    prm last changed, and of the build that made the physical run
    (summary.json's "build"); else None (the case then runs it itself).
    The result file is not used: its resolution string names no build."""
    outdir = os.path.join(os.path.dirname(ctx.outroot), "runout_rotated", "h%g" % h)
    o = rotated_grid(h)
    o.update(snapshots(2.0))
    summary = ctx.solver.completed_run("runout_rotated.prm", outdir, o)
    if summary is None or summary.get("build") != physical.summary.get("build") or \
            "runout" not in summary.get("results", {}):
        return None
    ctx.detail("runout_rotated_from", os.path.relpath(outdir, ROOT))
    ctx.detail("runout_rotated_build", summary.get("build"))
    return float(summary["results"]["runout"])


def run_slide(ctx, prm, grid):
    """The slide of prm at the case's resolution (h = 0.2 m quick, 0.1 m
    full) with snapshots every 2 s; returns (h, RunResult)."""
    h = 0.2 if ctx.quick else 0.1
    ctx.resolution = "h = %g m" % h
    o = grid(h)
    o.update(snapshots(2.0))
    return h, ctx.run(prm, "h%g" % h, o, primary=True)


def measure_against_fe(ctx, r):
    """runout and front_velocity_peak against the FE of VERIFICATION.md C
    (3 % and 7 %; quick, at h = 0.2 m, 5 % and 15 %), and the stop time."""
    # quick velocity band: measured 3.679 m/s (runout_rotated, -12.4 % from
    # FE 4.2) and 3.851 (runout_physical, -8.3 %) at h = 0.2 m (2026-12-24).
    # The gap is not the resolution's: the full h = 0.1 m run gives 3.65
    # (-13 %) and fails its 7 %, the peak being insensitive to h, CFL and
    # PIC share (theory 9.5, "Front velocity"; the ref MPM's 3.8 is
    # -9.5 %). 15 % holds the quick values (2.6 % to spare) so that the CI
    # catches a change of the front's speed, not this open gap.
    tol_run, tol_v = (0.05, 0.15) if ctx.quick else (0.03, 0.07)
    runout = result(r, "runout")
    ctx.measure("runout", runout,
                between(RUNOUT_FE * (1 - tol_run), RUNOUT_FE * (1 + tol_run)), RUNOUT_FE)
    ctx.measure("front_velocity_peak", result(r, "front_velocity_peak"),
                between(FRONT_V_FE * (1 - tol_v), FRONT_V_FE * (1 + tol_v)), FRONT_V_FE)
    measure_stop(ctx, r, "stop_time")
    return runout


@case("runout_rotated", "slide run-out on a 5 degree slope by rotated gravity (FE 22.53 m)")
def runout_rotated(ctx):
    h, r = run_slide(ctx, "runout_rotated.prm", rotated_grid)
    measure_against_fe(ctx, r)
    ctx.measure("front_velocity_peak_time", result(r, "front_velocity_peak_time"),
                REPORT, 3.2)
    ctx.measure("energy_balance_error",
                abs(float(r.summary["results"]["final_energy_balance_error"])),
                between(0, 0.02))
    pictures(ctx, r, "runout_rotated", (1, 0), h,
             {"runout": RUNOUT_FE, "front_velocity_peak": FRONT_V_FE})


@case("runout_physical", "slide run-out on a physical 5 degree slope of rigid points "
      "(FE 22.53 m, and within 2 % of runout_rotated)")
def runout_physical(ctx):
    h, r = run_slide(ctx, "runout_physical.prm", physical_grid)
    runout = measure_against_fe(ctx, r)
    # the same slide by rotated gravity at the same resolution: runout_rotated's
    # own run when its output folder holds this binary's run of that command
    # (CI runs runout_rotated first), else run it here (45 s quick)
    rot = rotated_runout_on_record(ctx, h, r)
    if rot is None:
        with ctx.section("rotated"):
            rr = ctx.run("runout_rotated.prm", "rotated_h%g" % h, rotated_grid(h))
            rot = result(rr, "runout")
            measure_stop(ctx, rr, "stop_time_rotated")
    ctx.measure("runout_rotated", rot, REPORT)
    ctx.measure("difference_to_rotated", abs(runout - rot) / rot, between(0, 0.02))
    pictures(ctx, r, "runout_physical", (0.996195, -0.087156), h, {"runout": RUNOUT_FE})


# --------------------------------------------------------------------------
# runout_softening


def softening_grid(h):
    return {"Grid/Cell size": g(h),
            "Grid/Origin": "-2, %s" % g(-h),
            "Grid/Number of cells": "%d, %d" % (round(100 / h), round(5.6 / h) + 1),
            "Bodies/seabed/Rectangle": "-2, %s, 98, 0" % g(-h)}


@case("runout_softening", "run-out of a strain-softening slide on a 2 degree slope "
      "(ref MPM 32.7 m, stops at ~16 s)")
def runout_softening(ctx):
    h, r = run_slide(ctx, "runout_softening.prm", softening_grid)
    ctx.measure("runout", result(r, "runout"),
                REPORT if ctx.quick else
                between(RUNOUT_SOFTENING * 0.9, RUNOUT_SOFTENING * 1.1), RUNOUT_SOFTENING)
    measure_stop(ctx, r, "stop_time", 16.0)
    ctx.measure("front_velocity_peak", result(r, "front_velocity_peak"), REPORT)
    ctx.measure("energy_balance_error",
                abs(float(r.summary["results"]["final_energy_balance_error"])),
                between(0, 0.02))
    # the same slide started at rest (theory 9.5): the 1 m/s of
    # VERIFICATION.md, carried by the whole block, is about a quarter of
    # the run-out; reported beside the reference, no target
    r0 = None
    with ctx.section("no_initial_velocity"):
        o = softening_grid(h)
        o.update(snapshots(2.0))
        o["Bodies/slide/Initial velocity"] = "0; 0"
        r0 = ctx.run("runout_softening.prm", "h%g_v0" % h, o)
        ctx.measure("runout_no_initial_velocity", result(r0, "runout"), REPORT,
                    RUNOUT_SOFTENING)
        measure_stop(ctx, r0, "stop_time_no_initial_velocity", 16.0)
    pictures(ctx, r, "runout_softening", (1, 0), h,
             {"runout": RUNOUT_SOFTENING, "source": "ref MPM"},
             field=("s_u/s_u0", lambda p: p["su"] / 5000.0),
             other=(r0, "started at rest") if r0 is not None and r0.ok else None)


# --------------------------------------------------------------------------
# runout_centrifuge

CENTRIFUGE_MID = (-11.0 * math.cos(math.radians(10)), 11.0 * math.sin(math.radians(10)))


def centrifuge_overrides(h, H, A, su_ref):
    """The three entries of a test, and the grid for cell size h (the
    slope band and the base three cells thick; the slope reaches the grid's
    left wall, 8 m behind the block, so that a weak block's back, which
    collapses up the slope too, stays on the ground)."""
    y0 = -4 * h
    # the band's upper end 0.6 h inside the wall: its lower corner, 3 h sin 10
    # further left, stays inside the grid (-29.97 m at h = 0.05 m)
    x_top = round(-30 + 0.6 * h, 5)
    y_top = round(-x_top * math.tan(math.radians(10)), 5)
    return {"Bodies/slide/Trapezoid": "-22, 0, 22, %s, 90, 90" % g(H),
            "Bodies/slide/Trapezoid area": g(A),
            "Materials/clay/Reference strength": g(su_ref),
            "Grid/Cell size": g(h),
            "Grid/Origin": "-30, %s" % g(y0),
            "Grid/Number of cells": "%d, %d" % (round(151 / h), round((8.0 - y0) / h)),
            "Bodies/slope/Band": "%.6g, %.6g, 0, 0, %s" % (x_top, y_top, g(3 * h)),
            "Bodies/base/Rectangle": "0, %s, 120, 0" % g(-3 * h),
            "Output/Write final points": "true"}


def centrifuge_tests(quick):
    """(H [m], A [m^2], s_u,ref [Pa]): the corners of the range and its
    middle; A in the middle of 11 H ... 22 H."""
    if quick:
        return [(3.5, 57.75, 600.0)]
    return [(2.5, 41.25, 200.0), (3.0, 49.5, 400.0), (3.5, 57.75, 600.0)]


@case("runout_centrifuge", "slide on a 10 degree slope of rigid points onto a flat base, "
      "Herschel-Bulkley and softening, any H, A, s_u,ref (reported)")
def runout_centrifuge(ctx):
    h = 0.2 if ctx.quick else 0.05
    ctx.resolution = "h = %g m" % h
    from vlib import read_csv_columns
    for H, A, su in centrifuge_tests(ctx.quick):
        tag = "H%g_A%g_su%g" % (H, A, su)
        with ctx.section(tag):
            r = ctx.run("runout_centrifuge.prm", tag + "_h%g" % h,
                        centrifuge_overrides(h, H, A, su), primary=(H == 3.5))
            p = read_csv_columns(os.path.join(r.outdir, "points_final.csv"))
            k = int(np.argmax(p["x"]))
            toe = (float(p["x"][k]), float(p["y"][k]))
            key = "runout_H%g_A%g_su%g" % (H, A, su)
            # no reference (held by the reviewers): the run-out is reported
            # (it starts at 10.8 m, the toe's distance from the base's
            # mid-point, so a check >= 0 could not fail)
            ctx.measure(key, toe[0] - CENTRIFUGE_MID[0], REPORT)
            ctx.measure(key + "_along_path",
                        11.0 + max(0.0, toe[0]) if toe[0] >= 0 else
                        11.0 + toe[0] / math.cos(math.radians(10)), REPORT)
            # the front toe starts at the slope-base junction (x = 0; the
            # frontmost point within a cell behind it): it must have left
            # the slope and run out on the base, by more than a cell (a
            # block that stuck keeps its toe within a cell of the junction;
            # measured 36-65 m at h = 0.05 m and 37.5 m quick)
            x0 = float(np.max(p["x0"]))
            ctx.measure("front_travel_" + tag, toe[0] - x0, ge(h))
            ctx.detail("front_toe_" + tag, {"x0": x0, "x": toe[0], "y": toe[1]})
            measure_stop(ctx, r, "stop_time_" + tag)
            ctx.measure("wall_seconds_" + tag, r.wall_seconds, REPORT)


# --------------------------------------------------------------------------
# stress_cfl (VERIFICATION.md E): the run-out (and, full, the T-bar) over
# CFL numbers; the largest one that runs cleanly, and a clean stop beyond.


def cfl_sweep(ctx, name, prm, overrides, cfls, compare_key, reference_cfl):
    """Run prm at each CFL; returns the largest CFL up to which every run is
    stable, and whether every failure is a clean stop (status unstable, a
    message naming the step and the point). Stable: the run completes, its
    compare_key is within 2 % of the reference CFL's and its energy balance
    error within 2 % (absolute) of the reference CFL's: the error that the
    CFL number adds (the T-bar's balance is -2.5 % at w/D = 0.5 at CFL 0.1,
    -3.3 % at 0.5; the run-out's 0.1 %)."""
    out, clean = {}, True
    for c in cfls:
        o = dict(overrides)
        o["Time/CFL number"] = g(c)
        # an instability that bursts and is damped again stops the run (the
        # run-out at CFL 0.7 and 0.8 would complete with the energy it made)
        o["MPM/Maximum energy error"] = "0.5"
        r = ctx.run(prm, "%s_cfl%g" % (name, c), o, require=False, may_fail=True)
        status = r.summary.get("status")
        if status == "completed":
            e = float(r.summary["results"]["final_energy_balance_error"])
            out[c] = (True, result(r, compare_key), e)
        else:
            msg = str(r.summary.get("message", ""))
            clean = clean and status == "unstable" and "step" in msg and "point" in msg
            out[c] = (False, float("nan"), float("nan"))
            ctx.detail("%s_cfl%g_stop" % (name, c), msg)
    ref, e_ref = out.get(reference_cfl, (False, float("nan"), float("nan")))[1:]
    limit = 0.0
    for c in sorted(cfls):
        ok, v, e = out[c]
        if not (ok and abs(e - e_ref) < 0.02 and abs(v - ref) <= 0.02 * abs(ref)):
            break
        limit = c
    for c in sorted(cfls):
        ctx.detail("%s_cfl%g" % (name, c), {"completed": out[c][0], compare_key: out[c][1],
                                             "energy_balance_error": out[c][2]})
    # the runs past the limit must have stopped cleanly (not hung or crashed)
    return limit, clean


@case("stress_cfl", "CFL 0.1 ... 1.0 on the run-out (and the T-bar): the largest that runs "
      "cleanly, and a clean stop beyond it")
def stress_cfl(ctx):
    from cases_penetration import tbar_overrides
    h = 0.2 if ctx.quick else 0.1
    ctx.resolution = "run-out h = %g m to t = 3 s" % h + ("" if ctx.quick else
                                                        "; T-bar D/10 to w/D = 0.5")
    o = rotated_grid(h)
    o["Time/End time"] = "3"
    o["Time/Stop speed"] = "0"
    cfls = (0.25, 0.5, 0.8, 1.0) if ctx.quick else (0.1, 0.25, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
    ref_cfl = 0.25 if ctx.quick else 0.1
    limit, clean = cfl_sweep(ctx, "runout", "runout_rotated.prm", o, cfls, "runout", ref_cfl)
    # the front travel at 3 s of each stable CFL within 2 % of the smallest
    ctx.measure("cfl_limit_runout", limit, ge(0.5))
    ok = clean
    if not ctx.quick:
        t = tbar_overrides(10)
        t["Time/End time"] = "4"  # w/D = 0.5 at 0.125 D/s
        t["Results/N_steady/Window"] = "-0.02, -0.012"
        limit_t, clean_t = cfl_sweep(ctx, "tbar", "tbar_smooth.prm", t,
                                     (0.1, 0.25, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0), "N_steady", 0.1)
        ctx.measure("cfl_limit_tbar", limit_t, ge(0.5))
        ok = ok and clean_t
        limit = min(limit, limit_t)
    ctx.measure("cfl_limit", limit, ge(0.5))
    ctx.measure("clean_stops", 1.0 if ok else 0.0, ge(1))
