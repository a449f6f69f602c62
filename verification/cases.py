"""Case definitions of the geompm verification suite (VERIFICATION.md).

Each case is one function ``case_fn(ctx)`` registered with ``@case(...)``.
It runs its scene(s) through ``ctx.run(prm, variant, overrides)`` (output
under verification/output/<case>/<variant>), computes the measured keys
and records them with ``ctx.measure(key, value, target, reference)``.
``ctx.quick`` selects the cheap CI variant. Wrap independent parts in
``with ctx.section(name):`` so that one failed solver run fails the case
without hiding the other parts.

A case may also define a sweep (``sweep=Sweep(resolutions, error_fn)``):
``resolutions(quick)`` lists (label, h, params) and ``error_fn(ctx, label,
params)`` runs one resolution and returns its error against the reference
(see ``Sweep`` for a computed reference and rows of both solvers).

To add a case: write a function below, decorate it, add its prm file.
"""

import glob
import math
import os

import numpy as np

from vlib import (REPORT, between, column, ge, loglog_slope, lt,
                  read_csv_columns, zero_crossings)

CASES = {}


class Sweep:
    """A resolution sweep. ``reference(ctx, quick)``, when given, runs first
    and returns (value, text): the value every row's error is measured
    against when there is no closed-form one (e.g. the finest FE run); it
    reaches ``error_fn`` as ``params["reference"]``. A row's params may name
    its ``"solver"`` ("MPM" or "FE"), so that one sweep holds the run
    time-error curves of both solvers."""

    def __init__(self, resolutions, error_fn, error_key, reference=None):
        self.resolutions = resolutions
        self.error_fn = error_fn
        self.error_key = error_key
        self.reference = reference


class ArchivedCheck:
    """What verification/report shows of one run kept in
    verification/archive/<case>/ (vlib --archive): the key of the full
    case it stands for, its value read from the run's summary.json (NaN
    when the case would not take it as a result), the reference and the
    full case's target; order places it in the case's table."""

    def __init__(self, order, key, value, reference, target):
        self.order = order
        self.key = key
        self.value = value
        self.reference = reference
        self.target = target


def case(name, description, sweep=None, quick_variant=True, archived=None):
    """Registers a case. quick_variant=False: the case has no CI variant of
    its own (--quick refuses it, --all --quick leaves it out).
    archived(run, summary) -> ArchivedCheck or None: how verification/report
    reads the finished runs of the case's full variant kept in
    verification/archive/<case>/, for a full case whose runs take more
    than one sitting (its result file is written only when all are done);
    a picture([(run, folder)], png) attribute of it, when there is one,
    draws those runs for the report."""
    def deco(fn):
        fn.case_name = name
        fn.description = description
        fn.sweep = sweep
        fn.quick_variant = quick_variant
        fn.archived = archived
        CASES[name] = fn
        return fn
    return deco


def g(x):
    """A number as text for a -s override."""
    return "%.17g" % x


def finite(a):
    a = np.asarray(a, float)
    return a[np.isfinite(a)]


# ==========================================================================
# bar_vibration

BAR_L = 25.0
BAR_E = 100.0
BAR_RHO = 1.0
BAR_V0 = 0.1
BAR_T = 4 * BAR_L / math.sqrt(BAR_E / BAR_RHO)  # = 10
BAR_OMEGA = 2 * math.pi / BAR_T


def bar_overrides(N, end_time=None, shape=None, fixed_dt=None,
                  final_points=False, series_interval=None):
    h = BAR_L / N
    o = {"Grid/Number of cells": "%d, 2" % (N + 4),
         "Grid/Cell size": g(h),
         "Bodies/bar/Rectangle": "0, 0, %s, %s" % (g(BAR_L), g(2 * h))}
    if end_time is not None:
        o["Time/End time"] = g(end_time)
    if shape is not None:
        o["MPM/Shape functions"] = shape
    if fixed_dt is not None:
        o["Time/Fixed time step"] = g(fixed_dt)
    if final_points:
        o["Output/Write final points"] = "true"
    if series_interval is not None:
        o["Output/Series interval"] = g(series_interval)
    return o


