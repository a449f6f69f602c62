"""Strength-law cases (VERIFICATION.md B): the T-bar in rate-dependent clay
(tbar_rate) and in strain-softening clay (tbar_softening). Full variants at
the resolutions VERIFICATION.md names (h = D/40 and D/80); quick (CI)
variants at h = D/10 check that each effect is there and of the right
size, with tolerances that reflect that resolution."""

import functools
import os
import re

from cases import ArchivedCheck, Sweep, case, g
from cases_penetration import TBAR_D, result, tbar_fe_details, tbar_fe_overrides
from vlib import REPORT, RESULTS_DIR, between, lt

NAN = float("nan")

RATE_FE = {"0": 9.95, "005": 12.44, "010": 14.70, "015": 16.97, "020": 19.24}
RATE_MU = {"0": "0", "005": "0.05", "010": "0.10", "015": "0.15", "020": "0.20"}
RATE_REF_MPM = {"0": 10.30, "005": 12.81, "010": 15.31, "015": 17.65, "020": 20.12}
SOFT_FE = {"inf": 9.95, "50": 8.99, "25": 8.21, "15": 7.17, "10": 6.37}
SOFT_TOLERANCE = 0.04  # tbar_softening's full case: within 4 % of the FE (issue 4)


def softening_key(xi95):
    """The measured key of a softening T-bar run (VERIFICATION.md B):
    N_xinf for no softening (xi95 = inf), N_xi50 ... N_xi10 otherwise."""
    return "N_xinf" if xi95 == "inf" else "N_xi" + xi95


