#!/usr/bin/python3
"""Draw the demo column collapse: final points coloured by plastic shear
strain over the initial outline, and the energy history. Prints the
run-out numbers. Usage: scripts/plot_demo.py OUTPUT_DIR"""
import json
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

out = sys.argv[1] if len(sys.argv) > 1 else "output/demo"
summary = json.load(open(out + "/summary.json"))
s = np.genfromtxt(out + "/series.csv", delimiter=",", names=True)
p = np.genfromtxt(out + "/points_final.csv", delimiter=",", names=True)

H0, L0 = 4.0, 4.0
toe = p["x"].max()
height = p["y"][p["x"] < 0.1].max()
fig, (a, b) = plt.subplots(1, 2, figsize=(13, 4.2), gridspec_kw={"width_ratios": [2.2, 1]})
sc = a.scatter(p["x"], p["y"], c=p["xi"], s=0.3, cmap="viridis", vmin=0,
               vmax=max(1e-6, np.percentile(p["xi"], 98)))
a.plot([0, L0, L0], [H0, H0, 0], "k--", lw=1, label="initial column")
a.set_aspect("equal")
a.set_xlabel("x [m]")
a.set_ylabel("y [m]")
a.set_title("t = %.2f s: run-out %.2f m, height %.2f m" % (summary["time"], toe - L0, height))
a.legend(loc="upper right")
fig.colorbar(sc, ax=a, label="plastic shear strain ξ")
b.plot(s["time"], s["kinetic_energy"] / 1e3, label="kinetic")
b.plot(s["time"], s["elastic_energy"] / 1e3, label="elastic")
b.plot(s["time"], s["plastic_work"] / 1e3, label="plastic dissipation")
b.plot(s["time"], s["gravity_work"] / 1e3, "k--", label="work of gravity")
b.set_xlabel("t [s]")
b.set_ylabel("energy [kJ/m]")
b.legend()
b.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(out + "/demo_collapse.png", dpi=110)

print("demo: column collapse of %d points in %.1f s wall (%d steps, %.2f M point-updates/s/core, %d threads)"
      % (summary["points"], summary["wall_seconds"], summary["steps"],
         summary["point_updates_per_second_per_core"] / 1e6, summary["threads"]))
print("      front toe moved %.3f m (run-out ratio %.2f), height at the wall %.3f m of %.1f m"
      % (toe - L0, (toe - L0) / L0, height, H0))
print("      energy balance error %.2e; picture: %s/demo_collapse.png; ParaView: %s/points.pvd"
      % (s["energy_balance_error"][-1], out, out))