def bar_period(run):
    """Period from the zero crossings of the bar's centre-of-mass velocity
    (2 x mean spacing of consecutive crossings), and the energy drift."""
    s = run.series()
    t = column(s, "time")
    v = column(s, "bar_vel_x")
    # crossings are T/2 apart; closer ones are noise around one zero
    zc = zero_crossings(t, v, min_separation=0.1 * BAR_T / 2)
    if len(zc) < 2:
        raise ValueError("bar_vel_x has %d zero crossings (need 2)"
                         % len(zc))
    period = 2.0 * float(np.mean(np.diff(zc)))
    E = column(s, "kinetic_energy") + column(s, "elastic_energy")
    E = finite(E)
    drift = float(np.max(np.abs(E - E[0])) / E[0])
    return period, drift, zc


def bar_velocity_error(run):
    """Mass-weighted L2 error of vx at the final time against the exact
    v0 sin(pi x0 / 2L) cos(omega t), relative to the initial field."""
    p = run.final_points()
    x0 = column(p, "x0", "points_final.csv")
    vx = column(p, "vx", "points_final.csv")
    m = column(p, "mass", "points_final.csv")
    t = run.time
    if t is None:
        t = float(column(run.series(), "time")[-1])
    shape = BAR_V0 * np.sin(np.pi * x0 / (2 * BAR_L))
    vex = shape * math.cos(BAR_OMEGA * float(t))
    err = math.sqrt(np.sum(m * (vx - vex) ** 2)) / \
        math.sqrt(np.sum(m * shape ** 2))
    return err, float(t)


def bar_period_run(ctx, N, end_time, variant):
    r = ctx.run("bar_vibration.prm", variant,
                bar_overrides(N, end_time=end_time, series_interval=0.01))
    return r, bar_period(r)


def bar_sweep_resolutions(quick):
    Ns = [10, 20, 40] if quick else [10, 20, 40, 80]
    end = 20.0 if quick else 30.0
    return [("N=%d" % N, BAR_L / N, {"N": N, "end": end}) for N in Ns]


def bar_sweep_error(ctx, label, prm):
    r, (period, drift, zc) = bar_period_run(
        ctx, prm["N"], prm["end"], "sweep_N%d" % prm["N"])
    return abs(period - BAR_T) / BAR_T, r


@case("bar_vibration",
      "fixed-free elastic bar: period, energy drift, velocity error and "
      "convergence order",
      sweep=Sweep(bar_sweep_resolutions, bar_sweep_error, "period_error"))
