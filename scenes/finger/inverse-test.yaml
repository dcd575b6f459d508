# SoftRobots.Inverse Finger test scene (tests/component/solver/scenes/Finger.scn): the cable
# actuator drives the tip point (-103, 7.5, 7.5) along y to each goal in turn.
units: mm-kg-s
mesh: finger.vtk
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
effectors:
  - name: tip
    point: [-103, 7.5, 7.5]
    useDirections: [0, 1, 0]
    trajectory: [[-110, 7.5, 7.5], [-110, 10, 7.5], [-110, 15, 7.5]]
epsilon: 0
task: inverse
mode: converged
stepsPerGoal: 10
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
lambdaTolerance: 1.0e-10
effectorTolerance: 1.0e-12