def tbar_grid(n, depth_d):
    """Grid overrides for h = D/n, soil 5D wide and depth_d D deep."""
    return {"Grid/Number of cells": "%d, %d" % (5 * n, depth_d * n + max(2, n // 5)),
            "Grid/Cell size": g(TBAR_D / n)}


def graded_soil(width, top, deepest_centre, stress):
    """Overrides that seed the T-bar's soil rectangle [0, width] x [0, top]
    (half model, the bar on x = 0) as two bodies of the same clay, so one
    continuum: 2 x 2 points per cell where the soil flows (x <= 2D, from 2D
    below the bar's deepest centre up to the surface) and in a strip of
    D/10 under the surface (the face that carries the surcharge), 1 point
    per cell in the elastic far field. About half the points of the uniform
    2 x 2 seeding, with N within 0.15 % of it at D/10 and D/20 (theory 9.4).
    The edges lie on cell edges at h = D/10 ... D/80."""
    x1, y0, ys = 2 * TBAR_D, deepest_centre - 2 * TBAR_D, top - TBAR_D / 10
    fine = [(0, y0), (x1, y0), (x1, ys), (width, ys), (width, top), (0, top)]
    far = [(0, 0), (width, 0), (width, ys), (x1, ys), (x1, y0), (0, y0)]
    vertices = lambda pts: "; ".join("%.9g, %.9g" % p for p in pts)
    return {"Bodies/Names": "soil, farfield, tbar",
            "Bodies/soil/Shape": "polygon", "Bodies/soil/Vertices": vertices(fine),
            "Bodies/farfield/Material": "clay", "Bodies/farfield/Shape": "polygon",
            "Bodies/farfield/Vertices": vertices(far),
            "Bodies/farfield/Points per cell": "1",
            "Bodies/farfield/Initial stress": stress}


def fe_target(ctx, fe, tolerance, reference_law):
    """Full: within the tolerance of FE. Quick (h = D/10): the reference
    law (no rate effect, no softening) within 8 % of FE (the reference MPM
    is ~7 % off at D/10); the others reported, their effect checked by a
    ratio in the case."""
    if not ctx.quick:
        return between(fe * (1 - tolerance), fe * (1 + tolerance))
    return between(fe * 0.92, fe * 1.08) if reference_law else REPORT


def rate_sweep_resolutions(quick):
    return [("D/%d" % n, TBAR_D / n, {"n": n}) for n in ((10, 20) if quick else (10, 20, 40))]


def rate_sweep_error(ctx, label, prm):
    """Error of N at mu = 0.2 against FE 19.24 at h = D/n."""
    n = prm["n"]
    o = tbar_grid(n, 7)
    o["Materials/clay/Rate parameter mu"] = "0.20"
    r = ctx.run("tbar_rate.prm", "sweep_mu020_D%d" % n, o)
    return abs(steady_n(r) - RATE_FE["020"]) / RATE_FE["020"], r


def steady_n(run):
    """N_steady of an MPM T-bar run. A T-bar keeps all its soil: points
    that left through the free top face mean a run that went unstable
    without a non-finite value (D/40 at density scaling 100: theory 5), so
    its N is no result (an error of the case, not a value). The scenes'
    MPM/Maximum speed now stops such a run itself (status unstable, theory
    8); this check stays as the second line."""
    lost = result(run, "final_mass_out")
    if lost > 0:
        raise RuntimeError("%s: %.3g kg of soil left the grid through its free face "
                           "(unstable run); N = %.4g is not a result"
                           % (run.label, lost, result(run, "N_steady")))
    return result(run, "N_steady")


def rate_run(ctx, n, mu, variant, extra=None, primary=False):
    """N_steady of prm/tbar_rate.prm at h = D/n and log-law mu (a string),
    with further overrides."""
    o = tbar_grid(n, 7)
    o["Materials/clay/Rate parameter mu"] = mu
    o.update(extra or {})
    return steady_n(ctx.run("tbar_rate.prm", variant, o, primary=primary))


@case("tbar_rate", "T-bar in rate-dependent clay, log law mu = 0 ... 0.2 (FE table)",
      sweep=Sweep(rate_sweep_resolutions, rate_sweep_error, "N_mu020_error"))
def tbar_rate(ctx):
    n = 10 if ctx.quick else 40
    ctx.resolution = "h = D/%d, 0.5 D/s, density scaling 1000, N_t = 200" % n
    keys = ("0", "020") if ctx.quick else tuple(RATE_FE)
    N = {}
    for k in keys:
        with ctx.section("mu" + k):
            N[k] = rate_run(ctx, n, RATE_MU[k], "mu%s_D%d" % (k, n), primary=(k == "0"))
            ctx.measure("N_mu" + k, N[k], fe_target(ctx, RATE_FE[k], 0.03, k == "0"),
                        RATE_FE[k])
    # N.get: a failed (or dry) run leaves its key out; the case goes on
    # with its other parts.
    # Quick rate gain: measured 2.051 at D/10 (results/tbar_rate_quick.json,
    # 2026-12-17), 6 % above the FE table's 1.934 (the full D/40: 2.091;
    # tbar_rate_fe 2.16: the excess is the rate definition's, theory 5.3,
    # not the mesh's). [1.5, 2.3], -22 % / +19 % about 1.934, only asks that
    # the rate effect is there (a rate-free law gives 1.0) and of about the
    # right size (mu = 0.2 over the ~5 decades of strain rate at the bar
    # roughly doubles N): wider than the resolution warrants
    ctx.measure("rate_gain_mu020", N.get("020", NAN) / N.get("0", NAN),
                between(1.5, 2.3) if ctx.quick else REPORT,
                RATE_FE["020"] / RATE_FE["0"])
    # interface: tau_max = alpha x the soil's initial s_u0 (a fixed limiting
    # shear stress, as an FE contact with TAUMAX would have) instead of its
    # current, rate-enhanced strength; it must lower N at mu = 0.2
    with ctx.section("mu020_initial_interface"):
        ctx.measure("N_mu020_initial_interface",
                    rate_run(ctx, n, "0.20", "mu020_initial_D%d" % n,
                             {"Contact/bar/Interface strength": "initial"}),
                    lt(N.get("020", NAN)), RATE_FE["020"])
    # the reference's definitions? With the tensorial shear rate
    # (eps1 - eps3)/2 instead of SPEC 4's eps1 - eps3 (for the log law the
    # same run as gamma_ref = 6e-6 /s) and tau_max = alpha s_u0 the rate
    # gain comes within 1-2 % of the reference MPM's (1.953) and the FE's
    # (1.934), about 70 % of the excess gone at D/20 (theory 9.4;
    # verification/studies/tbar_rate_definitions). Reported, beside the
    # case's SPEC definitions that the targets use.
    with ctx.section("mu020_half_rate_initial_interface"):
        n_half = rate_run(ctx, n, "0.20", "mu020_half_initial_D%d" % n,
                          {"Materials/clay/Reference strain rate": "6e-6",
                           "Contact/bar/Interface strength": "initial"})
        ctx.measure("N_mu020_half_rate_initial_interface", n_half, REPORT, RATE_FE["020"])
        ctx.measure("rate_gain_mu020_half_rate_initial_interface", n_half / N["0"], REPORT,
                    RATE_FE["020"] / RATE_FE["0"])
    # inertia (J number check): the physical rate is fixed, so only the
    # density scaling can lower J = rho v^2 / s_u0 (0.082 at x1000)
    with ctx.section("mu0_scaling100"):
        ctx.measure("N_mu0_scaling100",
                    rate_run(ctx, n, "0", "mu0_ds100_D%d" % n,
                             {"MPM/Density scaling factor": "100"}),
                    fe_target(ctx, RATE_FE["0"], 0.03, True), RATE_FE["0"])
    if not ctx.quick:
        # window size: N_t = 100, 200, 500, 1000 at mu = 0.2 within 1 %
        Nt = {}
        for steps in (100, 500, 1000):
            with ctx.section("Nt%d" % steps):
                Nt[steps] = rate_run(ctx, n, "0.20", "Nt%d_D%d" % (steps, n),
                                     {"Materials/clay/Rate window steps": str(steps)})
        Nt[200] = N.get("020", NAN)
        spread = (max(Nt.values()) - min(Nt.values())) / Nt[200]
        for steps in sorted(Nt):
            ctx.measure("N_mu020_Nt%d" % steps, Nt[steps], REPORT)
        ctx.measure("window_spread", spread, lt(0.01))


def softening_sweep_resolutions(quick):
    """The softening sweeps' sizes (MPM cells, FE elements at the bar): D/10,
    D/20, D/40 (quick: D/10), each row the full case's run at xi95 = 10."""
    return [("D/%d" % n, TBAR_D / n, {"n": n}) for n in ((10,) if quick else (10, 20, 40))]


def softening_sweep_error(ctx, label, prm, overrides=None):
    """Error of N at xi95 = 10 against FE 6.37 of the run at h = D/n with
    overrides(n): by default tbar_softening's full run (0.25 D/s to
    w/D = 3, N over [2, 3], graded points; at D/40 tbar_softening_d40's
    xi95 = 10 run); tbar_softening_fe's sweep passes its FE run."""
    n = prm["n"]
    o = overrides(n) if overrides else softening_overrides(n, "10", False)
    r = ctx.run("tbar_softening.prm", "sweep_xi10_D%d" % n, o)
    return abs(steady_n(r) - SOFT_FE["10"]) / SOFT_FE["10"], r


def full_run_xi95(run):
    """xi95 (a SOFT_FE key) of a full tbar_softening run named xi<k>_D80,
    None for any other run."""
    m = re.fullmatch(r"xi(\w+)_D80", run)
    return m.group(1) if m and m.group(1) in SOFT_FE else None


def softening_archived(run, summary):
    """A full tbar_softening run (xi<k>_D80) kept in verification/archive:
    its N_steady against the FE with the full case's 4 %, as steady_n
    takes it (no result when soil left the grid)."""
    k = full_run_xi95(run)
    if k is None:
        return None
    res = summary.get("results") or {}
    value = res.get("N_steady", NAN) if res.get("final_mass_out", 0) <= 0 else NAN
    fe = SOFT_FE[k]
    return ArchivedCheck(list(SOFT_FE).index(k), softening_key(k), value, fe,
                         between(fe * (1 - SOFT_TOLERANCE), fe * (1 + SOFT_TOLERANCE)))


def softening_archived_picture(runs, png):
    """N - w/D of the kept D/80 runs [(run, folder)] beside their FE values
    (the case's N picture, drawn for the part of the table that is done)."""
    import plot_strength
    series = [("xi95 = %s, h = D/80 (kept run)" % full_run_xi95(run),
               os.path.join(folder, "series.csv"), SOFT_FE[full_run_xi95(run)])
              for run, folder in runs]
    plot_strength.plot_softening_curves(
        series, TBAR_D, png, "T-bar in strain-softening clay (MPM, delta_rem = 0.2): "
        "the kept D/80 runs", "FE (VERIFICATION.md B)", (2.0, 3.0))


softening_archived.picture = softening_archived_picture  # report: the kept runs' picture


@case("tbar_softening", "T-bar in strain-softening clay, xi95 = inf ... 10 (FE table)",
      sweep=Sweep(softening_sweep_resolutions, softening_sweep_error, "N_xi10_error"),
      archived=softening_archived)
def tbar_softening(ctx):
    softening_case(ctx, 10 if ctx.quick else 80)


@case("tbar_softening_d40", "tbar_softening's full case at h = D/40 instead of D/80 "
      "(five runs in about 2.5 h on 2 cores; no quick variant: tbar_softening's is its CI check)",
      quick_variant=False)
def tbar_softening_d40(ctx):
    # VERIFICATION.md B sets h = D/80, about 2.4 h per run on this machine
    # alone (theory 9.4): a sitting holds at most one, and the first two D/80
    # runs (xi95 = 10, dead-load surcharge) lost their surcharged surface at
    # w/D 1.5-1.6. D/40 is the finest resolution whose five runs fit in
    # one; its result file says so and stands beside, not for, the D/80 case.
    softening_case(ctx, 40)


def softening_case(ctx, n):
    """tbar_softening's runs (xi95 = inf ... 10) and their results at h = D/n."""
    speed = softening_speed(ctx.quick)
    ctx.resolution = ("h = D/%d, %g D/s, graded points (2 x 2 per cell within 2D of the "
                      "bar's path, 1 beyond), density scaling 1000, steady over w/D %s" % (
                          n, speed, "1.5-2" if ctx.quick else "2-3"))
    if n == 80:
        ctx.resolution += (", FLIP fraction 0.99 on the loaded (surcharged) row, the "
                           "surcharge a follower pressure in its consistent nodal form")
    keys = ("inf", "10") if ctx.quick else tuple(SOFT_FE)
    N, runs = {}, {}
    for k in keys:
        with ctx.section("xi" + k):
            o = softening_overrides(n, k, ctx.quick)
            r = ctx.run("tbar_softening.prm", "xi%s_D%d" % (k, n), o, primary=(k == "inf"))
            runs[k] = r
            N[k] = steady_n(r)
            ctx.measure(softening_key(k), N[k], fe_target(ctx, SOFT_FE[k], SOFT_TOLERANCE, k == "inf"),
                        SOFT_FE[k])
    # softening must lower the resistance as the FE's does: quick (D/10, to
    # w/D = 2), N_xi10 / N_xinf = 0.651 (2026-12-18), +1.7 % on the FE's
    # 6.37 / 9.95 = 0.640 (D/20 0.657, D/40 0.632, D/80 0.599: the mesh
    # dependence of theory 9.4). 5 % holds D/10-D/40 and fails a law whose
    # xi or xi95 is off by sqrt(3) (xi95 = 17: ratio ~0.71) or a soil that
    # does not soften (1) or is remoulded outright (~0.2)
    ratio_fe = SOFT_FE["10"] / SOFT_FE["inf"]
    ctx.measure("softening_ratio_xi10", N.get("10", NAN) / N.get("inf", NAN),
                between(0.95 * ratio_fe, 1.05 * ratio_fe) if ctx.quick else REPORT,
                ratio_fe)
    softening_pictures(ctx, runs, n, (1.5, 2.0) if ctx.quick else (2.0, 3.0))


def softening_speed(quick):
    """tbar_softening's penetration rate in D/s. Speed (issue 4: at most 4 h
    per full case on 2 cores): graded points (half the points, N within
    0.15 %) and, in the full case, 0.25 D/s (J = 0.020; N within +0.3 /
    -0.2 % of 0.125 D/s at D/20, theory 9.4); the quick case keeps
    0.125 D/s, the rate of that check."""
    return 0.125 if quick else 0.25


def softening_overrides(n, k, quick):
    """The -s overrides of tbar_softening's run at h = D/n and xi95 = k (a
    string); quick: the CI variant's."""
    speed = softening_speed(quick)
    o = tbar_grid(n, 9)
    # soil 0.2 x 0.36 m, the bar from 0.24 down to 0.12 (w/D = 3)
    o.update(graded_soil(0.2, 0.36, 0.12, "-14400, -14400, 0, -14400"))
    o["Materials/clay/Softening ductility xi95"] = k
    if quick:
        # CI: to w/D = 2, steady over w/D in [1.5, 2] (half the run time)
        o["Time/End time"] = "16"
        o["Results/N_steady/Window"] = "-0.08, -0.06"
        o["Results/oscillation/Window"] = "-0.08, -0.06"
    else:
        o["Bodies/tbar/Velocity function"] = "0; -%s" % g(speed * TBAR_D)
        o["Time/End time"] = g(3 / speed)
        o["Output/Series interval"] = g(0.06 * 0.125 / speed)
        # each D/80 run takes hours: a checkpoint every 15 min, so
        # that a stopped run goes on (verification/run --resume)
        o["Output/Checkpoint interval"] = "900"
    if n == 80:
        # the first D/80 run (xi95 = 10, pure FLIP on the loaded
        # row) lost its surcharged surface at w/D 1.5; 1 % PIC on
        # the loaded points only cut that row's noise 5 x and the
        # strip's largest xi at w/D 0.5 from 12.4 to 2.2, N over
        # w/D 0.125-0.5 +0.4 % (theory 9.4)
        o["MPM/Loaded points FLIP fraction"] = "0.99"
        # the second (with 0.99) lost it at w/D 1.6 too: a dead
        # vertical load on the flank of the trough over the bar
        # (19 degrees at x = 1.3 D) shears the remoulded surface
        # strip into it; a follower pressure, normal to the surface
        # as the FE's, held it from the same t = 6 s checkpoint to
        # w/D 1.75 (theory 7, 9.4); the third run, with the follower from
        # t = 0, held it to w/D 1.86, then lost it on the trough's flank
        # 1.2 D from the axis (0.90 on the loaded row: 0.05 s later)
        o["Loads/Surcharge/Follower"] = "true"
        # the point forces leave a deviatoric stress of up to ~0.15 p on
        # a surface inclined to the grid, which brings the remoulded
        # flank (s_u,rem = 0.04 p) to yield; the consistent nodal form
        # balances the stress -p on any surface shape, steps included:
        # continued from the third run's t = 6.45 s checkpoint it held
        # the flank past w/D 1.86 (theory 7, 9.4)
        o["Loads/Surcharge/Form"] = "consistent"
    if not quick or k == "10":
        # every w/D = 0.5
        o["Output/Snapshot interval"] = g(0.5 / speed)
    if k == "10":
        # CSV snapshots for the s_u/s_u0 field at w/D = 0.5, 1, 1.5, 2
        o["Output/Snapshot CSV"] = "true"
    return o


def softening_pictures(ctx, runs, n, window):
    """<case>_N.png (N - w/D of every xi95 beside its FE value) and
    <case>_strength.png (s_u/s_u0 of xi95 = 10 at w/D = 0.5, 1, 1.5, 2)
    into verification/results/ (suffix _quick for the CI variant)."""
    if ctx.solver.dry_run:  # nothing has run: keep the recorded pictures
        return
    import plot_strength
    tag = ctx.case + ("_quick" if ctx.quick else "")
    try:
        series = [("xi95 = %s, h = D/%d" % (k, n),
                   os.path.join(runs[k].outdir, "series.csv"), SOFT_FE[k])
                  for k in SOFT_FE if k in runs]
        png = os.path.join(RESULTS_DIR, tag + "_N.png")
        plot_strength.plot_softening_curves(
            series, TBAR_D, png, "T-bar in strain-softening clay (MPM, delta_rem = 0.2)",
            "FE (VERIFICATION.md B)", window)
        ctx.detail("N_plot", os.path.basename(png))
        if "10" in runs and runs["10"].archived:
            # an archived run keeps no snapshots: the picture stays as
            # drawn from the run's own output (and committed)
            ctx.detail("strength_plot", os.path.basename(tag + "_strength.png") +
                       " (as drawn from the run's own snapshots)")
        elif "10" in runs:
            png = os.path.join(RESULTS_DIR, tag + "_strength.png")
            times = plot_strength.plot_strength_snapshots(
                runs["10"].outdir, TBAR_D, 3000.0, 0.24, TBAR_D / n, png,
                "s_u / s_u0 around the T-bar, xi95 = 10, h = D/%d (cell means)" % n)
            ctx.detail("strength_plot", os.path.basename(png))
            ctx.detail("strength_plot_times", times)
    except Exception as e:  # noqa: BLE001 - a picture never fails a case
        ctx.detail("plot_error", str(e))


# ---------------------------------------------------------------------------
# FE (RITSS) variants (issue 5): the same prm files with Solver = FE, P2
# triangles of D/n at the bar (tbar_fe_overrides), the rear of the bar held
# in contact (FE/Hold contact in the prm: full flow), rate from the maximum
# shear strain since the last re-mesh over its time (SPEC 5). The FE table
# of VERIFICATION.md is itself a RITSS result; the targets are 2 % (rate)
# and 3 % (softening) of it. Quick (CI) variants: h = D/10, short runs.

def fe_strength_run(ctx, prm, variant, n, law, w_over_d, window, primary=False,
                    per_element=20):
    """N_steady of an FE T-bar run at D/n to w/D = w_over_d with N averaged
    over w/D in window, per_element increments per element size of
    penetration; law holds the material overrides."""
    r = ctx.run(prm, variant, fe_strength_overrides(prm, n, law, w_over_d, window,
                                                    per_element), primary=primary)
    tbar_fe_details(ctx, r, "_" + variant.split("_")[0])
    return result(r, "N_steady")


def fe_strength_overrides(prm, n, law, w_over_d, window, per_element=20):
    """The -s overrides of fe_strength_run."""
    speed = 0.5 if prm == "tbar_rate.prm" else 0.125      # D/s
    o = tbar_fe_overrides(n, law)
    o["FE/Increments"] = str(int(round(per_element * n * w_over_d)))
    o["Time/End time"] = g(w_over_d / speed)
    w = "%s, %s" % (g(-window[1] * TBAR_D), g(-window[0] * TBAR_D))
    o["Results/N_steady/Window"] = w
    o["Results/oscillation/Window"] = w
    return o


def rate_fe_sweep_error(ctx, label, prm):
    """FE: error of N at mu = 0.2 against FE 19.24, P2 elements of D/n at the
    bar, to w/D = 1 with N over [0.6, 1.0] as the full case (the measure of
    tbar_rate's sweep, so both stand on one plot)."""
    n = prm["n"]
    r = ctx.run("tbar_rate.prm", "sweep_mu020_D%d" % n, fe_strength_overrides(
        "tbar_rate.prm", n, {"Materials/clay/Rate parameter mu": "0.20"}, 1.0, (0.6, 1.0)))
    return abs(result(r, "N_steady") - RATE_FE["020"]) / RATE_FE["020"], r


def fe_strength_resolution(n, window, per_element=20):
    return ("FE RITSS, P2 triangles D/%d at the bar to D/4, %g elements per increment, "
            "re-mesh every 10, N over w/D in [%g, %g]" % (n, 1 / per_element, *window))


@case("tbar_rate_fe", "FE (RITSS): T-bar in rate-dependent clay, log law mu = 0 ... 0.2, "
      "within 2 % of the FE table",
      sweep=Sweep(rate_sweep_resolutions, rate_fe_sweep_error, "N_mu020_error"))
def tbar_rate_fe(ctx):
    # full: D/20 (where tbar_smooth_fe meets its band within 3 %) to w/D = 1,
    # N over [0.6, 1.0]; quick: D/10 to w/D = 0.3, N over [0.2, 0.3] (N is
    # steady from w/D ~ 0.1 in the FE), mu = 0 and 0.2
    n, w_end, window = (10, 0.3, (0.2, 0.3)) if ctx.quick else (20, 1.0, (0.6, 1.0))
    ctx.resolution = fe_strength_resolution(n, window)
    keys = ("0", "020") if ctx.quick else tuple(RATE_FE)
    N = {}
    for k in keys:
        with ctx.section("mu" + k):
            N[k] = fe_strength_run(ctx, "tbar_rate.prm", "mu%s_D%d" % (k, n), n,
                                   {"Materials/clay/Rate parameter mu": RATE_MU[k]},
                                   w_end, window, primary=(k == "0"))
            # quick: D/10 elements are ~3.5 % low on the rate-free bar
            tol = 0.02 if not ctx.quick else (0.05 if k == "0" else None)
            ctx.measure("N_mu" + k, N[k],
                        between(RATE_FE[k] * (1 - tol), RATE_FE[k] * (1 + tol)) if tol else REPORT,
                        RATE_FE[k])
    # N.get: a failed (or dry) run leaves its key out; the case goes on
    # with its other parts.
    # Quick rate gain: measured 2.161 at D/10 (results/tbar_rate_fe_quick.json,
    # 2026-12-17), 12 % above the table's 1.934, as the full D/20 (2.157):
    # the rate definition's excess (theory 5.3), not the mesh's. [1.5, 2.3]
    # (-22 % / +19 %) holds it with 6 % to spare and only asks that the rate
    # effect is there (1.0 without it) and of about the right size
    ctx.measure("rate_gain_mu020", N.get("020", NAN) / N.get("0", NAN),
                between(1.5, 2.3) if ctx.quick else REPORT, RATE_FE["020"] / RATE_FE["0"])


# tbar_softening_fe's full run: to w/D = 3, N over [2, 3] as the MPM case,
# 40 increments per element size of penetration (theory 9.8)
SOFT_FE_END, SOFT_FE_WINDOW, SOFT_FE_PER_ELEMENT = 3.0, (2.0, 3.0), 40


def softening_fe_overrides(n, k):
    """The -s overrides of tbar_softening_fe's full run at xi95 = k (a
    string) with P2 elements of D/n at the bar."""
    return fe_strength_overrides("tbar_softening.prm", n,
                                 {"Materials/clay/Softening ductility xi95": k},
                                 SOFT_FE_END, SOFT_FE_WINDOW, SOFT_FE_PER_ELEMENT)


def softening_fe_sweep_overrides(n):
    """tbar_softening_fe's full xi95 = 10 run at D/n: its sweep has
    tbar_softening's measure, so both stand on one plot."""
    return softening_fe_overrides(n, "10")


@case("tbar_softening_fe", "FE (RITSS): T-bar in strain-softening clay, xi95 = inf ... 10, "
      "within 3 % of the FE table",
      sweep=Sweep(softening_sweep_resolutions,
                  functools.partial(softening_sweep_error, overrides=softening_fe_sweep_overrides),
                  "N_xi10_error"))
def tbar_softening_fe(ctx):
    # full: D/20 to w/D = 3, N over [2, 3] as the MPM case; quick: D/10 to
    # w/D = 1, N over [0.8, 1.0], xi95 = inf and 10: the intact run is the
    # ratio's denominator (the softened N over a constant 9.95 would mix
    # the D/10 elements' error into the softening's); it costs 34 s on a
    # free core, 66 s beside a build, the xi95 = 10 run 125-150 s
    # Increments: the softened N rises as they shrink (xi95 = 25 at D/20:
    # 7.863, 7.944, 8.010 with 10, 20, 40 per element size of penetration;
    # theory 9.8), so the full case takes 40 (0.025 elements each); the
    # quick one keeps 20
    n, w_end, window = (10, 1.0, (0.8, 1.0)) if ctx.quick else (20, SOFT_FE_END, SOFT_FE_WINDOW)
    per_element = 20 if ctx.quick else SOFT_FE_PER_ELEMENT
    ctx.resolution = fe_strength_resolution(n, window, per_element)
    keys = ("inf", "10") if ctx.quick else tuple(SOFT_FE)
    N = {}
    for k in keys:
        with ctx.section("xi" + k):
            N[k] = fe_strength_run(ctx, "tbar_softening.prm", "xi%s_D%d" % (k, n), n,
                                   {"Materials/clay/Softening ductility xi95": k},
                                   w_end, window, primary=(k == keys[0]),
                                   per_element=per_element)
            if not ctx.quick:
                target = between(SOFT_FE[k] * 0.97, SOFT_FE[k] * 1.03)
            elif k == "inf":
                # quick: D/10 elements are 1.9 % low on the intact bar
                # (9.758, 2026-12-24), as on tbar_rate_fe's rate-free one
                # (3.5 %): its 5 %
                target = between(SOFT_FE[k] * 0.95, SOFT_FE[k] * 1.05)
            else:
                target = REPORT
            ctx.measure(softening_key(k), N[k], target, SOFT_FE[k])
    # softening lowers the resistance towards (not below) remoulded flow:
    # the softened over the intact N of the same mesh against the FE
    # table's 6.37 / 9.95 = 0.640. Quick (D/10, w/D <= 1): 6.08 / 9.758 =
    # 0.623, 2.7 % below it (the full D/20 runs, 2026-12-16: 0.6015, 6 %
    # below, N_xi10 6.5 % low); 5 % holds the quick value with a margin of
    # over 2 % and fails a bar that does not soften (1.0) or one that
    # reached the remoulded strength (delta_rem = 0.2, ratio about 0.2).
    ctx.measure("softening_ratio_xi10", N.get("10", NAN) / N.get("inf", NAN),
                between(0.95 * SOFT_FE["10"] / SOFT_FE["inf"],
                        1.05 * SOFT_FE["10"] / SOFT_FE["inf"]) if ctx.quick else REPORT,
                SOFT_FE["10"] / SOFT_FE["inf"])
