"""Pictures of the strain-softening T-bar (issue 4, VERIFICATION.md B
`tbar_softening`): the N - w/D curve of every softening ductility beside
its FE value, and the field of s_u/s_u0 around the bar at a few
penetrations, where the soil that has flowed round the bar shows fully
remoulded bands with slightly disturbed zones between them.

Inputs are the solver's own files: series.csv (columns <bar>_disp_y and
<bar>_Ny) and the point snapshots points_NNNNN.csv (Output/Snapshot
CSV = true; column `su`, the current strength) with their times in
points.pvd. matplotlib is imported lazily; a failed plot never fails a
case."""

import numpy as np

from plot_runout import cell_mean, snapshot_times
from vlib import read_csv_columns


def read_points(path):
    """A point snapshot as {column: array}, read with numpy (a D/80
    snapshot has over a million rows)."""
    with open(path) as f:
        header = [h.strip() for h in f.readline().split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {h: data[:, i] for i, h in enumerate(header)}


def plot_softening_curves(series, D, png, title, references, window):
    """N against w/D for each run; series = [(label, series.csv path,
    reference or None)], window = (w/D from, to) of the steady mean."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 5.5))
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(series)))
    for (label, path, ref), c in zip(series, colours):
        s = read_csv_columns(path)
        w = -s["tbar_disp_y"] / D
        ax.plot(w, s["tbar_Ny"], "-", color=c, lw=1.2, label=label)
        if ref is not None:
            ax.plot(window, [ref, ref], "--", color=c, lw=2)
    ax.axvspan(*window, color="0.9", zorder=0, label="steady window")
    ax.plot([], [], "k--", lw=2, label=references)
    ax.set_xlabel("w / D (from the initial embedment of 3D)")
    ax.set_ylabel("N = V / (s_u0 D)")
    ax.set_ylim(0, 13)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8, ncol=2)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)


def plot_strength_snapshots(outdir, D, su0, bar_y0, h, png, title, w_over_d=(0.5, 1, 1.5, 2)):
    """s_u/s_u0 (cell means of the points) in x in [0, 3D] and from 1.5D
    below the bar's lowest position to the surface, at the snapshots
    nearest the bar penetrations w_over_d (the bar moves at a constant
    speed, so w/D is read from the snapshot time and the series)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    snaps = snapshot_times(outdir)
    if not snaps:
        raise RuntimeError("no point snapshots (Output/Snapshot CSV)")
    s = read_csv_columns(outdir + "/series.csv")
    t_of_w = lambda w: float(np.interp(w * D, -s["tbar_disp_y"], s["time"]))
    chosen = []
    for w in w_over_d:
        k = int(np.argmin([abs(t - t_of_w(w)) for t, _ in snaps]))
        if snaps[k] not in chosen:
            chosen.append(snaps[k])
    w_max = max(-np.interp(t, s["time"], s["tbar_disp_y"]) for t, _ in chosen)
    y_lo = bar_y0 - w_max - 1.5 * D
    fig, axes = plt.subplots(1, len(chosen), figsize=(3.0 * len(chosen) + 1.5, 6.2),
                             squeeze=False, sharey=True)
    for ax, (t, path) in zip(axes[0], chosen):
        p = read_points(path)
        if "su" not in p:
            raise RuntimeError("the snapshot has no 'su' column (constant strength)")
        keep = (p["x"] < 3.2 * D) & (p["y"] > y_lo - D) & (p["su"] > 0)
        xe, ye, val = cell_mean(p["x"][keep], p["y"][keep], p["su"][keep] / su0,
                                p["mass"][keep], h)
        im = ax.pcolormesh(xe / D, ye / D, val, shading="flat", cmap="RdYlBu",
                           vmin=0.2, vmax=1.0)
        w = -float(np.interp(t, s["time"], s["tbar_disp_y"]))
        th = np.linspace(-np.pi / 2, np.pi / 2, 60)
        ax.fill(0.5 * np.cos(th), (bar_y0 - w) / D + 0.5 * np.sin(th), color="0.25")
        ax.set_xlim(0, 3)
        ax.set_ylim(y_lo / D, ye[-1] / D)
        ax.set_aspect("equal")
        ax.set_xlabel("x / D")
        ax.set_title("w/D = %.2f (t = %.1f s)" % (w / D, t), fontsize=9)
    axes[0, 0].set_ylabel("y / D")
    fig.colorbar(im, ax=axes[0, :].tolist(), fraction=0.03, pad=0.02, label="s_u / s_u0")
    fig.suptitle(title)
    fig.savefig(png, dpi=100)
    plt.close(fig)
    return [t for t, _ in chosen]