def bar_vibration(ctx):
    quick = ctx.quick
    N_period = 20 if quick else 50
    end = 20.0 if quick else 30.0
    meshes = [10, 20, 40] if quick else [10, 20, 40, 80]
    N_l2 = 50
    dt = 1e-3
    ctx.resolution = ("N=%d along L (h=%g), %g periods; L2 meshes N=%s "
                      "and %d, dt=%g" % (N_period, BAR_L / N_period,
                                         end / BAR_T, meshes, N_l2, dt))
    # quick (N = 20, 2 periods): measured 0.0011 (2026-12-16); the sweep's
    # N = 10 gives 0.0041. 0.02 is ~20x the measured value: it only catches
    # a gross error (T ~ sqrt(rho/E): a 2 % error in the wave speed, 4 % in
    # E/rho, e.g. a wrong modulus or mass), not the resolution's; the full
    # 0.005 is the target of VERIFICATION.md A
    ctx.expect("period_error", lt(0.02 if quick else 0.005), 0.0)
    # full: < 0.01 over 3 periods at N = 50. The energy oscillates with an
    # amplitude that shrinks with h (about 0.022 at N = 20), so the coarse
    # quick variant uses < 0.03.
    ctx.expect("energy_drift", lt(0.03 if quick else 0.01), 0.0)
    ctx.expect("velocity_L2_error", REPORT, 0.0)
    ctx.expect("convergence_order", ge(1.5))
    ctx.expect("convergence_order_linear", REPORT)
    ctx.reference["period"] = BAR_T

    with ctx.section("period"):
        r, (period, drift, zc) = bar_period_run(ctx, N_period, end,
                                                "period_N%d" % N_period)
        ctx.primary = r
        ctx.measure("period", period, REPORT, BAR_T)
        ctx.measure("period_error", abs(period - BAR_T) / BAR_T)
        ctx.measure("energy_drift", drift)
        ctx.detail("zero_crossings", list(zc))

    for shape, key in (("GIMP", "convergence_order"),
                       ("linear", "convergence_order_linear")):
        hs, errs, table = [], [], {}
        Ns = meshes + ([N_l2] if shape == "GIMP" else [])
        for N in Ns:
            with ctx.section("L2 %s N=%d" % (shape, N)):
                r = ctx.run("bar_vibration.prm",
                            "l2_%s_N%d" % (shape.lower(), N),
                            bar_overrides(N, end_time=BAR_T / 2, shape=shape,
                                          fixed_dt=dt, final_points=True),
                            require=True)
                err, t = bar_velocity_error(r)
                table["N=%d" % N] = {"h": BAR_L / N, "error": err,
                                     "time": t,
                                     "wall_seconds": r.wall_seconds}
                if N in meshes:
                    hs.append(BAR_L / N)
                    errs.append(err)
                if N == N_l2 and shape == "GIMP":
                    ctx.measure("velocity_L2_error", err)
        ctx.detail("velocity_L2_errors_" + shape, table)
        if len(hs) >= 2:
            ctx.measure(key, loglog_slope(hs, errs))
        if len(hs) < len(meshes):
            ctx.error("%s: only %d of %d meshes usable for the order"
                      % (key, len(hs), len(meshes)))


# ==========================================================================
# stress_long (VERIFICATION.md E): bar_vibration's bar for 200 periods

LONG_PERIODS = 200
LONG_WINDOW = 20      # periods at the start and at the end compared
LONG_SERIES = 0.1     # s between series rows: T/100


def long_energy(run):
    """From the series of a long bar run: energy_drift = max |E - E0|/E0
    over the run (E = kinetic + elastic; NaN when a row is not finite),
    energy_growth = max (E - E0)/E0 over the last LONG_WINDOW periods minus
    that over the first (the upper envelope of E: it rises only if the
    energy grows), the least-squares trend of (E - E0)/E0 per period, the
    drift in each window and the time reached."""
    s = run.series()
    t = column(s, "time")
    E = column(s, "kinetic_energy") + column(s, "elastic_energy")
    rel = (E - E[0]) / E[0]
    ok = bool(np.all(np.isfinite(rel)))
    first = t <= LONG_WINDOW * BAR_T
    last = t >= t[-1] - LONG_WINDOW * BAR_T
    nan = float("nan")
    return {"energy_drift": float(np.max(np.abs(rel))) if ok else nan,
            "energy_growth": float(np.max(rel[last]) - np.max(rel[first])) if ok else nan,
            "energy_trend_per_period": float(np.polyfit(t / BAR_T, rel, 1)[0]) if ok else nan,
            "energy_drift_first": float(np.max(np.abs(rel[first]))) if ok else nan,
            "energy_drift_last": float(np.max(np.abs(rel[last]))) if ok else nan,
            "time": float(t[-1])}


@case("stress_long", "bar_vibration's fixed-free bar for 200 periods: energy bounded, "
      "no growth")
