#!/usr/bin/env python3
"""A design sweep of the SoftRobots Finger from Python: where to route the cable, and how stiff
a silicone to cast it from.

For each design (the cable's two runs at height y_c above the finger's underside, and Young's
modulus E) the finger is built from the same mesh, the cable is pulled with a fixed tension, and
the tip's travel is recorded. Each design is one Model; its load ramp runs as one warm-started
chain. Prints the table and, with --plot FILE, draws travel against routing height per modulus.

    PYTHONPATH=build/python python3 examples/python/finger_design_sweep.py [--plot design.png]
"""
import argparse
import os

import numpy as np

import tendril

HERE = os.path.dirname(os.path.abspath(__file__))
MESH = os.path.join(HERE, "..", "..", "scenes", "finger", "finger.vtk")


def finger(young, y_c, mesh=MESH):
    """The Finger with its cable's runs at height y_c (mm) and modulus `young` (kPa), force control."""
    z0, z1 = 2.5, 12.5
    xs = [-17.5, -32.5, -47.5, -62.5, -77.5]
    points = [[x, y_c, z0] for x in xs] + [[-83.5, y_c, 4.5], [-85.5, y_c, 6.5], [-85.5, y_c, 8.5],
                                            [-83.5, y_c, 10.5]] + [[x, y_c, z1] for x in reversed(xs)]
    return {
        "units": "mm-kg-s", "mesh": os.path.abspath(mesh),
        "material": {"youngModulus": young, "poissonRatio": 0.45, "totalMass": 0.075},
        "gravity": [0, -9810, 0], "fixed": [{"box": [-15, 0, 0, 5, 10, 15]}], "method": "large",
        "actuators": [{"name": "cable", "type": "cable", "pullPoint": [0, y_c, z0], "points": points,
                       "valueType": "force", "value": 0}],
        "effectors": [{"name": "tip", "point": [-103, 7.5, 7.5]}],
        "task": "forward", "solver": {"linear": "cholmod", "tolerance": 1e-8, "maxIterations": 100},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--heights", type=int, default=5, help="routing heights between 9 and 13.5 mm")
    ap.add_argument("--moduli", type=float, nargs="+", default=[300, 600, 1200], help="Young's moduli (kPa)")
    ap.add_argument("--tension", type=float, default=300.0, help="cable tension (mN)")
    ap.add_argument("--plot", help="write a PNG")
    args = ap.parse_args()

    heights = np.linspace(9.0, 13.5, args.heights)
    loads = np.linspace(0, args.tension, 4)[1:].reshape(-1, 1)  # a ramp up to the tension, one chain
    travel = np.full((len(args.moduli), len(heights)), np.nan)
    for i, e in enumerate(args.moduli):
        for j, y_c in enumerate(heights):
            model = tendril.Model(tendril.Scene.from_dict(finger(e, y_c)))
            rest = np.array([-103, 7.5, 7.5])
            out = tendril.run_batch(model, "forward", [0], loads, chains=[list(range(len(loads)))])
            if out["converged"][-1]:
                travel[i, j] = np.linalg.norm(out["effector"][-1] - rest)
    print(f"tip travel (mm) at a cable tension of {args.tension:g} mN")
    print("E (kPa) \\ y_c (mm) " + " ".join(f"{h:7.2f}" for h in heights))
    for e, row in zip(args.moduli, travel):
        print(f"{e:18g} " + " ".join(f"{t:7.2f}" for t in row))
    best = np.unravel_index(np.nanargmax(travel), travel.shape)
    print(f"most travel: E {args.moduli[best[0]]:g} kPa, cable at y = {heights[best[1]]:.2f} mm")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5.5, 4))
        for e, row in zip(args.moduli, travel):
            ax.plot(heights, row, "o-", label=f"E = {e:g} kPa")
        ax.set_xlabel("cable height above the underside (mm)")
        ax.set_ylabel(f"tip travel at {args.tension:g} mN (mm)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    return 0 if np.isfinite(travel).all() else 1


if __name__ == "__main__":
    raise SystemExit(main())
