#!/usr/bin/env python3
"""Workspace of the SoftRobots Diamond over two of its cables, from Python, plotted with matplotlib.

A grid of north and west cable shortenings (displacement control; south and east slack) runs as
one batch over one Model: chains along the grid rows are warm-started, chains run in parallel,
and the results do not depend on the thread count. Unconverged samples are drawn as red crosses
in the input plane (they have no tip position).

    PYTHONPATH=build/python python3 examples/python/diamond_workspace.py [--count 15] [--plot ws.png]
"""
import argparse
import os
import time

import numpy as np

import tendril

HERE = os.path.dirname(os.path.abspath(__file__))
MESH = os.path.join(HERE, "..", "..", "scenes", "diamond", "diamond.vtk")


def diamond(mesh=MESH):
    """scenes/diamond/diamond.yaml as a forward scene: the four cables, north and west imposed."""
    cable = lambda name, pull, point: {"name": name, "type": "cable", "pullPoint": pull, "points": [point],
                                       "minForce": 0, "maxPositiveDisp": 20}
    actuators = [cable("north", [0, 10, 30], [0, 97, 45]), cable("west", [-10, 0, 30], [-97, 0, 45]),
                 cable("south", [0, -10, 30], [0, -97, 45]), cable("east", [10, 0, 30], [97, 0, 45])]
    for a in actuators[:2]:
        a.update(valueType="displacement", value=0)
    for a in actuators[2:]:
        a.update(valueType="force", value=0)  # slack
    return {
        "units": "mm-kg-s", "mesh": os.path.abspath(mesh),
        "transform": {"rotation": [90, 0, 0], "translation": [0, 0, 35]},
        "material": {"youngModulus": 180, "poissonRatio": 0.45, "totalMass": 0.5},
        "gravity": [0, 0, -9810], "fixed": [{"box": [-15, -15, -40, 15, 15, 10]}],
        "method": "large", "actuators": actuators,
        "effectors": [{"name": "tip", "point": [0, 0, 125]}],
        "task": "forward", "solver": {"linear": "cholmod", "tolerance": 1e-8, "maxIterations": 100, "newton": "modified"},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=15, help="grid points per cable")
    ap.add_argument("--stroke", type=float, default=15.0, help="largest shortening (mm)")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--plot", help="write a PNG of the workspace")
    args = ap.parse_args()

    model = tendril.Model(tendril.Scene.from_dict(diamond()))
    d = np.linspace(0, args.stroke, args.count)
    north, west = np.meshgrid(d, d, indexing="ij")
    west[1::2] = west[1::2, ::-1]  # serpentine rows: each chain's next sample is a neighbour
    values = np.column_stack([north.ravel(), west.ravel()])
    chains = [list(range(r * args.count, (r + 1) * args.count)) for r in range(args.count)]
    start = time.perf_counter()
    out = tendril.run_batch(model, "forward", [model.actuator("north"), model.actuator("west")], values,
                            chains=chains, threads=args.threads)
    elapsed = time.perf_counter() - start
    ok = out["converged"]
    tip = out["effector"]
    print(f"{len(values)} equilibria in {elapsed:.2f} s ({ok.sum() / elapsed:.0f} converged per second), "
          f"{(~ok).sum()} unconverged, {out['iterations'][ok].mean():.1f} iterations a sample")
    print(f"tip x in [{tip[ok, 0].min():.2f}, {tip[ok, 0].max():.2f}] mm, y in [{tip[ok, 1].min():.2f}, "
          f"{tip[ok, 1].max():.2f}] mm, z in [{tip[ok, 2].min():.2f}, {tip[ok, 2].max():.2f}] mm")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (inp, ws) = plt.subplots(1, 2, figsize=(10, 4.5))
        inp.scatter(values[ok, 0], values[ok, 1], s=10, c="k", label="converged")
        if (~ok).any():
            inp.scatter(values[~ok, 0], values[~ok, 1], marker="x", c="r", s=30, label="unconverged")
        inp.set_xlabel("north shortening (mm)")
        inp.set_ylabel("west shortening (mm)")
        inp.legend(loc="upper right")
        inp.set_title("inputs")
        sc = ws.scatter(tip[ok, 0], tip[ok, 1], c=tip[ok, 2], s=12, cmap="viridis")
        fig.colorbar(sc, ax=ws, label="tip z (mm)")
        ws.set_xlabel("tip x (mm)")
        ws.set_ylabel("tip y (mm)")
        ws.set_title("tip workspace (converged samples)")
        ws.set_aspect("equal")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    return 0 if ok.all() else 1


if __name__ == "__main__":
    raise SystemExit(main())