def stress_long(ctx):
    # quick N = 20, full N = 50 (bar_vibration's meshes), both the 200
    # periods of VERIFICATION.md (2000 s; quick 0.5 s, full 2.1 s on one
    # core)
    N = 20 if ctx.quick else 50
    end = LONG_PERIODS * BAR_T
    ctx.resolution = ("N=%d along L (h=%g), %d periods (t = %g s), CFL 0.5, series every "
                      "%g s" % (N, BAR_L / N, LONG_PERIODS, end, LONG_SERIES))
    # Measured (2026-12-24, 4c82c44): E falls steadily, about linearly in
    # time (trend -2.2e-4 E0 per period at N = 50, -7.7e-4 at N = 20: the
    # grid transfer's dissipation, shrinking with h), under bar_vibration's
    # oscillation of ~1 % (N = 50) and ~2 % (N = 20); so the drift is the
    # loss at the end: 0.0516 (full) and 0.171 (quick). The bounds are
    # those plus ~15 % (0.06, 0.2): the values are deterministic (no
    # round-off at this level), so the bounds fail a loss ~15 % faster
    # than today's, or a growth of that size.
    ctx.expect("energy_drift", lt(0.2 if ctx.quick else 0.06), 0.0)
    # no growth: the upper envelope of (E - E0)/E0 over the last 20 periods
    # must not rise above that over the first 20 by more than 0.1 % of E0
    # (measured: -0.039 full, -0.144 quick, the loss; a scheme that kept
    # E exactly would give 0 +- round-off; 0.1 % over 180 periods is
    # 6e-6 E0 per period, 1/40 of the full variant's loss rate).
    # (max |E - E0| in the last window against the first cannot be the
    # check: the steady loss makes it 4x larger at the end.)
    ctx.expect("energy_growth", lt(0.001), 0.0)
    ctx.expect("periods_run", ge(LONG_PERIODS - 1e-6), LONG_PERIODS)
    with ctx.section("run"):
        r = ctx.run("bar_vibration.prm", "N%d" % N,
                    bar_overrides(N, end_time=end, series_interval=LONG_SERIES),
                    primary=True)
        m = long_energy(r)
        ctx.measure("energy_drift", m["energy_drift"])
        ctx.measure("energy_growth", m["energy_growth"])
        ctx.measure("periods_run", m["time"] / BAR_T)
        ctx.measure("energy_trend_per_period", m["energy_trend_per_period"], REPORT, 0.0)
        ctx.measure("energy_drift_first_%d_periods" % LONG_WINDOW, m["energy_drift_first"],
                    REPORT)
        ctx.measure("energy_drift_last_%d_periods" % LONG_WINDOW, m["energy_drift_last"],
                    REPORT)
        period, _, zc = bar_period(r)
        ctx.measure("period", period, REPORT, BAR_T)
        # the solver's own balance (summary.json), reported: -0.043 at N = 50
        # after 200 periods, the bar's real loss (0.0028 J, 4.5 % of E0)
        # that no column explains (the time integration). Until the walls'
        # loss was booked exactly (2026-12-24, theory 6) it was -0.35: the
        # fixed end booked -0.019 J (-30 % of E0) as boundary_dissipation
        res = r.summary.get("results", {})
        ctx.measure("energy_balance_error",
                    float(res.get("final_energy_balance_error", float("nan"))), REPORT)
        ctx.detail("final_boundary_dissipation", res.get("final_boundary_dissipation"))
        ctx.detail("final_transfer_dissipation", res.get("final_transfer_dissipation"))
        ctx.detail("zero_crossings", len(zc))


# ==========================================================================
# two_disks

DISK_RHO = 1000.0
DISK_R = 0.2
DISK_V0 = 0.1  # each component
DISK_E0 = 2 * DISK_RHO * math.pi * DISK_R ** 2 * DISK_V0 ** 2  # 2.513 = sum of 1/2 m |v|^2


def two_disks_metrics(run):
    s = run.series()
    E = column(s, "kinetic_energy") + column(s, "elastic_energy")
    mass = column(s, "mass")
    p = np.hypot(column(s, "momentum_x"), column(s, "momentum_y"))
    ok = np.isfinite(E)
    # a non-finite energy row (a run gone wrong) is no gain: NaN fails
    gain = float(np.max((E - E[0]) / E[0])) if ok.all() else float("nan")
    E = E[ok]
    loss = (E[0] - E[-1]) / E[0]
    mom = float(np.nanmax(p / (mass * DISK_V0 * math.sqrt(2))))
    return {"energy_loss": float(loss), "momentum_error": mom,
            "energy_gain": gain,
            "energy_dip": float(np.max((E[0] - E) / E[0])),
            "E0_seeded": float(E[0]), "E_end": float(E[-1]),
            "E0_from_mass": float(0.5 * mass[0] * 2 * DISK_V0 ** 2),
            "mass_loss": float((mass[0] - mass[-1]) / mass[0]),
            "n_points_start": float(column(s, "n_points")[0]),
            "n_points_end": float(column(s, "n_points")[-1])}


