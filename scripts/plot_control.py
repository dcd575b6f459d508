#!/usr/bin/env python3
"""Plots a `tendril control` run: sensor lengths (desired and measured), actuation (command and
what the plant's actuators did) and the effector's distance to its target over time, feedforward
and closed loop side by side.

    python3 scripts/plot_control.py OUT_DIR [--png OUT_DIR/control.png]
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", help="the folder tendril control wrote (control.csv)")
    ap.add_argument("--png", help="picture to write (default OUT_DIR/control.png)")
    a = ap.parse_args()
    path = os.path.join(a.out_dir, "control.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"{path}: {e.strerror}")
    if not rows:
        sys.exit(f"{path}: no rows")
    cols = rows[0].keys()
    sensors = [c[len("desired_"):] for c in cols if c.startswith("desired_")]
    actuators = [c[len("command_"):] for c in cols if c.startswith("command_")]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True, sharey="row")
    colours = matplotlib.colormaps["viridis"] if hasattr(matplotlib, "colormaps") else plt.get_cmap("viridis")
    for j, name in enumerate(["feedforward", "closed_loop"]):
        rs = [r for r in rows if r["controller"] == name]
        t = [float(r["time"]) for r in rs]
        # one colour per sensor / actuator: dashed what was asked, solid what happened
        for i, s in enumerate(sensors):
            col = colours(i / max(len(sensors) - 1, 1))
            ax[0][j].plot(t, [float(r["desired_" + s]) for r in rs], "--", color=col, lw=1, label=f"{s} desired")
            ax[0][j].plot(t, [float(r["measured_" + s]) for r in rs], color=col, lw=1.2, label=f"{s} measured")
        for i, u in enumerate(actuators):
            col = colours(i / max(len(actuators) - 1, 1))
            ax[1][j].plot(t, [float(r["command_" + u]) for r in rs], "--", color=col, lw=1, label=f"{u} command")
            ax[1][j].plot(t, [float(r["applied_" + u]) for r in rs], color=col, lw=1.2, label=f"{u} applied")
        ax[2][j].plot(t, [float(r["error"]) for r in rs], color="k")
        ax[0][j].set_title(name.replace("_", " "))
        ax[2][j].set_xlabel("time (s)")
    ax[0][0].set_ylabel("sensor length")
    ax[1][0].set_ylabel("actuation")
    ax[2][0].set_ylabel("effector error")
    for r in range(2):
        ax[r][1].legend(fontsize=6, loc="best", ncol=2 if len(sensors) + len(actuators) > 4 else 1)
    for row in ax:
        for x in row:
            x.grid(alpha=0.3)
    fig.tight_layout()
    png = a.png or os.path.join(a.out_dir, "control.png")
    fig.savefig(png, dpi=100)
    print(png)


if __name__ == "__main__":
    main()
