# SoftRobots Finger, direct-control scene (Finger.py): one cable pulled by 10 mm.
# Units mm, kg, s (forces mN, moduli kPa). Parameters from ../shared SCENE.md (SoftRobots 69d2b7bb).
units: mm-kg-s
mesh: finger.vtk
material: {youngModulus: 600, poissonRatio: 0.45, totalMass: 0.075}
gravity: [0, -9810, 0]
fixed:
  - box: [-15, 0, 0, 5, 10, 15]
formulation: corotational
method: large                 # SOFA's TetrahedronFEMForceField default
actuators:
  - name: cable
    type: cable
    pullPoint: [0, 12.5, 2.5]
    # Finger.py's order (note the zig-zag of the four tip points)
    points: [[-17.5, 12.5, 2.5], [-32.5, 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5], [-77.5, 12.5, 2.5],
             [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 4.5], [-83.5, 12.5, 10.5],
             [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5], [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]]
    minForce: 0
    valueType: displacement
    value: 10
effectors:
  - {name: tip, point: [-103, 7.5, 7.5]}
task: dynamic
dynamic: {dt: 0.01, steps: 1000, rayleighStiffness: 0.1, rayleighMass: 0.1}
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
