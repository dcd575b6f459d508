# Workspace of the remeshed SoftRobots Finger: 1,000 forward equilibria over the cable stroke 0-15 mm
# (displacement control), with the inverse test scene's material; records the tip point.
#   build/tendril sweep scenes/finger/workspace-fine.yaml --out out/finger-workspace-fine
units: mm-kg-s
mesh: finger-fine.msh     # the Finger remeshed from finger.stl (finger-fine.geo): 2,096 tetrahedra
material: {youngModulus: 18000, poissonRatio: 0.3, totalMass: 0.5}
gravity: [0, -9.81, 0]
fixed:
  - box: [-15, 0, 0, 5, 10, 15]
formulation: corotational
method: large
actuators:
  - name: cable
    type: cable
    pullPoint: [0, 12.5, 2.5]
    points: [[-17.5, 12.5, 2.5], [-32.5, 12.5, 2.5], [-47.5, 12.5, 2.5], [-62.5, 12.5, 2.5], [-77.5, 12.5, 2.5],
             [-83.5, 12.5, 4.5], [-85.5, 12.5, 6.5], [-85.5, 12.5, 8.5], [-83.5, 12.5, 10.5],
             [-77.5, 12.5, 12.5], [-62.5, 12.5, 12.5], [-47.5, 12.5, 12.5], [-32.5, 12.5, 12.5], [-17.5, 12.5, 12.5]]
    minForce: 0
    maxPositiveDisp: 15
    valueType: displacement
    value: 0
effectors:
  - {name: tip, point: [-103, 7.5, 7.5]}
task: forward
mode: converged
solver: {linear: cholmod, tolerance: 1.0e-8, maxIterations: 100}
lambdaTolerance: 1.0e-8
effectorTolerance: 1.0e-9
sweep:
  type: workspace
  sampling: grid
  chainLength: 100
  inputs:
    - {actuator: cable, range: [0, 15], count: 1000}
