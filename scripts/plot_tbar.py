#!/usr/bin/python3
"""Draw a T-bar run: the N - w/D curve beside the limit-analysis band
(9.14 - 9.20 for the smooth bar) and the flow mechanism at the end (points
coloured by plastic shear strain, velocity vectors around the bar).
Usage: scripts/plot_tbar.py OUTPUT_DIR [D]"""
import json
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

out = sys.argv[1] if len(sys.argv) > 1 else "output/demo"
D = float(sys.argv[2]) if len(sys.argv) > 2 else 0.04
summary = json.load(open(out + "/summary.json"))
s = np.genfromtxt(out + "/series.csv", delimiter=",", names=True)
p = np.genfromtxt(out + "/points_final.csv", delimiter=",", names=True)
w = -s["tbar_disp_y"] / D
N = s["tbar_Ny"]
res = summary.get("results", {})

fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.2, 1]})
a.fill_between([0, w.max()], 9.14, 9.20, color="0.8", label="limit analysis 9.14-9.20")
a.plot(w, N, "b-", lw=1.5, label="geompm MPM")
if "N_steady" in res and res["N_steady"] is not None:
    a.plot([0.6, 1.0], [res["N_steady"]] * 2, "r-", lw=3,
           label="steady N = %.2f (w/D 0.6-1.0)" % res["N_steady"])
a.set_xlabel("w / D")
a.set_ylabel("N = V / (s_u D)")
a.set_ylim(0, 14)
a.grid(alpha=0.3)
a.legend(loc="lower right")
a.set_title("T-bar penetration (%d soil points, %.0f s wall)" % (summary["points"],
                                                                 summary["wall_seconds"]))

yc = 0.16 + s["tbar_disp_y"][-1]
m = (np.abs(p["y"] - yc) < 2.5 * D) & (p["x"] < 2.5 * D)
sc = b.scatter(p["x"][m] / D, (p["y"][m] - yc) / D, c=p["xi"][m], s=3, cmap="viridis",
               vmin=0, vmax=max(1e-6, np.percentile(p["xi"][m], 95)))
fig.colorbar(sc, ax=b, label="plastic shear strain ξ")
q = m & (np.hypot(p["vx"], p["vy"]) > 0) & (np.arange(len(p["x"])) % 3 == 0)
b.quiver(p["x"][q] / D, (p["y"][q] - yc) / D, p["vx"][q], p["vy"][q], color="w", scale=0.12,
         width=0.003)
th = np.linspace(-np.pi / 2, np.pi / 2, 60)
b.fill(0.5 * np.cos(th), 0.5 * np.sin(th), color="0.3")
b.set_aspect("equal")
b.set_xlabel("x / D")
b.set_ylabel("(y - y_bar) / D")
b.set_title("flow around the bar at w/D = %.2f" % w[-1])
fig.tight_layout()
fig.savefig(out + "/tbar.png", dpi=100)
print("T-bar: N_steady = %.3f (limit analysis 9.14 - 9.20), oscillation %.3f, J = %.2g"
      % (res.get("N_steady", float("nan")), res.get("oscillation", float("nan")),
         summary.get("johnson_number", float("nan"))))
print("       %d points, %d steps, %.1f s wall, %.1f M point-updates/s/core; picture %s/tbar.png"
      % (summary["points"], summary["steps"], summary["wall_seconds"],
         summary["point_updates_per_second_per_core"] / 1e6, out))
