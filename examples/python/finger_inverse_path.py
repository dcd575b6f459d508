#!/usr/bin/env python3
"""Inverse control of the SoftRobots Finger along a path, from Python.

Each control period asks the inverse model (thesis 3.22-3.27) for the cable tension that puts the
fingertip's height on the next point of the path, warm-started from the period before: the
loop a controller runs. Prints the table and, with --plot FILE, draws goal and tip against time.

    PYTHONPATH=build/python python3 examples/python/finger_inverse_path.py [--plot path.png]
"""
import argparse
import os
import time

import numpy as np

import tendril

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "scenes", "finger", "inverse-test.yaml")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=40)
    ap.add_argument("--plot", help="write a PNG of goal and tip height")
    args = ap.parse_args()

    model = tendril.Model(tendril.Scene.load(SCENE))  # the tip's height (useDirections [0, 1, 0])
    state = model.make_state()
    tip0 = np.array([-103.0, 7.5, 7.5])  # the effector point of the scene
    t = np.arange(args.periods + 1)
    goal_y = 7.5 + 10.0 * np.sin(np.pi * t / args.periods) ** 2
    tip_y, tension = [], []
    start = time.perf_counter()
    for g in goal_y:
        r = tendril.solve_inverse(state, [[tip0[0], g, tip0[2]]])
        s = r.last
        tip_y.append(s.effector[0, 1])
        tension.append(s.lambda_[0])
        if not (r.converged and s.reached):
            print(f"goal {g:.3f}: {r.status}")
    elapsed = time.perf_counter() - start
    print(f"{len(goal_y)} periods in {elapsed * 1e3:.1f} ms ({elapsed / len(goal_y) * 1e3:.2f} ms per period)")
    print(" period   goal_y    tip_y  tension")
    for k in range(0, len(goal_y), max(1, len(goal_y) // 10)):
        print(f"{k:7d} {goal_y[k]:8.3f} {tip_y[k]:8.3f} {tension[k]:8.1f}")
    err = np.max(np.abs(np.array(tip_y) - goal_y))
    print(f"largest tracking error {err:.2e} mm")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
        ax[0].plot(t, goal_y, "k--", label="goal")
        ax[0].plot(t, tip_y, "o", ms=3, label="tip")
        ax[0].set_ylabel("tip height (mm)")
        ax[0].legend()
        ax[1].plot(t, tension)
        ax[1].set_ylabel("cable tension (mN)")
        ax[1].set_xlabel("control period")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    return 0 if err < 1e-3 else 1


if __name__ == "__main__":
    raise SystemExit(main())