def two_disks_sweep_resolutions(quick):
    return [("%dx%d" % (n, n), 1.0 / n, {"n": n}) for n in (10, 20, 40)]


def two_disks_sweep_error(ctx, label, prm):
    n = prm["n"]
    r = ctx.run("two_disks.prm", "sweep_%dx%d" % (n, n),
                {"Grid/Number of cells": "%d, %d" % (n, n),
                 "Grid/Cell size": g(1.0 / n)})
    return two_disks_metrics(r)["energy_loss"], r


@case("two_disks", "two colliding elastic disks: energy and momentum",
      sweep=Sweep(two_disks_sweep_resolutions, two_disks_sweep_error,
                  "energy_loss"))
def two_disks(ctx):
    ctx.resolution = "20x20 cells (h=0.05), ppc 2, t=4"
    ctx.expect("energy_loss", lt(0.05), 0.0)
    # energy_loss alone passes any gain. energy_gain: the largest excess of
    # E = kinetic + elastic over E0 at any series row (every ~0.02 s).
    # Measured (2026-12-24, MUSL, GIMP): +0.22 % at 20x20 (t = 1.42 s, as
    # the disks' supports first share nodes), +0.20 % at 40x40, +1.8 % at
    # 10x10 (USL at 20x20: +0.10 %). An elastic collision cannot gain
    # energy; 0.5 %, a little over twice the measured excess, leaves room
    # for round-off and small changes of the scheme, not for a growth.
    ctx.expect("energy_gain", lt(0.005), 0.0)
    ctx.expect("momentum_error", lt(1e-10), 0.0)
    with ctx.section("run"):
        r = ctx.run("two_disks.prm", None, {}, primary=True)
        m = two_disks_metrics(r)
        ctx.measure("energy_loss", m["energy_loss"])
        ctx.measure("energy_gain", m["energy_gain"])
        ctx.measure("momentum_error", m["momentum_error"])
        # E dips by about 8 % while the disks are in contact (t ~ 2 s) and
        # comes back: reported
        ctx.measure("energy_dip", m["energy_dip"], REPORT)
        ctx.measure("E0_analytic", DISK_E0, REPORT, DISK_E0)
        ctx.measure("E0_seeded", m["E0_seeded"], REPORT, DISK_E0)
        ctx.measure("E_end", m["E_end"], REPORT)
        for k in ("E0_from_mass", "mass_loss", "n_points_start",
                  "n_points_end"):
            ctx.detail(k, m[k])
    # The scene uses MUSL (prm/two_disks.prm). Plain USL is run beside it and
    # reported, not judged: it loses about 9 % at 20x20 (doc/theory.md).
    with ctx.section("usl"):
        r = ctx.run("two_disks.prm", "usl", {"MPM/Update scheme": "USL"})
        ctx.measure("energy_loss_USL", two_disks_metrics(r)["energy_loss"], REPORT)


# ==========================================================================
# objectivity

TRANS_SYY = -1000.0
ROT_E = 1e4
ROT_NU = 0.3
ROT_G = ROT_E / (2 * (1 + ROT_NU))
ROT_OMEGA = 1.0


def translation_drift(run):
    p = run.final_points()
    f = "points_final.csv"
    d = np.max(np.vstack([np.abs(column(p, "sxx", f) - 0.0),
                          np.abs(column(p, "syy", f) - TRANS_SYY),
                          np.abs(column(p, "sxy", f)),
                          np.abs(column(p, "szz", f))]), axis=0)
    return float(np.max(d)) / abs(TRANS_SYY), len(d)


def rotation_spurious(run):
    p = run.final_points()
    f = "points_final.csv"
    sxx, syy = column(p, "sxx", f), column(p, "syy", f)
    szz, sxy = column(p, "szz", f), column(p, "sxy", f)
    pm = (sxx + syy + szz) / 3
    J2 = 0.5 * ((sxx - pm) ** 2 + (syy - pm) ** 2 + (szz - pm) ** 2) + \
        sxy ** 2
    return float(np.max(np.sqrt(J2))) / ROT_G


