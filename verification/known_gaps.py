"""What the project knows about the cases whose full run misses a target.

verification/report prints the text of a case under each of its failing
runs, so that a reader of doc/verification-report.md finds, beside the
failed check, what was measured about it and where (doc/theory.md). The
text is the project's analysis, not a check: it is never shown for a run
that passes, and it changes no target. Keep each entry short, with the
numbers of the study it points to.
"""

GAPS = {
    "tbar_rate": (
        "The level at mu = 0 meets its target; the rate gain is too high "
        "at every mu > 0. Our soil dissipates at about 2 v/D (weighted "
        "geometric mean 1.03 /s at D/20, mu = 0.2); the reference gains "
        "stand for 0.3-0.6 v/D. With every rate divided by one factor "
        "(6 at D/20) the MPM gives the FE reference's gains within 0.6 % "
        "at every mu, and N within 1.5 % of the reference MPM's "
        "(`verification/studies/tbar_rate_operative`, theory 9.4). The "
        "case keeps SPEC 4's rate, 0.5 D/s and 3e-6 /s."),
    "tbar_rate_fe": (
        "As `tbar_rate`: our FE's gain at D/20 is 2.157 against the FE "
        "reference's 1.934; with every rate divided by 12 it gives 1.934 "
        "(N 18.884 at mu = 0.2; `tbar_rate_operative --fe`, theory 9.4)."),
    "tbar_softening": (
        "At h = D/80 the softened bar's N falls below the FE's while the "
        "intact bar's does not: xi95 = 50 gives 9.029, 8.944, 8.328 at "
        "D/20, D/40, D/80, xi95 = 25 8.218, 7.982, 7.474, xi95 = 15 "
        "7.262, 7.030, 6.637 and xi95 = 10 "
        "6.540, 6.235, 5.900, against "
        "9.954, 9.869, 9.847 for xi95 = inf. The remoulded bands of a "
        "local softening law take the width of the cells, so the "
        "softened N depends on h; at D/40 (`tbar_softening_d40`) all five "
        "are within 4 % of the FE; at D/80 only xi95 = inf is (theory 9.4, 9.9). "
        "With the MPM's regularised softening (`Softening length` = D/10, "
        "not SPEC 4's law) xi95 = 10 gives 6.524 and 6.522 at D/20 and D/40, "
        "xi95 = 15 7.423 and 7.430 "
        "(`verification/studies/nonlocal_softening tbar`, theory 5.3)."),
    "tbar_softening_fe": (
        "xi95 = 10 is low: 5.957 (-6.5 %) with the case's 2400 "
        "increments, 6.07-6.11 (-4.1 to -4.7 %) with 4800-9600, and lower "
        "again with D/40 elements: the local softening law's mesh "
        "dependence moves it away from the reference (theory 9.8, 9.9). "
        "With the regularised softening in the FE (`Softening length` = "
        "D/10, not SPEC 4's law) xi95 = 10 gives 6.149, 6.148 and 6.158 "
        "with D/20, D/30 and D/40 elements (-3.5 to -3.3 %; "
        "`verification/studies/nonlocal_softening tbar_fe`, theory 5.3), "
        "5.7 % below our MPM's 6.524; with 80 increments per element the FE "
        "gives 6.197 (160: 6.207), the MPM 6.454 and 6.505 with a quarter "
        "and a sixteenth of the bar's inertia, and the interface, the FE's "
        "outer mesh and the MPM's points are not the difference (theory "
        "5.3, *Where the MPM and the FE differ*)."),
    "runout_rotated": (
        "The run-out meets its target; the peak front velocity is below "
        "the band, as the reference MPM's 3.8 m/s is. One change at a "
        "time at h = 0.2 m (MUSL, linear shape functions, no averaging, "
        "nu 0.45, G 500 s_u, 3 and 4 points per cell, mass thresholds, "
        "seabed band, separation) leaves the peak at 3.62-3.84 m/s; "
        "`Shear area = cell` gives 4.17 from one spike of the foremost "
        "point with the same front motion; SPEC 3's power penalty form "
        "reaches 4.0 m/s at h = 0.1 m but runs 24.82 m, 10 % too far. "
        "Our FE (SPEC 5's dynamic mode, Newmark, h = 0.5 m) gives "
        "3.676 m/s at 2.85 s, with the MPM (3.671-3.676 m/s with v_reg "
        "or the time step halved): the published ~4.2 m/s is not what "
        "these laws give (theory 9.5)."),
    "runout_physical": (
        "Its own targets (run-out within 3 % of the FE and 2 % of "
        "`runout_rotated`) are met; the peak front velocity, checked "
        "against `runout_rotated`'s band, is below it as there "
        "(theory 9.5)."),
    "runout_softening": (
        "The case's initial velocity of 1 m/s, carried by the whole block "
        "on an interface that holds it only on average, adds 8.1 m: the "
        "slide started at rest runs 35.79 m (+9.4 %, inside the band; "
        "`runout_no_initial_velocity`). How the reference applied its "
        "initial velocity is not in the case's description. The run-out "
        "also grows as h falls (local softening): 34.43, 39.18, 40.78, 42.22, "
        "43.92 m at h = 0.5, 0.35, 0.25, 0.2, 0.1 m; our FE (Newmark, "
        "0.5 m elements) runs 35.98 m, +4.5 % on the MPM at the same "
        "size, and 26.85 m started at rest against the MPM's 27.10 m "
        "(theory 9.5). With the MPM's regularised softening (`Softening "
        "length` = 1 m, not SPEC 4's law) the run-out stays within "
        "32.27-33.75 m from h = 0.5 to 0.1 m (32.88 m at 0.1 m; "
        "`verification/studies/nonlocal_softening runout`, theory 5.3), and "
        "our FE with the same length runs 31.55 m at 0.5 m elements "
        "(`... runout_fe 0.5`)."),
}
