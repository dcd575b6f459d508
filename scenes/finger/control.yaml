# The Finger under closed-loop control (docs/control.md, tendril control): one cable in force
# control, a string-length sensor along the top of the finger, gravity. The model is this
# scene; the plant (the "real" finger) is 20% softer and carries a 10 g payload at the tip that
# the model does not know, its sensor reads to 0.01 mm, and from period 120 a 5 g weight more
# hangs on the tip. Targets: two tip positions the model reaches at 400 and 750 mN.
units: mm-kg-s
mesh: finger.vtk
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
    maxForce: 3000
effectors:
  - {name: tip, point: [-103, 7.5, 7.5]}
sensors:
  - name: top
    points: [[-17.5, 14, 7.5], [-32.5, 14, 7.5], [-47.5, 14, 7.5], [-62.5, 14, 7.5],
             [-77.5, 14, 7.5], [-92.5, 14, 7.5]]
task: inverse
goalTolerance: 0.05            # mm: the energy term (epsilon) biases the 1-cable inverse by 0.014 mm
solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}
control:
  period: 0.1
  kp: 0.14
  ki: 0.00002     # small: the sensor-space integral adds a slow mode (pole near 1) that a set-point step charges; see docs/control.md
  input: force
  targets: [[-100.5836, -12.3664, 7.7101], [-101.0940, 0.5834, 7.1969]]
  periodsPerTarget: 80
  plant:
    youngModulusScale: 0.8
    payload:
      - {box: [-104, -30, 0, -95, 30, 15], force: [0, -98.1, 0]}   # 10 g
    sensorResolution: 0.01
  disturbance:
    atPeriod: 120
    loads:
      - {box: [-104, -30, 0, -95, 30, 15], force: [0, -49.05, 0]}  # 5 g more