def point_angles(table, what):
    """The mass-weighted circular mean of the angle [rad, in (-pi, pi]]
    that turns each point's initial position (x0, y0) into its position
    (x, y), both about the body's centre of mass at the time, and the
    largest deviation of a point's angle from it (0 for a rigid turn)."""
    m = column(table, "mass", what)
    x0, y0 = column(table, "x0", what), column(table, "y0", what)
    x, y = column(table, "x", what), column(table, "y", what)
    ax, ay = x0 - np.sum(m * x0) / np.sum(m), y0 - np.sum(m * y0) / np.sum(m)
    bx, by = x - np.sum(m * x) / np.sum(m), y - np.sum(m * y) / np.sum(m)
    a = np.arctan2(ax * by - ay * bx, ax * bx + ay * by)
    mean = float(np.angle(np.sum(m * np.exp(1j * a))))
    spread = float(np.max(np.abs(np.angle(np.exp(1j * (a - mean))))))
    return mean, spread


def rotation_angle(run):
    """The angle the disk turned through [rad], from the points' motion:
    the angle of each snapshot (points_NNNNN.csv, every ROT_SNAPSHOT s)
    and of points_final.csv, unwrapped (a snapshot turns it by less than
    pi, so a whole revolution counts as 2 pi, not 0); and the largest
    spread of the points' angles about it."""
    files = sorted(glob.glob(os.path.join(run.outdir, "points_[0-9]*.csv")))
    angles, spread = [0.0], 0.0
    for f in files + [os.path.join(run.outdir, "points_final.csv")]:
        t = read_csv_columns(f)
        a, sp = point_angles(t, os.path.basename(f))
        angles.append(a)
        spread = max(spread, sp)
    if len(files) < 2:
        raise ValueError("%d snapshots of the rotating disk (need 2)" % len(files))
    return float(np.unwrap(angles)[-1]), spread


ROT_SNAPSHOT = math.pi / 4   # 1/8 revolution at omega = 1


def rotation_sweep_resolutions(quick):
    end = math.pi if quick else 2 * math.pi
    return [("%dx%d" % (n, n), 1.0 / n, {"n": n, "end": end})
            for n in (20, 40, 80)]


def rotation_sweep_error(ctx, label, prm):
    n = prm["n"]
    r = ctx.run("objectivity_rotation.prm", "sweep_rotation_%dx%d" % (n, n),
                {"Grid/Number of cells": "%d, %d" % (n, n),
                 "Grid/Cell size": g(1.0 / n),
                 "Time/End time": g(prm["end"])})
    return rotation_spurious(r), r


@case("objectivity",
      "pre-stressed translating block and elastic disk in rigid rotation",
      sweep=Sweep(rotation_sweep_resolutions, rotation_sweep_error,
                  "spurious_stress"))
def objectivity(ctx):
    end = math.pi if ctx.quick else 2 * math.pi
    ctx.resolution = ("translation 60x4 cells h=0.1, 400 steps of 1e-4; "
                      "rotation 40x40 cells h=0.025, %g revolution"
                      % (end / (2 * math.pi)))
    ctx.expect("stress_drift", lt(1e-6), 0.0)
    ctx.expect("spurious_stress", lt(1e-3), 0.0)
    # the stress checks mean something only if the block did translate and
    # the disk did turn: 400 steps of 1e-4 s at 100 m/s is 4.0 m (a rigid
    # translation, measured 4.0 to all digits), within 1 %
    distance = 100.0 * 1e-4 * 400
    ctx.expect("translation_distance",
               between(0.99 * distance, 1.01 * distance), distance)
    # rotation_angle: the turn of the disk's points (rotation_angle),
    # against omega t. The grid transfer loses angular momentum, so the disk
    # lags: measured (2026-12-24) -1.34 % after half a revolution (3.0995
    # against pi, quick; its points' angular speed 0.98 at the end) and
    # -2.0 % after one (6.1547 against 2 pi, full), the points turning as
    # one (their angles within 2.5e-4 rad of the mean); 5 % holds both and
    # fails a disk that did not turn or turned a revolution more or less
    ctx.expect("rotation_angle", between(0.95 * ROT_OMEGA * end, 1.05 * ROT_OMEGA * end),
               ROT_OMEGA * end)
    with ctx.section("translation"):
        r = ctx.run("objectivity_translation.prm", "translation", {},
                    primary=True)
        drift, n = translation_drift(r)
        ctx.measure("stress_drift", drift)
        ctx.detail("translation_points_final", n)
        ctx.measure("translation_distance",
                    float(column(r.series(), "block_disp_x")[-1]))
    with ctx.section("rotation"):
        r = ctx.run("objectivity_rotation.prm", "rotation",
                    {"Time/End time": g(end),
                     "Output/Snapshot interval": g(ROT_SNAPSHOT),
                     "Output/Snapshot CSV": "true"})
        ctx.measure("spurious_stress", rotation_spurious(r))
        angle, spread = rotation_angle(r)
        ctx.measure("rotation_angle", angle)
        ctx.detail("rotation_angle_spread", spread)
        t = r.time
        if t is None:
            t = float(column(r.series(), "time")[-1])
        ctx.detail("omega_t", ROT_OMEGA * float(t))


