#!/usr/bin/env python3
"""comparison.png of a `Solver = both` run: the normalised reaction of each
rigid body against its displacement, MPM and FE side by side, with the
reference band of each named result that has one (Results/<name>/Reference)
over its window.
Usage: scripts/plot_comparison.py OUTPUT_DIR"""
import csv
import json
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

d = sys.argv[1]
with open(os.path.join(d, "comparison.csv")) as f:
    rows = list(csv.DictReader(f))
cols = list(rows[0].keys()) if rows else []
fig, ax = plt.subplots(figsize=(6.4, 4.2))
for k in range(0, len(cols) - 2, 3):
    disp, fe, mpm = cols[k], cols[k + 1], cols[k + 2]
    x = [abs(float(r[disp])) for r in rows]
    ax.plot(x, [float(r[fe]) for r in rows], "-", label=fe.replace("_FE", "") + " FE")
    ax.plot(x, [float(r[mpm]) for r in rows], "--", label=mpm.replace("_MPM", "") + " MPM")
title = os.path.basename(os.path.abspath(d))
try:
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    for name, v in s.get("results", {}).items():
        if not isinstance(v, dict) or v.get("reference_low") is None:
            continue
        if v.get("column") not in cols[1::3] and v.get("column") + "_FE" not in cols:
            continue
        lo = v["reference_low"] / v.get("scale", 1)
        hi = v["reference_high"] / v.get("scale", 1)
        x0, x1 = sorted((abs(v["window_from"]), abs(v["window_to"])))
        if v.get("window_column", "") == "" or x0 == x1:
            x0, x1 = ax.get_xlim()
        ax.fill_between([x0, x1], [lo, lo], [max(hi, lo * 1.002)] * 2, color="0.6", alpha=0.4,
                        label="%s reference %s" % (name, "%.3g" % lo if lo == hi
                                                   else "%.3g-%.3g" % (lo, hi)))
    title = s.get("scene", title) + ": " + ", ".join(
        "%s MPM %.3f / FE %.3f (%+.1f %%)" % (k, v["MPM"], v["FE"], 100 * v["relative_difference"])
        for k, v in s.get("results", {}).items() if isinstance(v, dict))
except (OSError, ValueError, TypeError):
    pass
ax.set_xlabel("displacement [m]")
ax.set_ylabel("normalised reaction N")
ax.set_title(title, fontsize=9)
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(os.path.join(d, "comparison.png"), dpi=120)
