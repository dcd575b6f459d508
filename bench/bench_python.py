#!/usr/bin/env python3
"""Python's cost over C++ (issue 11's benchmarks), measured in one process, one run:

1. Per-call overhead of a Python inverse step on the Finger: N real-time inverse steps
   (scenes/finger/inverse-test.yaml in steps mode, stepsPerGoal 1, the goal moving along a
   path) called one by one from Python, against the same N calls looped in C++
   (tendril._cpp_inverse_loop, the same public API call, the same State, the same clock).
   Target: under 5%.
2. A batch of 1,000 Finger equilibria from Python (tendril.run_batch, chains of 100 as in
   scenes/finger/workspace.yaml) against the command line's sweep of that scene
   (`tendril sweep`: its wall time as a subprocess, and the time of its own solve loop, which also
   writes rows and re-solves 16 samples from rest to measure continuation). The same equilibria to
   the last digit (tests/python: test_batch_equals_the_command_lines_sweep).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py [--cli build/tendril] [--repeat 5]
"""
import argparse
import json
import os
import platform
import subprocess
import tempfile
import time

import numpy as np

import tendril

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def finger_inverse_steps():
    text = open(os.path.join(ROOT, "scenes", "finger", "inverse-test.yaml")).read()
    text = text.replace("stepsPerGoal: 10", "stepsPerGoal: 1")
    assert "stepsPerGoal: 1\n" in text
    return tendril.Model(tendril.Scene.parse(text, os.path.join(ROOT, "scenes", "finger")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", default=os.path.join(ROOT, "build", "tendril"))
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    cpu = "?"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}; clock: time.perf_counter / "
          f"steady_clock, wall; best of {args.repeat}")

    model = finger_inverse_steps()
    y = 7.5 + 3.75 * (1 - np.cos(np.linspace(0, 4 * np.pi, args.steps)))  # reachable: the cable pulls up
    goals = np.column_stack([np.full_like(y, -110.0), y, np.full_like(y, 7.5)])
    py_best = cpp_best = np.inf
    for _ in range(args.repeat):
        s = model.make_state()
        cpp_best = min(cpp_best, tendril._cpp_inverse_loop(s, goals, "steps"))
        s = model.make_state()
        t0 = time.perf_counter()
        for g in goals:
            tendril.solve_inverse(s, g, "steps")
        py_best = min(py_best, time.perf_counter() - t0)
    print(f"inverse step, Finger ({model.n_nodes} nodes): C++ {cpp_best / args.steps * 1e6:.1f} us, "
          f"Python {py_best / args.steps * 1e6:.1f} us per call: overhead {100 * (py_best / cpp_best - 1):+.1f}% "
          f"(target < 5%)")

    ws = os.path.join(ROOT, "scenes", "finger", "workspace.yaml")
    wmodel = tendril.Model(tendril.Scene.load(ws))
    values = np.linspace(0, 15, 1000).reshape(-1, 1)
    chains = [list(range(c, c + 100)) for c in range(0, 1000, 100)]
    batch_best = cli_best = cli_compute = np.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        out = tendril.run_batch(wmodel, "forward", [0], values, chains=chains)
        batch_best = min(batch_best, time.perf_counter() - t0)
        assert out["converged"].all()
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            subprocess.run([args.cli, "sweep", ws, "--out", d, "-q"], check=True, capture_output=True)
            cli_best = min(cli_best, time.perf_counter() - t0)
            with open(os.path.join(d, "sweep.json")) as f:
                cli_compute = min(cli_compute, json.load(f)["seconds_last_run"])
    print(f"1,000 Finger equilibria: Python run_batch {batch_best:.3f} s ({1000 / batch_best:.0f}/s), "
          f"CLI sweep {cli_best:.3f} s wall ({1000 / cli_best:.0f}/s: process, loading and files included), "
          f"{cli_compute:.3f} s in its solve loop (sweep.json seconds_last_run: rows and the 16 cold-start "
          f"checks included): Python {cli_best / batch_best:.2f}x the CLI's wall, {cli_compute / batch_best:.2f}x its loop")


if __name__ == "__main__":
    main()