# ==========================================================================
# geostatic

GEO_GAMMA = 6000.0
GEO_K0 = 0.6
GEO_SURFACE = 10.0
GEO_WIDTH = 1.0
GEO_HEIGHT = 11.0  # grid height


def geostatic_overrides(h):
    return {"Grid/Number of cells": "%d, %d" % (round(GEO_WIDTH / h),
                                               round(GEO_HEIGHT / h)),
            "Grid/Cell size": g(h)}


def geostatic_error(run, h):
    p = run.final_points()
    f = "points_final.csv"
    y0, y = column(p, "y0", f), column(p, "y", f)
    sxx, syy = column(p, "sxx", f), column(p, "syy", f)
    sel = y0 < GEO_SURFACE - h
    if not np.any(sel):
        raise ValueError("no points below the top cell")
    sv = -GEO_GAMMA * (GEO_SURFACE - y[sel])
    sh = GEO_K0 * sv
    e = np.maximum(np.abs(syy[sel] - sv) / np.abs(sv),
                   np.abs(sxx[sel] - sh) / np.abs(sh))
    i = int(np.argmax(e))
    worst = {"y0": float(y0[sel][i]), "y": float(y[sel][i]),
             "sxx": float(sxx[sel][i]), "syy": float(syy[sel][i]),
             "sv": float(sv[i]), "sh": float(sh[i])}
    settlement = float(np.max(y0 - y))
    return float(e[i]), worst, settlement, int(sel.sum())


def geostatic_sweep_resolutions(quick):
    return [("h=%g" % h, h, {"h": h}) for h in (0.5, 0.25, 0.125)]


def geostatic_sweep_error(ctx, label, prm):
    h = prm["h"]
    r = ctx.run("geostatic.prm", "sweep_h%g" % h, geostatic_overrides(h))
    return geostatic_error(r, h)[0], r


@case("geostatic", "geostatic soil column under gravity, 2000 steps",
      sweep=Sweep(geostatic_sweep_resolutions, geostatic_sweep_error,
                  "stress_error"))
def geostatic(ctx):
    h = 0.25
    ctx.resolution = "h=0.25 (4x44 cells), 2000 steps"
    ctx.expect("stress_error", lt(0.01), 0.0)
    with ctx.section("run"):
        r = ctx.run("geostatic.prm", None, geostatic_overrides(h),
                    primary=True)
        err, worst, settlement, n = geostatic_error(r, h)
        ctx.measure("stress_error", err)
        ctx.measure("max_settlement", settlement, REPORT)
        ctx.detail("worst_point", worst)
        ctx.detail("points_checked", n)

import cases_penetration  # noqa: E402,F401  (registers the penetration cases)
import cases_strength  # noqa: E402,F401  (registers the strength-law cases)
import cases_runout  # noqa: E402,F401  (registers the run-out cases)
import cases_impact  # noqa: E402,F401  (registers the impact cases)
