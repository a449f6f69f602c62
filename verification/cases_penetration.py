"""Penetration cases (VERIFICATION.md B and E): T-bar (smooth, rough,
penalty, incompressible, points per cell). All run prm/tbar_smooth.prm with
-s overrides. Full variants at h = D/20, quick (CI) variants at h = D/10
with tolerances that reflect that resolution (the reference MPM is ~7 %
high at D/10)."""

import functools
import json
import os

from cases import Sweep, case, g
from vlib import REPORT, between, lt

TBAR_D = 0.04
N_LA = (9.14, 9.20)       # limit analysis, smooth
N_MID = 9.17              # centre of the band (stress tests)
N_ROUGH = {"a1": 11.94, "a05": 10.82}


def tbar_overrides(n, extra=None):
    """Overrides for h = D/n (domain 5D x 7D, a few cells above the surface)."""
    o = {"Grid/Number of cells": "%d, %d" % (5 * n, 7 * n + max(2, n // 5)),
         "Grid/Cell size": g(TBAR_D / n)}
    o.update(extra or {})
    return o


def result(run, key):
    v = run.summary.get("results", {}).get(key)
    return float(v) if v is not None else float("nan")


def quick_n(ctx):
    return 10 if ctx.quick else 20


def tbar_sweep_resolutions(quick):
    return [("D/%d" % n, TBAR_D / n, {"n": n}) for n in ((10, 20) if quick else (10, 20, 40))]


def band_error(N, band=N_LA):
    """Relative distance of N from the band (0 inside it)."""
    lo, hi = band
    return 0.0 if lo <= N <= hi else min(abs(N - lo), abs(N - hi)) / lo


def tbar_sweep_error(ctx, label, prm):
    n = prm["n"]
    r = ctx.run("tbar_smooth.prm", "sweep_D%d" % n, tbar_overrides(n))
    return band_error(result(r, "N_steady")), r


@case("tbar_smooth", "smooth T-bar, N against the limit-analysis band 9.14-9.20",
      sweep=Sweep(tbar_sweep_resolutions, tbar_sweep_error, "N_band_error"))
def tbar_smooth(ctx):
    n = quick_n(ctx)
    # quick: h = D/10, where the reference MPM is ~7 % high
    tol = 0.10 if ctx.quick else 0.02
    ctx.resolution = "h = D/%d, 0.125 D/s, density scaling 1000" % n
    lo, hi = N_LA[0] * (1 - tol), N_LA[1] * (1 + tol)
    with ctx.section("run"):
        r = ctx.run("tbar_smooth.prm", "D%d" % n, tbar_overrides(n), primary=True)
        ctx.measure("N_steady", result(r, "N_steady"), between(lo, hi), list(N_LA))
        ctx.measure("oscillation", result(r, "oscillation"), REPORT)
        ctx.measure("johnson_number", float(r.summary.get("johnson_number", float("nan"))),
                    lt(0.01))
    if not ctx.quick:
        # quasi-static check: 0.125 D/s against 0.05 D/s (same scaling), h = D/10
        with ctx.section("rate_check"):
            fast = ctx.run("tbar_smooth.prm", "rate_0125", tbar_overrides(10))
            slow = ctx.run("tbar_smooth.prm", "rate_005", tbar_overrides(
                10, {"Bodies/tbar/Velocity function": "0; -0.002", "Time/End time": "20",
                     "Output/Series interval": "0.1"}))
            nf, ns = result(fast, "N_steady"), result(slow, "N_steady")
            ctx.measure("N_D10_0.125Ds", nf, REPORT)
            ctx.measure("N_D10_0.05Ds", ns, REPORT)
            ctx.measure("rate_difference", abs(nf - ns) / ns, lt(0.02))


def rough_sweep_error(ctx, label, prm, overrides=tbar_overrides):
    """Error of N at alpha = 1 against 11.94 at h = D/n (MPM), or with P2
    elements of D/n at the bar (overrides=tbar_fe_overrides: tbar_rough_fe's
    sweep, the same measure, so both stand on one plot)."""
    n = prm["n"]
    r = ctx.run("tbar_smooth.prm", "sweep_a1_D%d" % n, overrides(
        n, {"Contact/bar/Tangential": "maximum shear", "Contact/bar/Adhesion factor": "1"}))
    return abs(result(r, "N_steady") - N_ROUGH["a1"]) / N_ROUGH["a1"], r


@case("tbar_rough", "rough T-bar (maximum shear alpha = 1 and 0.5)",
      sweep=Sweep(tbar_sweep_resolutions, rough_sweep_error, "N_a1_error"))
def tbar_rough(ctx):
    n = quick_n(ctx)
    tol = 0.10 if ctx.quick else 0.03
    ctx.resolution = "h = D/%d" % n
    for key, alpha in (("a1", "1"), ("a05", "0.5")):
        with ctx.section(key):
            r = ctx.run("tbar_smooth.prm", "%s_D%d" % (key, n), tbar_overrides(
                n, {"Contact/bar/Tangential": "maximum shear",
                    "Contact/bar/Adhesion factor": alpha}), primary=(key == "a1"))
            ref = N_ROUGH[key]
            ctx.measure("N_steady_" + key, result(r, "N_steady"),
                        between(ref * (1 - tol), ref * (1 + tol)), ref)


@case("tbar_penalty", "smooth T-bar with penalty powers K = 4, 6, 8 and without penalty")
def tbar_penalty(ctx):
    n = quick_n(ctx)
    ctx.resolution = "h = D/%d" % n
    osc = {}
    for label, extra in (("K4", {"Contact/bar/Penalty power": "4"}),
                         ("K6", {"Contact/bar/Penalty power": "6"}),
                         ("K8", {"Contact/bar/Penalty power": "8"}),
                         ("none", {"Contact/bar/Penalty": "false"})):
        with ctx.section(label):
            r = ctx.run("tbar_smooth.prm", "%s_D%d" % (label, n), tbar_overrides(n, extra),
                        primary=(label == "K6"))
            ctx.measure("N_steady_" + label, result(r, "N_steady"), REPORT)
            osc[label] = result(r, "oscillation")
            ctx.measure("oscillation_" + label, osc[label], REPORT)
    if "K6" in osc and "none" in osc:
        # the penalty must calm the contact force: K = 6 oscillates less
        ctx.measure("oscillation_K6_over_none", osc["K6"] / osc["none"], lt(1.0))


@case("stress_incompressible", "smooth T-bar with nu = 0.499")
def stress_incompressible(ctx):
    n = quick_n(ctx)
    tol = 0.10 if ctx.quick else 0.05
    ctx.resolution = "h = D/%d, nu = 0.499" % n
    r = ctx.run("tbar_smooth.prm", "D%d" % n, tbar_overrides(
        n, {"Materials/clay/Poisson's ratio": "0.499"}), primary=True)
    ctx.measure("N_steady", result(r, "N_steady"),
                between(N_MID * (1 - tol), N_MID * (1 + tol)), N_MID)


@case("stress_ppc", "smooth T-bar with 1 to 4 points per cell direction")
def stress_ppc(ctx):
    n = quick_n(ctx)
    tol = 0.10 if ctx.quick else 0.05
    ctx.resolution = "h = D/%d" % n
    for ppc in ((1, 2) if ctx.quick else (1, 2, 3, 4)):
        with ctx.section("ppc%d" % ppc):
            r = ctx.run("tbar_smooth.prm", "ppc%d_D%d" % (ppc, n), tbar_overrides(
                n, {"Bodies/soil/Points per cell": str(ppc)}), primary=(ppc == 2))
            ctx.measure("N_steady_ppc%d" % ppc, result(r, "N_steady"),
                        between(N_MID * (1 - tol), N_MID * (1 + tol)), N_MID)


# --------------------------------------------------------------------------
# block_runout (VERIFICATION.md A): analytical run-out 4.00 m at t = 2.0 s

BLOCK_RUNOUT = 4.0
BLOCK_STOP = 2.0


def block_run(ctx, h):
    o = {"Grid/Cell size": g(h),
         "Grid/Number of cells": "%d, %d" % (round(6.4 / h), round(0.54 / h)),
         "Grid/Origin": "-0.2, %s" % g(-2 * h),
         "Bodies/base/Rectangle": "-0.2, %s, 6.2, 0" % g(-2 * h)}
    r = ctx.run("block_runout.prm", "h%g" % h, o, primary=(abs(h - 0.02) < 1e-12))
    s = r.series()
    v = s["block_vel_x"]
    t = s["time"]
    stopped = [i for i in range(len(v)) if abs(v[i]) < 0.01]
    stop = float(t[stopped[0]]) if stopped else float("nan")
    return result(r, "runout"), stop, r


def block_sweep_resolutions(quick):
    return [("h=%g" % h, h, {"h": h}) for h in (0.04, 0.02, 0.01)]


def block_sweep_error(ctx, label, prm):
    runout, _, r = block_run(ctx, prm["h"])
    return abs(runout - BLOCK_RUNOUT) / BLOCK_RUNOUT, r


@case("block_runout", "stiff block sliding on a maximum-shear interface (run-out 4.00 m)",
      sweep=Sweep(block_sweep_resolutions, block_sweep_error, "runout_error"))
def block_runout(ctx):
    ctx.resolution = "h = 0.04, 0.02" + ("" if ctx.quick else ", 0.01") + " m"
    for h, tol in ((0.04, None), (0.02, 0.02)) + (() if ctx.quick else ((0.01, 0.01),)):
        with ctx.section("h%g" % h):
            runout, stop, _ = block_run(ctx, h)
            key = "runout" if abs(h - 0.02) < 1e-12 else "runout_h%g" % h
            target = REPORT if tol is None else between(BLOCK_RUNOUT * (1 - tol),
                                                        BLOCK_RUNOUT * (1 + tol))
            ctx.measure(key, runout, target, BLOCK_RUNOUT)
            skey = "stop_time" if abs(h - 0.02) < 1e-12 else "stop_time_h%g" % h
            ctx.measure(skey, stop, between(BLOCK_STOP * 0.97, BLOCK_STOP * 1.03), BLOCK_STOP)
    if not ctx.quick:
        # SPEC 3's interface area A = h at every boundary node, for comparison
        with ctx.section("cell_area"):
            r = ctx.run("block_runout.prm", "h0.02_cell_area",
                        {"Contact/interface/Shear area": "cell"})
            ctx.measure("runout_cell_area", result(r, "runout"), REPORT, BLOCK_RUNOUT)


# --------------------------------------------------------------------------
# strip_footing (VERIFICATION.md A): Prandtl 2 + pi

PRANDTL = 2 + 3.141592653589793


def footing_overrides(n):
    h = 1.0 / n
    return {"Grid/Cell size": g(h),
            "Grid/Number of cells": "%d, %d" % (round(2.5 / h), round(1.5 / h) + 4),
            "Bodies/footing/Rectangle": "0, 1.5, 0.5, %s" % g(1.5 + 2 * h)}


def footing_sweep_resolutions(quick):
    return [("B/%d" % n, 1.0 / n, {"n": n}) for n in ((10, 20) if quick else (10, 20, 40))]


def footing_sweep_error(ctx, label, prm):
    r = ctx.run("strip_footing.prm", "sweep_B%d" % prm["n"], footing_overrides(prm["n"]))
    return abs(result(r, "N_steady") - PRANDTL) / PRANDTL, r


@case("strip_footing", "rough rigid strip footing on weightless clay (N = 2 + pi)",
      sweep=Sweep(footing_sweep_resolutions, footing_sweep_error, "N_error"))
def strip_footing(ctx):
    # quick: h = B/20, where the footing is still ~10 % high (mesh-dependent)
    n, tol = (20, 0.12) if ctx.quick else (40, 0.03)
    ctx.resolution = "h = B/%d, 0.01 B/s, density scaling 100, w/B in [0.06, 0.10]" % n
    r = ctx.run("strip_footing.prm", "B%d" % n, footing_overrides(n), primary=True)
    ctx.measure("N_steady", result(r, "N_steady"),
                between(PRANDTL * (1 - tol), PRANDTL * (1 + tol)), PRANDTL)


def footing_fe_overrides(n_fine):
    """Solver = FE: elements of B/10 far away, B/n_fine at the footing's
    edge, growing by 1.2 per element; 50 increments to w = 0.1 B."""
    return {"Solver": "FE", "Grid/Cell size": "0.1",
            "FE/Fine element size": g(1.0 / n_fine), "FE/Growth ratio": "1.2",
            "FE/Increments": "50"}


def footing_fe_sweep_resolutions(quick):
    return [("B/%d at the edge" % n, 1.0 / n, {"n": n})
            for n in ((20, 40) if quick else (20, 40, 80))]


def footing_fe_sweep_error(ctx, label, prm):
    r = ctx.run("strip_footing.prm", "sweep_fine_B%d" % prm["n"],
                footing_fe_overrides(prm["n"]))
    return abs(result(r, "N_steady") - PRANDTL) / PRANDTL, r


@case("strip_footing_fe", "FE (P2 triangles, von Mises, Newton): rough strip footing, "
      "N = 2 + pi within 2 %",
      sweep=Sweep(footing_fe_sweep_resolutions, footing_fe_sweep_error, "N_error"))
def strip_footing_fe(ctx):
    n, tol = (40, 0.03) if ctx.quick else (80, 0.02)
    ctx.resolution = "FE, P2 triangles, B/10 graded to B/%d at the footing edge, " \
                     "50 increments to w/B = 0.1, N over w/B in [0.06, 0.10]" % n
    r = ctx.run("strip_footing.prm", "fine_B%d" % n, footing_fe_overrides(n), primary=True)
    ctx.measure("N_steady", result(r, "N_steady"),
                between(PRANDTL * (1 - tol), PRANDTL * (1 + tol)), PRANDTL)
    for k in ("dofs", "cells", "steps", "newton_iterations", "increment_cuts"):
        ctx.detail(k, r.summary.get(k))


# ---------------------------------------------------------------------------
# T-bar with the RITSS FE (issue 5): the same prm/tbar_smooth.prm with
# Solver = FE. P2 triangles of D/n at the bar growing by 1.2 per element to
# D/4, re-meshed every 10 increments; the bar advances 0.05 element sizes
# per increment (Delta w = D/(20 n): larger increments lower N, by 1.5 % at
# D/200 with D/40 elements). The prm holds the rear of the bar in contact
# (FE/Hold contact): the limit-analysis band is for full flow, and the
# 9.6 kPa surcharge leaves the back of the bar at ~0.4 kPa, where a
# tension-free contact opens and N drifts down ~1.5 % per 0.1 D.

def tbar_fe_overrides(n, extra=None):
    o = {"Solver": "FE", "FE/Fine element size": g(TBAR_D / n),
         "FE/Coarse element size": g(TBAR_D / 4), "FE/Growth ratio": "1.2",
         "FE/Increments": str(20 * n), "FE/Remesh interval": "10",
         "FE/Maximum Newton iterations": "40"}
    o.update(extra or {})
    return o


def tbar_fe_details(ctx, r, suffix=""):
    for k in ("dofs", "cells", "steps", "increment_cuts", "newton_iterations", "remeshes",
              "worst_quality", "worst_mapping_reaction_change",
              "mean_mapping_softening_loss_change"):
        ctx.detail(k + suffix, r.summary.get(k))
    ctx.detail("wall_seconds" + suffix, r.wall_seconds)


def tbar_fe_sweep_error(ctx, label, prm):
    n = prm["n"]
    r = ctx.run("tbar_smooth.prm", "sweep_D%d" % n, tbar_fe_overrides(n))
    return band_error(result(r, "N_steady")), r


@case("tbar_smooth_fe", "FE (RITSS): smooth T-bar, N against the limit-analysis band "
      "9.14-9.20 within 1 %", sweep=Sweep(tbar_sweep_resolutions, tbar_fe_sweep_error, "N_band_error"))
def tbar_smooth_fe(ctx):
    n, tol = (20, 0.03) if ctx.quick else (40, 0.01)
    ctx.resolution = ("FE RITSS, P2 triangles D/%d at the bar to D/4, %d increments to "
                      "w/D = 1, re-mesh every 10" % (n, 20 * n))
    r = ctx.run("tbar_smooth.prm", "D%d" % n, tbar_fe_overrides(n), primary=True)
    ctx.measure("N_steady", result(r, "N_steady"),
                between(N_LA[0] * (1 - tol), N_LA[1] * (1 + tol)), list(N_LA))
    ctx.measure("oscillation", result(r, "oscillation"), REPORT)
    tbar_fe_details(ctx, r)


@case("tbar_rough_fe", "FE (RITSS): rough T-bar, maximum shear alpha = 1 and 0.5, "
      "within 2 % of 11.94 and 10.82",
      sweep=Sweep(tbar_sweep_resolutions,
                  functools.partial(rough_sweep_error, overrides=tbar_fe_overrides),
                  "N_a1_error"))
def tbar_rough_fe(ctx):
    # full: D/40 to w/D = 1 (N over 0.6-1.0); quick: D/20 to w/D = 0.3
    # with N over w/D in [0.2, 0.3] (N is steady from w/D ~ 0.1)
    n, tol = (20, 0.02) if ctx.quick else (40, 0.02)
    quick = {"Time/End time": "2.4", "FE/Increments": "120",
             "Results/N_steady/Window": "-0.012, -0.008",
             "Results/oscillation/Window": "-0.012, -0.008"} if ctx.quick else {}
    ctx.resolution = ("FE RITSS, P2 triangles D/%d at the bar to D/4, the bar 0.05 elements "
                      "per increment, re-mesh every 10, N over w/D in %s"
                      % (n, "[0.2, 0.3]" if ctx.quick else "[0.6, 1.0]"))
    for key, alpha in (("a1", "1"), ("a05", "0.5")):
        with ctx.section(key):
            o = {"Contact/bar/Tangential": "maximum shear", "Contact/bar/Adhesion factor": alpha}
            o.update(quick)
            r = ctx.run("tbar_smooth.prm", "%s_D%d" % (key, n), tbar_fe_overrides(n, o),
                        primary=(key == "a1"))
            ref = N_ROUGH[key]
            ctx.measure("N_steady_" + key, result(r, "N_steady"),
                        between(ref * (1 - tol), ref * (1 + tol)), ref)
            tbar_fe_details(ctx, r, "_" + key)


# ---------------------------------------------------------------------------
# wedge (VERIFICATION.md B): N = V/(s_u L_w), L_w = z tan 30 deg; MPM side,
# to be compared with our FE (issue 5). The flow is self-similar, so N is
# the mean over z in [0.015, 0.03] m.

WEDGE_TAN = 0.5773502691896257   # tan 30 deg
WEDGE_WINDOW = (0.015, 0.03)


WEDGE_A03 = {"Contact/faces/Tangential": "maximum shear",
             "Contact/faces/Adhesion factor": "0.3"}


def wedge_overrides(n_scale, extra=None):
    """h = 1.25e-3 m * n_scale (n_scale 2 for the quick variant)."""
    h = 1.25e-3 * n_scale
    o = {"Grid/Cell size": g(h),
         "Grid/Number of cells": "%d, %d" % (round(0.125 / h), round(0.125 / h))}
    o.update(extra or {})
    return o


def wedge_N(run, z0=0.0):
    """(mean N over the window, std/mean) from the series; z0 the apex's
    initial depth (the FE starts wished in place)."""
    s = run.series()
    z = [z0 - float(v) for v in s["wedge_disp_y"]]
    V = [float(v) for v in s["wedge_Ny"]]   # V / s_u of the half model
    N = [V[i] / (z[i] * WEDGE_TAN) for i in range(len(z))
         if WEDGE_WINDOW[0] <= z[i] <= WEDGE_WINDOW[1]]
    if not N:
        return float("nan"), float("nan")
    mean = sum(N) / len(N)
    std = (sum((x - mean) ** 2 for x in N) / len(N)) ** 0.5
    return mean, std / mean


@case("wedge", "rigid 60-degree wedge from the surface (smooth and alpha = 0.3)")
def wedge(ctx):
    scale = 2 if ctx.quick else 1
    ctx.resolution = "h = %g m, 0.01 m/s, density scaling 1000" % (1.25e-3 * scale)
    for key, extra in (("smooth", {}), ("a03", WEDGE_A03)):
        with ctx.section(key):
            r = ctx.run("wedge.prm", "%s_h%d" % (key, scale), wedge_overrides(scale, extra),
                        primary=(key == "smooth"))
            N, osc = wedge_N(r)
            # no closed-form reference: FE side by side (issue 5); a rough
            # interface must not lower the resistance
            ctx.measure("N_steady_" + key, N, REPORT)
            ctx.measure("oscillation_" + key, osc, REPORT)
            if key == "a03":
                ctx.measure("rough_over_smooth", N / ctx.measured["N_steady_smooth"],
                            between(1.0, 1.5))


# ---------------------------------------------------------------------------
# pipe_nc (VERIFICATION.md B): on-bottom pipe in NC clay, MPM side (FE side
# by side in issue 5). N = V/(s_u,invert D), s_u,invert = 3 + 1.2 w kPa.

PIPE_D = 0.8


def pipe_overrides(n, extra=None):
    h = PIPE_D / n
    o = {"Grid/Cell size": g(h),
         "Grid/Number of cells": "%d, %d" % (round(4 / h), round(4 / h) + round(0.84 / h))}
    o.update(extra or {})
    return o


def pipe_N_at(run, w_over_d, half_width=0.02):
    """Mean N over w/D within +-half_width of w_over_d."""
    s = run.series()
    out = []
    for wy, fy in zip(s["pipe_disp_y"], s["pipe_Fy"]):
        w = -float(wy)
        if abs(w / PIPE_D - w_over_d) <= half_width:
            out.append(2 * float(fy) / ((3000 + 1200 * w) * PIPE_D))
    return sum(out) / len(out) if out else float("nan")


@case("pipe_nc", "on-bottom pipe into NC clay (smooth, Coulomb 0.3, tau_max 0.9 kPa)")
def pipe_nc(ctx):
    n = 10 if ctx.quick else 40   # quick: h = D/10, about a minute in all
    ctx.resolution = "h = D/%d, 0.125 D/s, density scaling 10" % n
    values = {}
    for key, extra in (("smooth", {}),
                       ("mu03", {"Contact/seabed/Tangential": "Coulomb",
                                 "Contact/seabed/Friction coefficient": "0.3"}),
                       ("tau09", {"Contact/seabed/Tangential": "maximum shear",
                                  "Contact/seabed/Maximum shear stress": "900"})):
        with ctx.section(key):
            r = ctx.run("pipe_nc.prm", "%s_D%d" % (key, n), pipe_overrides(n, extra),
                        primary=(key == "smooth"))
            for wd, name in ((0.25, "N_w025"), (0.5, "N_w050")):
                values[(key, name)] = pipe_N_at(r, wd)
                ctx.measure("%s_%s" % (name, key), values[(key, name)], REPORT)
    # physics that must hold whatever the reference: a rougher interface
    # does not lower the resistance, and N grows with depth in NC clay
    ctx.measure("rough_over_smooth_w050",
                values[("tau09", "N_w050")] / values[("smooth", "N_w050")], between(1.0, 1.6))
    ctx.measure("N_growth_smooth",
                values[("smooth", "N_w050")] / values[("smooth", "N_w025")], between(1.0, 2.0))


# ---------------------------------------------------------------------------
# FE side by side (issue 5): wedge_fe and pipe_nc_fe run the same prm files
# with Solver = FE and report the MPM case's full result (from its result
# file, when it has been run) next to each FE value.

def mpm_counterpart(ctx, mpm_case, key, fe_value):
    """Records the MPM value of key from verification/results/<mpm_case>.json
    (the quick variant's file when the full case has not been run) and the
    ratio MPM/FE (details, report only)."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
    for name in (mpm_case, mpm_case + "_quick"):
        try:
            with open(os.path.join(here, name + ".json")) as f:
                r = json.load(f)
            mpm = r["measured"][key]
        except (OSError, KeyError, ValueError):
            continue
        ctx.detail("MPM_" + key, mpm)
        ctx.detail("MPM_" + key + "_from", "%s (%s)" % (name, r.get("resolution", "")))
        ctx.detail("MPM_over_FE_" + key, mpm / fe_value)
        return


# The wedge in the FE starts wished in place with its apex z0 = 2 fine
# elements deep (a node at the apex on the flat surface does not converge)
# and is 0.08 m tall (at z = 0.03 the heave lip reaches the top corner of
# the MPM's 0.04 m wedge); N is averaged over z in [0.015, 0.03] as in the
# MPM case, where the flow is self-similar.

WEDGE_FE_Z0 = 2 * 1.25e-3   # the FE wedge's apex starts this deep (see above)


def wedge_fe_run(ctx, fine, variant, extra=None, primary=False):
    """One FE wedge run with elements of `fine` at the wedge; N over z in
    WEDGE_WINDOW and its oscillation."""
    z0 = WEDGE_FE_Z0
    o = {"Solver": "FE", "Grid/Number of cells": "100, 130",
         "Bodies/wedge/Wedge": "0, %s, 60, 0.08" % g(0.08 - z0),
         "Time/End time": g((0.03 - z0) / 0.01),
         "FE/Fine element size": g(fine), "FE/Coarse element size": "0.01",
         "FE/Increments": str(int(round((0.03 - z0) / (0.05 * fine)))),
         "FE/Maximum Newton iterations": "40"}
    o.update(extra or {})
    r = ctx.run("wedge.prm", variant, o, primary=primary)
    N, osc = wedge_N(r, z0)
    return N, osc, r


# Mesh convergence, MPM and FE on one plot (issue 5): the smooth wedge's N
# against the FE's at half the finest element size of the case.
def wedge_sweep_reference(ctx, quick):
    fine = 2.5e-3 if quick else 0.625e-3
    N, _, _ = wedge_fe_run(ctx, fine, "sweep_ref_fine%g" % (fine * 1e3))
    return N, "FE N_steady_smooth at %g mm" % (fine * 1e3)


def wedge_sweep_resolutions(quick):
    mpm = (4,) if quick else (4, 2, 1)
    fe = (5e-3,) if quick else (5e-3, 2.5e-3, 1.25e-3)
    return ([("%g mm" % (1.25 * s), 1.25e-3 * s, {"solver": "MPM", "scale": s}) for s in mpm] +
            [("%g mm" % (f * 1e3), f, {"solver": "FE", "fine": f}) for f in fe])


def wedge_sweep_error(ctx, label, prm):
    if prm["solver"] == "MPM":
        s = prm["scale"]
        r = ctx.run("wedge.prm", "sweep_mpm_h%d" % s, wedge_overrides(s))
        N, _ = wedge_N(r)
    else:
        N, _, r = wedge_fe_run(ctx, prm["fine"],
                               "sweep_fe_fine%g" % (prm["fine"] * 1e3))
    return abs(N - prm["reference"]) / prm["reference"], r


@case("wedge_fe", "FE (RITSS): 60-degree wedge (smooth and alpha = 0.3), side by side "
      "with the MPM case",
      sweep=Sweep(wedge_sweep_resolutions, wedge_sweep_error, "N_smooth_error",
                  reference=wedge_sweep_reference))
def wedge_fe(ctx):
    fine = 2.5e-3 if ctx.quick else 1.25e-3
    ctx.resolution = ("FE RITSS, P2 triangles %g m at the wedge to 0.01 m, the wedge 0.05 "
                      "elements per increment, wished in place at z = %g m" % (fine, WEDGE_FE_Z0))
    N = {}
    for key, extra in (("smooth", {}), ("a03", WEDGE_A03)):
        with ctx.section(key):
            N[key], osc, r = wedge_fe_run(ctx, fine, "%s_fine%g" % (key, fine * 1e3),
                                          extra, primary=(key == "smooth"))
            ctx.measure("N_steady_" + key, N[key], REPORT)
            ctx.measure("oscillation_" + key, osc, REPORT)
            tbar_fe_details(ctx, r, "_" + key)
            mpm_counterpart(ctx, "wedge", "N_steady_" + key, N[key])
    ctx.measure("rough_over_smooth", N["a03"] / N["smooth"], between(1.0, 1.5))


def pipe_fe_overrides(n, extra=None):
    o = {"Solver": "FE", "FE/Fine element size": g(PIPE_D / n),
         "FE/Coarse element size": g(PIPE_D / 2), "FE/Increments": str(10 * n),
         "FE/Maximum Newton iterations": "40"}
    o.update(extra or {})
    return o


# Mesh convergence, MPM and FE on one plot (issue 5): the smooth pipe's
# N at w/D = 0.5 against the FE's at D/80 (twice the case's resolution).
def pipe_sweep_reference(ctx, quick):
    n = 40 if quick else 80
    r = ctx.run("pipe_nc.prm", "sweep_ref_fe_D%d" % n, pipe_fe_overrides(n))
    return pipe_N_at(r, 0.5), "FE N_w050_smooth at D/%d" % n


def pipe_sweep_resolutions(quick):
    mpm = (10,) if quick else (10, 20, 40)
    fe = (10, 20) if quick else (10, 20, 40)
    return ([("D/%d" % n, PIPE_D / n, {"solver": "MPM", "n": n}) for n in mpm] +
            [("D/%d" % n, PIPE_D / n, {"solver": "FE", "n": n}) for n in fe])


def pipe_sweep_error(ctx, label, prm):
    n = prm["n"]
    if prm["solver"] == "MPM":
        r = ctx.run("pipe_nc.prm", "sweep_mpm_D%d" % n, pipe_overrides(n))
    else:
        r = ctx.run("pipe_nc.prm", "sweep_fe_D%d" % n, pipe_fe_overrides(n))
    return abs(pipe_N_at(r, 0.5) - prm["reference"]) / prm["reference"], r


@case("pipe_nc_fe", "FE (RITSS): on-bottom pipe into NC clay (smooth, Coulomb 0.3, "
      "tau_max 0.9 kPa), side by side with the MPM case",
      sweep=Sweep(pipe_sweep_resolutions, pipe_sweep_error, "N_w050_smooth_error",
                  reference=pipe_sweep_reference))
def pipe_nc_fe(ctx):
    # full: D/40 elements (h of VERIFICATION.md); quick: D/20, the smooth
    # and tau_max interfaces
    n = 20 if ctx.quick else 40
    ctx.resolution = ("FE RITSS, P2 triangles D/%d at the pipe to D/2, the pipe 0.05 elements "
                      "per increment, re-mesh every 10" % n)
    values = {}
    laws = (("smooth", {}),
            ("mu03", {"Contact/seabed/Tangential": "Coulomb",
                      "Contact/seabed/Friction coefficient": "0.3"}),
            ("tau09", {"Contact/seabed/Tangential": "maximum shear",
                       "Contact/seabed/Maximum shear stress": "900"}))
    for key, extra in (laws[0], laws[2]) if ctx.quick else laws:
        with ctx.section(key):
            r = ctx.run("pipe_nc.prm", "%s_D%d" % (key, n), pipe_fe_overrides(n, extra),
                        primary=(key == "smooth"))
            for wd, name in ((0.25, "N_w025"), (0.5, "N_w050")):
                values[(key, name)] = pipe_N_at(r, wd)
                ctx.measure("%s_%s" % (name, key), values[(key, name)], REPORT)
                mpm_counterpart(ctx, "pipe_nc", "%s_%s" % (name, key), values[(key, name)])
            tbar_fe_details(ctx, r, "_" + key)
    ctx.measure("rough_over_smooth_w050",
                values[("tau09", "N_w050")] / values[("smooth", "N_w050")], between(1.0, 1.6))
    ctx.measure("N_growth_smooth",
                values[("smooth", "N_w050")] / values[("smooth", "N_w025")], between(1.0, 2.0))
