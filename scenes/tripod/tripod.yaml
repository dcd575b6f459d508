# SoftRobots Tripod (examples/tutorials/Tripod/details/tripod.py, SoftRobots 69d2b7bb): a silicone "Y" plate
# driven by three SG90 servo arms. Parameters from ../shared SCENE.md. Units mm, kg, s (mN, kPa).
# The servo arms are modelled as prescribed rigid rotations of the node groups attached to them.
units: mm-kg-s
mesh: tripod_low.gidmsh
transform: {rotation: [90, 0, 0], translation: [0, 30, 0]}   # the plate lies at y 25..30
material: {youngModulus: 250, poissonRatio: 0.45, totalMass: 0.032}
# SOFA rigidifies the nodes within 7.5 of (0, 30, 0) into one free rigid frame; Tendril has no free
# rigid bodies, so those elements are made 1000x stiffer instead (approximation).
materials:
  - {sphere: {center: [0, 30, 0], radius: 7.5}, youngModulus: 2.5e5}
gravity: [0, -9810, 0]
# Arm i (a = 0, 120, 240 deg): oriented box 45 x 15 x 30 rotated by a about y, centred at
# (60 sin(a+180), -1.35+25, 60 cos(a+180)); its nodes (placed frame, 0-based) were listed by that
# oriented-box test. Servo axis: the servo's local x, R_y(a) (1,0,0) = (cos a, 0, -sin a), through the
# servo origin (60 sin(a+180), -1.35, 60 cos(a+180)) (tripod.py / s90servo.py).
# Angle -20 deg lies in the servo range [-2.0225, -0.0255] rad; negative turns the arm tips outward.
fixed:
  - nodes: [203, 204, 213, 215, 216, 220, 222, 223, 224, 225, 226, 227, 228, 229, 230, 231, 232, 233, 234]
    rotation: {center: [0, -1.35, -60], axis: [1, 0, 0], angle: -20}
  - nodes: [140, 141, 169, 172, 173, 174, 181, 185, 191, 192, 197, 199, 208, 209, 210, 211, 219, 221]
    rotation: {center: [-51.9615, -1.35, 30], axis: [-0.5, 0, -0.866025], angle: -20}
  - nodes: [0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 16, 18, 21, 22, 33, 35, 38, 40]
    rotation: {center: [51.9615, -1.35, 30], axis: [-0.5, 0, 0.866025], angle: -20}
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
task: static
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-9, incrementTolerance: 1.0e-8, maxIterations: 200, loadIncrements: 4}
