#!/usr/bin/env python3
"""A robot program's side of `tendril serve` (docs/server.md), in Python with pyzmq: the "robot"
is simulated with the tendril module (the Finger 20% softer than the server's model, its cable
in force control), so the loop closes through the server: each period the robot's sensor is
read, sent to the server, and the command it returns is applied to the robot.

    python3 examples/server/robot_client.py ADDRESS [--periods N] [--scene scenes/finger/control.yaml]
"""
import argparse
import json
import os
import sys

import numpy as np
import zmq


def ask(sock, request):
    sock.send_string(json.dumps(request))
    return json.loads(sock.recv_string())


def robot_scene(path):
    """The scene's body as the robot: 20% softer, the cable taking forces, no control section."""
    import tendril
    text = open(path).read().split("\ncontrol:")[0]
    text = text.replace("youngModulus: 600", "youngModulus: 480")
    text = text.replace("    maxForce: 3000", "    maxForce: 3000\n    valueType: force\n    value: 0")
    text = text.replace("task: inverse", "task: forward")
    return tendril.Model(tendril.Scene.parse(text, os.path.dirname(os.path.abspath(path))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("address")
    ap.add_argument("--periods", type=int, default=40)
    ap.add_argument("--scene", default=os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "finger", "control.yaml"))
    a = ap.parse_args()
    import tendril
    robot = robot_scene(a.scene)
    state = robot.make_state()
    ctx = zmq.Context()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.RCVTIMEO, 10000)
    sock.setsockopt(zmq.LINGER, 0)
    sock.connect(a.address)
    hello = ask(sock, {"v": 1, "type": "hello"})
    if not hello["ok"]:
        sys.exit(f"server: {hello}")
    t = ask(sock, {"v": 1, "type": "set_target", "target": [-100.5836, -12.3664, 7.7101]})
    command = np.array(t["command"], float)
    desired = t["desired"]
    for k in range(a.periods):
        r = tendril.solve_forward(state, command)
        lengths = [round(x / 0.01) * 0.01 for x in np.asarray(r.last.sensor)]   # a 0.01 mm string pot
        m = ask(sock, {"v": 1, "type": "measure", "lengths": lengths})
        if not m["ok"]:
            sys.exit(f"server: {m}")
        command = np.array(m["command"], float)
    err = abs(lengths[0] - desired[0])
    print(f"after {a.periods} periods: sensor {lengths[0]:.3f} mm, desired {desired[0]:.3f} mm, error {err:.4f} mm, "
          f"command {command[0]:.2f} mN")
    return 0 if err <= 0.011 else 1


if __name__ == "__main__":
    sys.exit(main())
