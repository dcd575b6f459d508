# The SoftRobots Finger (scenes/finger) curling into a V-groove cut along x in a block's underside:
# an obstacle read from a closed STL surface (groove.stl, 48 triangles, written by
# scripts/make_groove_stl.py), the shape a CAD tool would export. The groove's mouth is 16 mm wide
# at y = 18, 3 mm above the Finger's top face, over its whole width (z 0..15), and its walls rise at
# 45 degrees to the apex at y = 26. The cable is pulled in steps of 2 mm up to 14 mm: from 10 mm the
# tip's top edges meet the walls, which hold it down and press on it from both sides (block.force.y
# and block.force.z in trajectory.csv). The distance and normal come from Embree's closest-point
# queries with the pseudonormal sign (docs/contact.md, "Mesh obstacles").
# Units mm, kg, s (forces mN, moduli kPa). Mesh and parameters: scenes/finger (SoftRobots, LGPL-3.0).
units: mm-kg-s
mesh: ../finger/finger.vtk
material: {youngModulus: 600, poissonRatio: 0.45, totalMass: 0.075}
gravity: [0, -9810, 0]
fixed:
  - box: [-15, 0, 0, 5, 10, 15]
formulation: corotational
method: large
actuators:
  - name: cable
    type: cable
    pullPoint: [0, 12.5, 2.5]
    points: [[-17.5, 12.5, 2.5], [-32.5, 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5], [-77.5, 12.5, 2.5],
             [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 4.5], [-83.5, 12.5, 10.5],
             [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5], [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]]
    minForce: 0
    valueType: displacement
    trajectory: [2, 4, 6, 8, 10, 12, 14]
effectors:
  - {name: tip, point: [-103, 7.5, 7.5]}
# the block: x from -118 to -78 over the last part of the finger, the groove's mouth at y = 18
obstacles:
  - {name: block, type: mesh, file: groove.stl}
task: forward
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
