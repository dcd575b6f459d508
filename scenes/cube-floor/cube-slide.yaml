# A soft cube pushed across a floor with Coulomb friction (issue 13): 20 mm, 8 g, on the plane
# z = 0 under its weight W = 78.48 mN, with a horizontal push T = 58.86 mN = 1.5 mu W spread over
# its nodes. Friction holds it while T < mu W; past that it slides with acceleration
# (T - mu W) / m = 2452.5 mm/s^2, which tests/engine/test_friction.cpp checks against the
# scheme's own recursion. Set friction: 0.8 (mu W = 62.8 mN > T) and the cube stays put.
# No node is fixed: task: dynamic holds a free body (its mass is in every step's matrix).
units: mm-kg-s
mesh: cube.msh                # tendril mesh box --size 20 20 20 --cells 4 4 4 --out cube.msh
material: {youngModulus: 1000, poissonRatio: 0.3, totalMass: 0.008}
gravity: [0, 0, -9810]
loads:
  - {box: [-1, -1, -1, 21, 21, 21], force: [58.86, 0, 0]}
obstacles:
  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], friction: 0.5}
task: dynamic
dynamic: {dt: 0.005, steps: 40, rayleighStiffness: 0.01, rayleighMass: 0}
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
